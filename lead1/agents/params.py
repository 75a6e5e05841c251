"""Agent parameters: ``--param key=value`` text to typed, checked values, for every agent.

Each agent declares its parameters as a dataclass whose fields are made with :func:`param`
(a default, and the range or choices the value must lie in). :func:`make_params` is the
one way such a dataclass is built from what a user or a caller gives: text from the
command line (:func:`parse_assignments`) or Python values. Every value is converted by its
field's type, refusing what would be silently changed (an integer parameter given ``2.9``,
``True`` or ``1e30``; a number given ``inf`` or ``nan``), then checked against its range;
a bad one is one :class:`lead1.errors.InputError` naming the agent and the parameter.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from lead1.errors import InputError

#: integers beyond a 64-bit machine word are refused: no parameter means that much
INT_LIMIT = 2 ** 63 - 1


def parse_assignments(items, option: str = "--param") -> dict[str, str]:
    """``["key=value", ...]`` -> ``{"key": "value"}`` (the values stay text, converted by
    :func:`make_params`); a missing ``=``, an empty key or a key given twice is refused."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"{option} {item!r}: expected key=value")
        if key in out:
            raise InputError(f"{option} {key}: given twice")
        out[key] = raw.strip()
    return out


def merge_option(params: dict, key: str, value, option: str) -> dict:
    """``params`` with ``key`` set from the command-line option ``option`` (``value`` None:
    not given); the same key given differently by ``--param`` is refused."""
    if value is None:
        return params
    if key in params and str(params[key]) != str(value):
        raise InputError(f"{option} {value} and --param {key}={params[key]} contradict "
                         f"each other: give one")
    return {**params, key: value}


def param(default, *, lo=None, hi=None, lo_open: bool = False, hi_open: bool = False,
          choices: tuple | None = None, note: str = ""):
    """A dataclass field of an agent's parameters: its default, its range ``lo``..``hi``
    (either may be None: unbounded; ``*_open``: the bound itself is excluded) or its
    ``choices``, and a ``note`` said after the range in messages (e.g. "0: no limit")."""
    return dataclasses.field(default=default, metadata={
        "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "choices": choices,
        "note": note})


def make_params(cls, params: dict | None, agent: str):
    """The parameter dataclass ``cls`` of ``agent`` from ``params`` (text or values by
    name; missing names keep their defaults), every value converted and checked."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in (params or {}).items():
        if key not in fields:
            raise InputError(
                f"{agent}: unknown parameter '{key}' (parameters: {', '.join(fields)})")
        f = fields[key]
        kwargs[key] = _check(agent, key, f.metadata, _coerce(agent, key, _type_name(f), value))
    return cls(**kwargs)


def _type_name(f) -> str:
    t = f.type
    return t if isinstance(t, str) else getattr(t, "__name__", str(t))


def _coerce(agent: str, key: str, typ: str, value) -> Any:
    want = {"int": "an integer", "float": "a finite number", "bool": "true or false",
            "str": "a string"}.get(typ, typ)
    bad = InputError(f"{agent}: parameter '{key}' must be {want}, got {value!r}")
    if typ == "bool":
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, str) and value.lower() in ("true", "false"):
            return value.lower() == "true"
        raise bad
    if typ == "int":
        if isinstance(value, (bool, np.bool_)):
            raise bad
        if isinstance(value, (int, np.integer)):
            v = int(value)
        elif isinstance(value, str):
            try:
                v = int(value, 10)
            except ValueError:
                raise bad from None
        else:
            raise bad  # a float, even 3.0 or 1e30: the caller meant something else
        if abs(v) > INT_LIMIT:
            raise InputError(f"{agent}: parameter '{key}' must be a 64-bit integer, "
                             f"got {value!r}")
        return v
    if typ == "float":
        if isinstance(value, (bool, np.bool_)):
            raise bad
        if isinstance(value, (int, float, np.integer, np.floating)):
            try:
                v = float(value)
            except OverflowError:
                raise bad from None
        elif isinstance(value, str):
            try:
                v = float(value)
            except ValueError:
                raise bad from None
        else:
            raise bad
        if not math.isfinite(v):
            raise bad
        return v
    if typ == "str":
        if not isinstance(value, str):
            raise bad
        return value
    return value


def _check(agent: str, key: str, meta, v):
    if not meta:
        return v
    choices = meta["choices"]
    if choices is not None:
        if v not in choices:
            raise InputError(f"{agent}: parameter '{key}' must be one of "
                             f"{', '.join(map(str, choices))}, got {v!r}")
        return v
    lo, hi = meta["lo"], meta["hi"]
    ok = ((lo is None or (v > lo if meta["lo_open"] else v >= lo))
          and (hi is None or (v < hi if meta["hi_open"] else v <= hi)))
    if not ok:
        note = f" ({meta['note']})" if meta["note"] else ""
        got = f"{v:g}" if isinstance(v, float) else str(v)
        raise InputError(f"{agent}: parameter '{key}' must be {_range(v, meta)}{note}, "
                         f"got {got}")
    return v


def _range(v, meta) -> str:
    lo, hi = meta["lo"], meta["hi"]
    if isinstance(v, int):
        if lo is not None and hi is not None and not meta["lo_open"] and not meta["hi_open"]:
            return f"an integer in {lo}..{hi}"
        parts = []
    else:
        if lo is not None and hi is not None:
            return (f"in {'(' if meta['lo_open'] else '['}{lo:g}, {hi:g}"
                    f"{')' if meta['hi_open'] else ']'}")
        parts = []
    if lo is not None:
        parts.append(f"{'>' if meta['lo_open'] else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if meta['hi_open'] else '<='} {hi:g}")
    return ("an integer " if isinstance(v, int) else "") + " and ".join(parts)
