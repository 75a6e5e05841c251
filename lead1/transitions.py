"""Transitions files: recorded ``<percept, action, next percept>`` triples (SPEC section 8).

One JSON object a line, UTF-8::

    {"shape": [3, 3], "percept": ["ground", ...], "action": "right", "next": [...]}

with H*W labels row by row. :func:`read_transitions` checks every line and raises one
:class:`~lead1.errors.InputError` naming the file and line for the first problem:
malformed JSON, a missing key, a label outside the vocabulary, a percept of the wrong
length, an unknown action, a shape that differs from the first line's, or two lines with
the same percept and action but different next percepts (both lines are named).
:func:`write_transitions` writes such a file, whole or not at all.
"""
from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from lead1.errors import InputError, read_text, where
from lead1.world import ACTIONS, CHAR_TO_LABEL

#: Every label a percept may hold: the six world labels, ``wall`` and ``agent``.
VOCABULARY: tuple[str, ...] = tuple(CHAR_TO_LABEL.values())


@dataclass(frozen=True)
class Transition:
    """One recorded step. ``next`` is None when the line has no ``next`` (predict input)."""

    shape: tuple[int, int]
    percept: tuple[str, ...]
    action: str
    next: tuple[str, ...] | None = None
    line: int = 0


def read_transitions(path: str | Path, require_next: bool = True) -> list[Transition]:
    """Every transition of the file at ``path``, checked; blank lines are skipped.

    With ``require_next=False`` the ``next`` key may be missing (``lead1 predict`` input).
    Raises InputError (file and line named) on the first bad line, on contradictory
    lines, and on a file without any transition.
    """
    path = Path(path)
    text = read_text(path, "transitions")
    out: list[Transition] = []
    first: Transition | None = None
    seen: dict[tuple, Transition] = {}
    for no, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        t = parse_line(raw, path, no, require_next)
        if first is None:
            first = t
        elif t.shape != first.shape:
            raise InputError(f"{where(path, no, 'shape')}: shape {list(t.shape)} differs from "
                             f"shape {list(first.shape)} on line {first.line}")
        if t.next is not None:
            key = (t.percept, t.action)
            old = seen.get(key)
            if old is None:
                seen[key] = t
            elif old.next != t.next:
                cell = next(i for i, (a, b) in enumerate(zip(old.next, t.next)) if a != b)
                raise InputError(
                    f"{where(path, no)}: contradicts line {old.line}: same percept and action "
                    f"'{t.action}', but next cell {cell} (0-based) is '{old.next[cell]}' on "
                    f"line {old.line} and '{t.next[cell]}' on line {no}")
        out.append(t)
    if not out:
        raise InputError(f"{path}: no transitions in the file")
    return out


def parse_line(raw: str, path, no: int, require_next: bool = True) -> Transition:
    """One line of a transitions file as a Transition; InputError naming ``path:no``."""
    try:
        obj = json.loads(raw)
    except json.JSONDecodeError as e:
        raise InputError(f"{where(path, no)}: malformed JSON ({e.msg} at column {e.colno})") from None
    if not isinstance(obj, dict):
        raise InputError(f"{where(path, no)}: expected a JSON object, got {type(obj).__name__}")
    keys = ("shape", "percept", "action") + (("next",) if require_next else ())
    for key in keys:
        if key not in obj:
            raise InputError(f"{where(path, no)}: missing key '{key}'")
    shape = obj["shape"]
    if (not isinstance(shape, list) or len(shape) != 2
            or not all(isinstance(x, int) and not isinstance(x, bool) and x > 0 for x in shape)):
        raise InputError(f"{where(path, no, 'shape')}: expected [H, W] of positive integers, "
                         f"got {json.dumps(shape)}")
    h, w = shape
    percept = _percept(obj["percept"], h * w, path, no, "percept")
    action = obj["action"]
    if action not in ACTIONS:
        raise InputError(f"{where(path, no, 'action')}: unknown action {json.dumps(action)} "
                         f"(one of {', '.join(ACTIONS)})")
    nxt = obj.get("next")
    if nxt is not None or require_next:
        nxt = _percept(nxt, h * w, path, no, "next")
    return Transition((h, w), percept, action, nxt, no)


def _percept(value, n: int, path, no: int, field: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise InputError(f"{where(path, no, field)}: expected a list of {n} labels, "
                         f"got {json.dumps(value)}")
    if len(value) != n:
        raise InputError(f"{where(path, no, field)}: {len(value)} labels, but the shape "
                         f"needs {n}")
    for i, lab in enumerate(value):
        if lab not in VOCABULARY:
            raise InputError(f"{where(path, no, field)}: cell {i} (0-based): "
                             f"{json.dumps(lab)} is not a label ({', '.join(VOCABULARY)})")
    return tuple(value)


def transition_json(t: Transition) -> str:
    """The one-line JSON form of ``t`` (no ``next`` key when it has none)."""
    obj = {"shape": list(t.shape), "percept": list(t.percept), "action": str(t.action)}
    if t.next is not None:
        obj["next"] = list(t.next)
    return json.dumps(obj)


def write_lines(path: str | Path, lines: Iterable[str]) -> None:
    """Write ``lines`` (each without newline) to ``path`` whole or not at all."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            for line in lines:
                f.write(line + "\n")
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_transitions(path: str | Path, transitions: Iterable[Transition]) -> None:
    """Write a transitions file (whole or not at all)."""
    write_lines(path, (transition_json(t) for t in transitions))
