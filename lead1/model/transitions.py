"""Transitions files: recorded ``<percept, action, next percept>`` triples (docs/formats.md).

One JSON object a line, UTF-8::

    {"shape": [3, 3], "percept": ["ground", ...], "action": "right", "next": [...]}

with H*W labels row by row, then, if the line has ``"attributes": ["carrying", ...]``, one
value per attribute. Labels and actions are whatever the file has (any non-empty string
but the label ``unknown``, which stands for "no prediction");
a model's vocabulary is built from them (:func:`file_vocabulary`).
:func:`read_transitions` checks every line and raises one
:class:`~lead1.errors.InputError` naming the file and line for the first problem:
malformed JSON, a missing key, a label or action that is not a non-empty string, a
percept of the wrong length, a shape or attributes that differ from the first line's, or
two lines with the same percept and action but different next percepts (both lines are
named). :func:`write_transitions` writes such a file, whole or not at all.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from lead1.errors import InputError, json_reason, where
from lead1.inputs import read_text
from lead1.model.vocabulary import PAPER_ACTIONS, PAPER_LABELS, Vocabulary


#: what the learner predicts for a cell it has no prediction for; no label of a file
UNKNOWN = "unknown"


@dataclass(frozen=True)
class Transition:
    """One recorded step. ``next`` is None when the line has no ``next`` (predict input);
    ``attributes`` names the percept's values after its H*W grid cells."""

    shape: tuple[int, int]
    percept: tuple[str, ...]
    action: str
    next: tuple[str, ...] | None = None
    line: int = 0
    attributes: tuple[str, ...] = ()


def read_transitions(path: str | Path, require_next: bool = True,
                     what: str = "transitions") -> list[Transition]:
    """Every transition of the file at ``path``, checked; blank lines are skipped.

    With ``require_next=False`` the ``next`` key may be missing (``lead1 predict`` input).
    Raises InputError (file and line named) on the first bad line, on contradictory
    lines, and on a file without any transition.
    """
    path = Path(path)
    text = read_text(path, what)   # bounded, regular files only (lead1.inputs)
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
        elif t.attributes != first.attributes:
            raise InputError(f"{where(path, no, 'attributes')}: {list(t.attributes)} differ "
                             f"from {list(first.attributes)} on line {first.line}")
        if t.next is not None:
            key = (t.percept, t.action)
            old = seen.get(key)
            if old is None:
                seen[key] = t
            elif old.next != t.next:
                cell = next(i for i, (a, b) in enumerate(zip(old.next, t.next)) if a != b)
                raise InputError(
                    f"{where(path, no)}: contradicts line {old.line}: same percept and action "
                    f"'{t.action}', but next cell {cell + 1} is '{old.next[cell]}' on "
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
        raise InputError(f"{where(path, no)}: malformed JSON ({json_reason(e)})") from None
    except RecursionError:
        raise InputError(f"{where(path, no)}: JSON nested too deeply") from None
    except ValueError:      # an integer of more than 4,300 digits (Python's bound)
        raise InputError(f"{where(path, no)}: malformed JSON (an integer too long to "
                         f"read)") from None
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
    attributes = obj.get("attributes", [])
    if (not isinstance(attributes, list)
            or not all(isinstance(a, str) and a for a in attributes)
            or len(set(attributes)) != len(attributes)):
        raise InputError(f"{where(path, no, 'attributes')}: expected a list of distinct "
                         f"non-empty names, got {json.dumps(attributes)}")
    n = h * w + len(attributes)
    percept = _percept(obj["percept"], n, path, no, "percept", attributes)
    action = obj["action"]
    if not isinstance(action, str) or not action:
        raise InputError(f"{where(path, no, 'action')}: expected an action name (a non-empty "
                         f"string), got {json.dumps(action)}")
    if not _text(action):
        raise InputError(f"{where(path, no, 'action')}: {json.dumps(action)} holds a lone "
                         f"surrogate (\\ud800-\\udfff), which is no character")
    nxt = obj.get("next")
    if nxt is not None or require_next:
        nxt = _percept(nxt, n, path, no, "next", attributes)
    return Transition((h, w), percept, action, nxt, no, tuple(attributes))


def _percept(value, n: int, path, no: int, field: str, attributes) -> tuple[str, ...]:
    k = len(attributes)
    extra = f" and {k} attribute{'s' if k > 1 else ''}" if k else ""
    if not isinstance(value, list):
        raise InputError(f"{where(path, no, field)}: expected a list of {n} labels, "
                         f"got {json.dumps(value)}")
    if len(value) != n:
        raise InputError(f"{where(path, no, field)}: {len(value)} labels, but the shape"
                         f"{extra} needs {n}")
    for i, lab in enumerate(value):
        if not isinstance(lab, str) or not lab:
            raise InputError(f"{where(path, no, field)}: cell {i + 1}: "
                             f"{json.dumps(lab)} is not a label (a non-empty string)")
        if not _text(lab):
            raise InputError(f"{where(path, no, field)}: cell {i + 1}: {json.dumps(lab)} "
                             f"holds a lone surrogate (\\ud800-\\udfff), which is no "
                             f"character")
        if lab == UNKNOWN:
            raise InputError(f"{where(path, no, field)}: cell {i + 1}: the label "
                             f"\"{UNKNOWN}\" is reserved: it stands for no prediction")
    return tuple(value)


def _text(s: str) -> bool:
    """True unless ``s`` holds a lone surrogate (JSON's ``"\\ud800"``): no character,
    not UTF-8, and nothing Prolog can hold as an atom."""
    try:
        s.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def file_vocabulary(transitions: Sequence[Transition], wraps: bool | None = None) -> Vocabulary:
    """The vocabulary of a model learned from ``transitions`` (all of one shape).

    Actions: the paper's order when they are some of the paper's four, else the order
    of first appearance. Labels: those the percepts and next percepts show, in the
    paper's order when they are some of the paper's, else in order of first appearance.
    ``wraps`` None: the view wraps iff actions and labels are the paper's (its views are
    tori seen egocentrically).
    """
    first = transitions[0]
    actions = list(dict.fromkeys(t.action for t in transitions))
    if set(actions) <= set(PAPER_ACTIONS):
        actions = [a for a in PAPER_ACTIONS if a in actions]
    seen: dict[str, None] = {}
    for t in transitions:
        seen.update(dict.fromkeys(t.percept))
        if t.next is not None:
            seen.update(dict.fromkeys(t.next))
    labels = list(seen)
    paper = set(labels) <= set(PAPER_LABELS) and set(actions) <= set(PAPER_ACTIONS)
    if set(labels) <= set(PAPER_LABELS):
        labels = [lab for lab in PAPER_LABELS if lab in seen]
    return Vocabulary(first.shape, tuple(actions), tuple(labels), first.attributes,
                      paper if wraps is None else wraps)


def transition_json(t: Transition) -> str:
    """The one-line JSON form of ``t`` (no ``next`` key when it has none, no
    ``attributes`` key when it has none)."""
    obj = {"shape": list(t.shape)}
    if t.attributes:
        obj["attributes"] = list(t.attributes)
    obj.update({"percept": list(t.percept), "action": str(t.action)})
    if t.next is not None:
        obj["next"] = list(t.next)
    return json.dumps(obj)


def write_transitions(path: str | Path, transitions: Iterable[Transition],
                      whole: bool = True) -> None:
    """Write a transitions file (whole or not at all, :mod:`lead1.outputs`).

    ``whole=False``: ``path`` is already a temporary file of
    :func:`lead1.outputs.whole_path`, written as it is (a temporary of a temporary would
    outlive a kill); an OSError is left to that block, which names the real output."""
    from lead1.outputs import write_lines

    lines = (transition_json(t) for t in transitions)
    if whole:
        write_lines(path, lines)
        return
    with open(path, "w", encoding="utf-8") as fh:
        for line in lines:
            fh.write(line + "\n")
