"""The readable forms of a world model's trees: ``lead1 rules show`` and ``lead1 rules diff``.

The laws are the learner's own reading of its trees, one call per action
(``lead1_api:action_laws/3``, ``prolog/learner/tree_laws.pl``): every cell's tree
restricted to the action, in the absolute form and in two readings relative to the
agent and the cell (offsets in (rows, columns), wrapping around the view's edges only
where the view wraps), with a legend naming the cell each reference stands for. This
module groups cells by those readings, so that cells following one law are said once,
and puts the laws in words; it computes no reading of its own (scikit-learn's exporter
reads the fitted tree the same way).

Forms are nested tuples: ``("class", L)``, ``("copy", Ref)``, ``("none",)``, ``("split",
Ref, ((V, T), ...), T)``; Ref ``("A", dr, dc)`` (from the agent's cell), ``("C", dr,
dc)`` (from the cell), ``("R", k, 0)`` (the cell's position k quarter turns about the
agent), ``("T", j, 0)`` (attribute cell j); in the absolute form Ref is a cell number.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from lead1.model.vocabulary import Vocabulary, paper_vocabulary

_Q_LAWS = "lead1_api:action_laws(M, A, Laws)"


def _vocab(vocab) -> Vocabulary:
    return vocab if isinstance(vocab, Vocabulary) else paper_vocabulary(tuple(vocab))


NONE = ("none",)


def _tuples(x):
    return tuple(_tuples(y) for y in x) if isinstance(x, list) else x


@dataclass(frozen=True)
class Law:
    """One cell's tree after one action, as the learner reads it."""

    absolute: tuple                 # restricted to the action, absolute cells
    agent: tuple                    # tests relative to the agent's cell
    cell: tuple                     # tests relative to the cell itself
    legend: dict                    # Ref -> the absolute cell it stands for


def action_laws(model, action: str) -> dict[int, Law]:
    """Every cell's :class:`Law` after ``action`` (1-based cells), in one bridge call."""
    from lead1.model.bridge import query_once

    laws = query_once(_Q_LAWS, {"M": model.name, "A": str(action)})["Laws"]
    return {c: Law(_tuples(ab), _tuples(ag), _tuples(ce),
                   {_tuples(ref): j for ref, j in leg})
            for c, ab, ag, ce, leg in laws}


def _attribute_name(j: int, vocab) -> str:
    v = _vocab(vocab)
    return v.attributes[j - v.grid_cells - 1]


def cell_name(j: int, vocab) -> str:
    """``cell J`` for a grid cell, ``attribute NAME`` for an attribute."""
    v = _vocab(vocab)
    return f"cell {j}" if j <= v.grid_cells else f"attribute {_attribute_name(j, v)}"


_SIDE = {(0, 1): "right of", (0, -1): "left of", (-1, 0): "above", (1, 0): "below"}
_NEIGHBOUR = {(0, 1): "its right neighbour", (0, -1): "its left neighbour",
              (-1, 0): "the cell above it", (1, 0): "the cell below it", (0, 0): "itself"}


# a copy of the cell at the predicted cell's position rotated K quarter turns about the
# agent (on the page: a quarter turn takes the cell above the agent to its left)
_TURNED = {1: "a quarter turn anticlockwise", 2: "half a turn", 3: "a quarter turn clockwise"}

# "leftward"/"rightward", not "left"/"right": those name the turning actions here
_AHEAD = {(-1, 0): "in front of", (1, 0): "behind", (0, 1): "rightward of",
          (0, -1): "leftward of"}


def _facing_up(vocab) -> bool:
    """A view that turns with an agent facing up (MiniGrid's: it has ``forward``): rows
    are then ahead/behind, and offsets are worded so."""
    return "forward" in _vocab(vocab).actions


def _offset_words(dr: int, dc: int) -> str:
    """(rows, columns) as ahead/behind, rightward/leftward of a view facing up."""
    parts = []
    if dr:
        parts.append(f"{abs(dr)} {'ahead' if dr < 0 else 'behind'}")
    if dc:
        parts.append(f"{abs(dc)} {'rightward' if dc > 0 else 'leftward'}")
    # "3 behind it", "2 ahead of it", "2 ahead, 1 leftward of it"
    return ", ".join(parts) + (" " if dc == 0 and dr > 0 else " of ")


def _ref_text(ref, cell: int | None, vocab, legend: dict) -> str:
    """Words for a cell reference; with the cell number (from the ``legend``) when it is
    one fixed cell."""
    kind, dr, dc = ref
    if kind == "T":
        return cell_name(dr, vocab)
    if kind == "R":
        words = f"the cell {_TURNED[dr]} of it about the agent"
        if cell is not None:
            words += f" (cell {legend[ref]})"
        return words
    if kind != "T" and _facing_up(vocab) and (dr, dc) != (0, 0):
        if kind == "A":
            words = (f"the cell {_AHEAD[(dr, dc)]} the agent" if (dr, dc) in _AHEAD else
                     f"the cell {_offset_words(dr, dc)}the agent")
            return f"{words} (cell {legend[ref]})"
        words = ("the cell ahead of it" if (dr, dc) == (-1, 0) else
                 "the cell behind it" if (dr, dc) == (1, 0) else
                 f"the cell {_offset_words(dr, dc)}it")
        if cell is not None:
            words += f" (cell {legend[ref]})"
        return words
    if kind == "A":
        if (dr, dc) == (0, 0):
            words = "the agent's cell"
        elif (dr, dc) in _SIDE:
            words = f"the cell {_SIDE[(dr, dc)]} the agent"
        else:
            words = f"the cell at offset ({dr:+d}, {dc:+d}) from the agent"
        return f"{words} (cell {legend[ref]})"
    words = _NEIGHBOUR.get((dr, dc), f"the cell at offset ({dr:+d}, {dc:+d}) from it")
    if cell is not None:
        words += f" (cell {legend[ref]})"
    return words


def _leaf_text(t, cell, vocab, legend: dict) -> str | None:
    if t[0] == "class":
        return f"becomes {t[1]}"
    if t[0] == "copy":
        if t[1][0] == "cell":
            return f"takes the label of {cell_name(t[1][1], vocab)}"
        if t[1][0] == "C" and t[1][1:] == (0, 0):
            return "keeps its label"
        return f"takes the label of {_ref_text(t[1], cell, vocab, legend)}"
    if t[0] == "none":
        return "no prediction"
    return None


def describe(t, cell: int | None, vocab, legend: dict, indent: str = "") -> list[str]:
    """Lines saying what template ``t`` does; ``cell`` None for a group of cells (whose
    first cell's ``legend`` names the cells relative to the agent)."""
    leaf = _leaf_text(t, cell, vocab, legend)
    if leaf is not None:
        return [indent + leaf]
    _, ref, bs, o = t
    what = _ref_text(ref, cell, vocab, legend)
    groups: dict = {}
    for v, sub in bs:
        groups.setdefault(sub, []).append(v)
    o_leaf = _leaf_text(o, cell, vocab, legend)
    if len(groups) == 1 and o != NONE and o_leaf is not None:
        (sub, vals), = groups.items()
        sub_leaf = _leaf_text(sub, cell, vocab, legend)
        if sub_leaf == "keeps its label":
            return [f"{indent}unless {what} is {'/'.join(vals)}, {o_leaf}; if it is, {sub_leaf}"]
        if sub_leaf is not None:
            return [f"{indent}if {what} is {'/'.join(vals)}, {sub_leaf}; otherwise {o_leaf}"]
    lines = []
    for sub, vals in groups.items():
        head = f"{indent}if {what} is {'/'.join(vals)}:"
        sub_lines = describe(sub, cell, vocab, legend, indent + "    ")
        if len(sub_lines) == 1:
            lines.append(f"{head} {sub_lines[0].strip()}")
        else:
            lines.append(head)
            lines.extend(sub_lines)
    sub_lines = describe(o, cell, vocab, legend, indent + "    ")
    if len(sub_lines) == 1:
        lines.append(f"{indent}otherwise: {sub_lines[0].strip()}")
    else:
        lines.append(f"{indent}otherwise:")
        lines.extend(sub_lines)
    return lines


def cell_ranges(cells) -> str:
    """``[1, 2, 3, 5]`` -> ``"1-3, 5"``."""
    cells = sorted(cells)
    parts, i = [], 0
    while i < len(cells):
        j = i
        while j + 1 < len(cells) and cells[j + 1] == cells[j] + 1:
            j += 1
        parts.append(str(cells[i]) if i == j else f"{cells[i]}-{cells[j]}")
        i = j + 1
    return ", ".join(parts)


def _cells_text(cells, vocab) -> str:
    v = _vocab(vocab)
    cells = sorted(cells)
    grid = [c for c in cells if c <= v.grid_cells]
    attrs = [cell_name(c, v) for c in cells if c > v.grid_cells]
    parts = []
    if len(grid) == 1:
        parts.append(f"cell {grid[0]}")
    elif grid:
        parts.append(f"cells {cell_ranges(grid)} ({len(grid)} cells)")
    parts.extend(attrs)
    return ", ".join(parts)


def group_laws(laws: dict[int, Law], vocab):
    """Cells grouped by the relative law they follow after one action (``laws``, from
    :func:`action_laws`).

    Returns ``(groups, unchanged, unknown)``: groups a list of ``(template, cells)``,
    largest first (a template said once for all its cells; an attribute is a group of its
    own), unchanged the cells that always keep their label, unknown the cells without any
    prediction for the action. A cell joins the group of whichever of its two readings
    (tests relative to the agent, or to the cell) more cells share.
    """
    v = _vocab(vocab)
    n = v.grid_cells
    unknown = [c for c, law in laws.items() if law.absolute == NONE]
    keep = ("copy", ("C", 0, 0))
    keys = {}
    for c, law in laws.items():
        if law.absolute == NONE:
            continue
        if c > n:
            keys[c] = (("T", c, law.agent),) * 2
        else:
            keys[c] = (law.agent, law.cell)
    count: dict = {}
    for k1, k2 in keys.values():
        count[k1] = count.get(k1, 0) + 1
        if k2 != k1:
            count[k2] = count.get(k2, 0) + 1
    chosen: dict = {}
    for c, (k1, k2) in keys.items():
        key = k2 if count[k2] > count[k1] else k1
        chosen.setdefault(key, []).append(c)
    unchanged = chosen.pop(keep, [])
    for c in range(n + 1, v.size + 1):
        unchanged.extend(chosen.pop(("T", c, keep), []))
    groups = [((k[2] if k[0] == "T" else k), cells) for k, cells in chosen.items()]
    groups.sort(key=lambda kv: (-len(kv[1]), min(kv[1])))
    return groups, sorted(unchanged), unknown


def describe_rules(model, actions: Sequence[str] | None = None, title: str = "") -> str:
    """The readable action definitions of a model (``lead1 rules show``), for ``actions``
    (default: all of the vocabulary's)."""
    v = model.vocabulary
    trees = model.trees()
    h, w = v.shape
    n = h * w
    agent = (h // 2) * w + w // 2 + 1
    attrs = ""
    if v.attributes:
        names = ", ".join(f"{a} (cell {n + i + 1})" for i, a in enumerate(v.attributes))
        attrs = f", then the attribute{'s' if len(v.attributes) > 1 else ''} {names}"
    out = [f"{title}{h}x{w} view, cells 1..{n} row by row{attrs}, the agent at cell {agent}; "
           f"{len(trees)} of {v.size} cells have a tree",
           "offsets are (rows, columns) and wrap around the view's edges" if v.wraps
           else "offsets are (rows, columns) within the view"]
    for action in (v.actions if actions is None else actions):
        laws = action_laws(model, action)
        groups, unchanged, unknown = group_laws(laws, v)
        changed = sum(len(cells) for _, cells in groups)
        out.append("")
        out.append(f"{action}: {changed} cells may change, {len(unchanged)} keep their label, "
                   f"{len(unknown)} without a prediction")
        for template, cells in groups:
            cell = cells[0] if len(cells) == 1 else None
            lines = describe(template, cell, v, laws[cells[0]].legend, "      ")
            label = "every cell" if len(cells) == n and max(cells) <= n else _cells_text(cells, v)
            if len(lines) == 1:
                out.append(f"  {label}: {lines[0].strip()}")
            else:
                out.append(f"  {label}:")
                out.extend(lines)
        if unchanged:
            out.append(f"  keep their label: {_cells_text(unchanged, v)}")
        if unknown:
            out.append(f"  no prediction: {_cells_text(unknown, v)}")
    return "\n".join(out)


def _labels_in(t, acc: set) -> set:
    if t[0] == "class":
        acc.add(t[1])
    elif t[0] == "split":
        for v, s in t[2]:
            acc.add(v)
            _labels_in(s, acc)
        _labels_in(t[3], acc)
    return acc


def _leaf_equal(a, b, allowed) -> bool:
    if a == b:
        return True
    if a[0] == "class" and b[0] == "copy":
        return allowed(b[1]) == {a[1]}
    if a[0] == "copy" and b[0] == "class":
        return allowed(a[1]) == {b[1]}
    if a[0] == "copy" and b[0] == "copy":
        sa, sb = allowed(a[1]), allowed(b[1])
        return len(sa) == 1 and sa == sb
    return False


def first_difference(a, b, vocabulary) -> tuple[dict, tuple, tuple] | None:
    """Where two restricted trees disagree on some percept over ``vocabulary``.

    None if they agree on every percept; else ``(conditions, leaf_a, leaf_b)`` with
    conditions ``{cell: frozenset of labels}``, the labels the differing region allows.
    """
    vocab = frozenset(vocabulary) | _labels_in(a, set()) | _labels_in(b, set())

    def go(a, b, cons):
        allowed = lambda j: cons.get(j, vocab)  # noqa: E731
        t = a if a[0] == "split" else b if b[0] == "split" else None
        if t is None:
            return None if _leaf_equal(a, b, allowed) else (cons, a, b)
        _, j, bs, o = t
        here = allowed(j)
        for v, sub in list(bs) + [(None, o)]:
            vals = frozenset([v]) if v is not None else here - {x for x, _ in bs}
            vals &= here
            if not vals:
                continue
            nc = dict(cons)
            nc[j] = vals
            na, nb = (sub, b) if t is a else (a, sub)
            r = go(na, nb, nc)
            if r is not None:
                return r
        return None
    return go(a, b, {})


def _conditions_text(cons: dict, labels, vocab) -> str:
    parts = []
    for j, vals in sorted(cons.items()):
        name = cell_name(j, vocab)
        if len(vals) == 1:
            parts.append(f"{name} is {next(iter(vals))}")
        else:
            missing = sorted(set(labels) - vals)
            parts.append(f"{name} is not {'/'.join(missing)}" if missing
                         else f"{name} is any label")
    return " and ".join(parts) if parts else "always"


def diff_rules(model_a, model_b, name_a: str, name_b: str,
               labels: Sequence[str] | None = None,
               actions: Sequence[str] | None = None) -> str:
    """``lead1 rules diff``: per cell and action identical, different or only in one.

    ``labels`` the labels a cell may hold (default the vocabulary's), ``actions`` those
    compared (default the vocabulary's).
    """
    v = model_a.vocabulary
    labels = v.labels if labels is None else labels
    same, diff, only_a, only_b = {}, [], [], []
    for action in (v.actions if actions is None else actions):
        laws_a, laws_b = action_laws(model_a, action), action_laws(model_b, action)
        for c in range(1, v.size + 1):
            ta, tb = laws_a[c].absolute, laws_b[c].absolute
            if ta == NONE and tb == NONE:
                continue
            if tb == NONE:
                only_a.append((c, action))
            elif ta == NONE:
                only_b.append((c, action))
            else:
                d = first_difference(ta, tb, labels)
                if d is None:
                    same.setdefault(action, []).append(c)
                else:
                    diff.append((c, action, d))
    n_same = sum(len(x) for x in same.values())
    total = n_same + len(diff) + len(only_a) + len(only_b)
    out = [f"{name_a} vs {name_b}: {total} cell-action rules: {n_same} identical, "
           f"{len(diff)} different, {len(only_a)} only in {name_a}, {len(only_b)} only in {name_b}"]
    if diff:
        out.append("different:")
        for c, action, (cons, la, lb) in diff:
            sa = _leaf_text(_abs_leaf(la, c), c, v, {})
            sb = _leaf_text(_abs_leaf(lb, c), c, v, {})
            out.append(f"  {cell_name(c, v)}, {action}: when {_conditions_text(cons, labels, v)}: "
                       f"{name_a} {sa}, {name_b} {sb}")
    for name, only in ((name_a, only_a), (name_b, only_b)):
        if only:
            out.append(f"only in {name}:")
            by_action: dict = {}
            for c, action in only:
                by_action.setdefault(action, []).append(c)
            for action, cells in by_action.items():
                out.append(f"  {action}: {_cells_text(cells, v)}")
    if same:
        out.append("identical:")
        for action, cells in same.items():
            out.append(f"  {action}: {_cells_text(cells, v)}")
    return "\n".join(out)


def _abs_leaf(t, cell: int):
    """A leaf with an absolute copy source, worded as "the label of cell J"."""
    if t[0] == "copy" and t[1] == cell:
        return ("copy", ("C", 0, 0))
    if t[0] == "copy":
        return ("copy", ("cell", t[1]))
    return t
