"""The Python face of a learned world model: one decision tree per percept cell, in Prolog.

A :class:`WorldModel` names a model in the Prolog side (experience store, trees, shape);
every operation is one bridge call with a constant query string. Cells are 0-based here
(Python lists) and 1-based in Prolog and in model files::

    m = WorldModel("agent", (5, 5), search="shallowest")
    m.add(percept, "right", next_percept)     # True if the triple is new
    m.learn()                                 # build every cell's tree
    m.predict(percept, "right")               # list of labels, None where unknown
    m.update(percept, "right", next_percept)  # add and rebuild the trees that mispredict
    m.save("model.pl"); m.load("model.pl")

Two WorldModel objects with the same name share one Prolog-side model; a new object
starts it empty.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from lead1.errors import InputError, where

#: search orders: the paper's, the shallowest tree (with the frame rule), and shallowest without it
SEARCHES = ("paper", "shallowest", "shallowest_plain")

# the options update_model/5 rebuilds with (learn_model/2 stores them too)
_OPTIONS = ("( current_predicate(tree:model_option/3) -> "
            "forall(member([_K, _V], Opts), ( retractall(tree:model_option(M, _K, _)), "
            "assertz(tree:model_option(M, _K, _V)) )) ; true )")
_Q_CLEAR = ("( current_predicate(experience:clear_experience/1) -> experience:clear_experience(M) "
            "; true ), rules:clear_model_trees(M), rules:set_model_shape(M, H, W), " + _OPTIONS)
_Q_PUT = "rules:put_model_tree_list(M, Trees), " + _OPTIONS
_Q_ADD = ("catch((experience:add_transition(M, P, A, N, New), Old = []), "
          "error(lead1_contradiction(_, _, Old, _), _), New = contradiction)")
_Q_LEARN = "rules:learn_options(Pairs, _Opts), tree:learn_model(M, _Opts)"
_Q_UPDATE = "tree:update_model(M, P, A, N, Rebuilt)"
_Q_PREDICT = "tree:predict_percept(M, P, A, N)"
_Q_SAVE = "rules:save_model(M, F)"
_Q_LOAD = ("catch((rules:load_model(M, F), rules:model_shape(M, H, W), E = none, L = 0, Msg = '', "
           + _OPTIONS + "), "
           "error(lead1_model_file(_, L, Msg), _), (E = bad, H = 0, W = 0))")
_Q_TREES = "rules:model_tree_list(M, Trees)"
_Q_TRIPLES = "experience:experience_triples(M, Triples)"
_Q_ADD_MANY = "experience:add_transitions(M, Triples, Added)"
_Q_STATS = ("( current_predicate(experience:transition_count/2) -> experience:transition_count(M, N) "
            "; N = 0 ), "
            "aggregate_all(bag(_C), tree:model_tree(M, _C, _), Cells), "
            "( current_predicate(tree:model_stats/2), experience:transition_count(M, _K), _K > 0 "
            "-> tree:model_stats(M, S) ; S = _{} )")


def experience_path(model_path: str | Path) -> Path:
    """Where the experience of model file ``M.pl`` is kept: ``M.experience.jsonl`` (a
    transitions file), so that a model loaded later keeps refining the same trees."""
    p = Path(model_path)
    return p.with_name(p.stem + ".experience.jsonl")


class ContradictionError(InputError):
    """The same percept and action were already followed by a different next percept."""

    def __init__(self, message: str, old_next: tuple[str, ...]):
        super().__init__(message)
        self.old_next = old_next


@dataclass
class WorldModel:
    """A world model named ``name`` for views of ``shape`` (rows, columns).

    ``max_depth`` is BuildTree's MaxDepth (tests on a path), ``search`` the search order
    (``paper`` or ``shallowest``, SPEC section 4), ``node_budget`` the most node
    expansions per tree and ``time_limit`` the seconds per tree (None: no limit); a cell
    whose search runs out keeps no tree and predicts None.
    """

    name: str
    shape: tuple[int, int]
    max_depth: int = 3
    search: str = "paper"
    node_budget: int | None = None
    time_limit: float | None = None
    last_learn_seconds: float = field(default=0.0, init=False)

    def __post_init__(self):
        self.shape = _check_shape(self.shape, "shape")
        if not isinstance(self.max_depth, int) or self.max_depth < 0:
            raise InputError(f"max_depth: expected an integer >= 0, got {self.max_depth!r}")
        if self.search not in SEARCHES:
            raise InputError(f"search: expected one of {', '.join(SEARCHES)}, got {self.search!r}")
        if self.node_budget is not None and (not isinstance(self.node_budget, int) or self.node_budget <= 0):
            raise InputError(f"node_budget: expected a positive integer, got {self.node_budget!r}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise InputError(f"time_limit: expected a positive number of seconds, got {self.time_limit!r}")
        self.clear()

    @property
    def cells(self) -> int:
        return self.shape[0] * self.shape[1]

    def _q(self, query: str, **inputs) -> dict:
        from lead1.prolog import query_once
        return query_once(query, {"M": self.name, **inputs})

    def clear(self) -> None:
        """Forget every transition and tree of this model (the shape stays)."""
        self._q(_Q_CLEAR, H=self.shape[0], W=self.shape[1], Opts=self._option_pairs())

    def _option_pairs(self) -> list[list]:
        return [["max_depth", self.max_depth], ["search", self.search],
                ["node_budget", "inf" if self.node_budget is None else self.node_budget],
                ["time_limit", "inf" if self.time_limit is None else float(self.time_limit)]]

    def add(self, percept: Sequence[str], action: str, next: Sequence[str]) -> bool:
        """Store one transition; True if it was new. Raises ContradictionError."""
        p, n = self._percept(percept), self._percept(next)
        r = self._q(_Q_ADD, P=p, A=str(action), N=n)
        new = r["New"]
        if new == "contradiction":
            old = tuple(r["Old"])
            cell = next_diff(old, n)
            raise ContradictionError(
                f"contradictory transition: after '{action}' in the same percept, cell {cell} "
                f"(0-based) was '{old[cell]}' before and is '{n[cell]}' now", old)
        return new is True or new == "true"

    def learn(self) -> None:
        """Build every cell's tree from all stored transitions (replacing the old trees)."""
        pairs = [["max_depth", self.max_depth], ["search", self.search]]
        if self.node_budget is not None:
            pairs.append(["node_budget", self.node_budget])
        if self.time_limit is not None:
            pairs.append(["time_limit", float(self.time_limit)])
        t0 = time.perf_counter()
        self._q(_Q_LEARN, Pairs=pairs)
        self.last_learn_seconds = time.perf_counter() - t0

    def update(self, percept: Sequence[str], action: str, next: Sequence[str]) -> list[int]:
        """Add a transition and rebuild only the trees that mispredict it.

        Returns the rebuilt cells, 0-based.
        """
        r = self._q(_Q_UPDATE, P=self._percept(percept), A=str(action), N=self._percept(next))
        rebuilt = r["Rebuilt"]
        if isinstance(rebuilt, int):  # a count, if that is what the learner returns
            return list(range(rebuilt))
        return [c - 1 for c in rebuilt]

    def predict(self, percept: Sequence[str], action: str) -> list[str | None]:
        """The predicted next percept: a label per cell, None where the model has none."""
        r = self._q(_Q_PREDICT, P=self._percept(percept), A=str(action))
        return [None if lab == "unknown" else lab for lab in r["N"]]

    def save(self, path: str | Path) -> None:
        """Write the model file (SPEC section 8), whole or not at all."""
        self._q(_Q_SAVE, F=str(Path(path)))

    def load(self, path: str | Path) -> None:
        """Replace this model's trees (and goal test) by those of a model file.

        The shape becomes the file's. The experience store is left as it was. A damaged
        file raises InputError naming the file and line.
        """
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: no such model file")
        r = self._q(_Q_LOAD, F=str(path), Opts=self._option_pairs())
        if r["E"] != "none":
            line = r["L"] or None
            raise InputError(f"{where(path, line)}: damaged model file: {r['Msg']}")
        self.shape = (r["H"], r["W"])

    def experience(self) -> list[tuple[tuple[str, ...], str, tuple[str, ...]]]:
        """Every stored transition, in order of arrival, as (percept, action, next)."""
        return [(tuple(p), a, tuple(n)) for p, a, n in self._q(_Q_TRIPLES)["Triples"]]

    def add_many(self, triples) -> int:
        """Store many (percept, action, next) transitions in one call; how many were new.

        The trees are left as they are (call :meth:`learn` to rebuild them).
        """
        data = [[self._percept(p), str(a), self._percept(n)] for p, a, n in triples]
        return int(self._q(_Q_ADD_MANY, Triples=data)["Added"])

    def save_experience(self, path: str | Path) -> None:
        """Write the stored transitions as a transitions file (SPEC section 8), whole."""
        from lead1.transitions import Transition, write_transitions

        write_transitions(path, (Transition(self.shape, p, a, n)
                                 for p, a, n in self.experience()))

    def load_experience(self, path: str | Path) -> int:
        """Add the transitions of a transitions file to the store; how many were new."""
        from lead1.transitions import read_transitions

        ts = read_transitions(path)
        if ts and tuple(ts[0].shape) != tuple(self.shape):
            raise InputError(f"{path}: transitions of shape {ts[0].shape} for a model of "
                             f"shape {self.shape}")
        return self.add_many((t.percept, t.action, t.next) for t in ts)

    def trees(self) -> dict[int, list]:
        """Every cell's tree as nested lists, keyed by 1-based cell (see rules:model_tree_list/2)."""
        return {cell: tree for cell, tree in self._q(_Q_TREES)["Trees"]}

    def set_trees(self, trees: dict[int, list]) -> None:
        """Replace every tree by ``trees`` (the form :meth:`trees` gives), e.g. hand-built."""
        self._q(_Q_PUT, Trees=[[c, t] for c, t in sorted(trees.items())], Opts=self._option_pairs())

    def stats(self) -> dict:
        """``transitions`` stored, ``trees`` built, ``without_tree`` (0-based cells), ``shape``,
        ``learn_seconds``, and ``learner``: what the last learn or update did, from
        tree:model_stats/2 (``nodes``, ``cache_hits``, ``failed`` and ``exhausted`` cells,
        1-based, ``seconds``, ...; empty before any learning).
        """
        r = self._q(_Q_STATS)
        have = set(r["Cells"])
        return {
            "learner": dict(r["S"]),
            "shape": self.shape,
            "transitions": r["N"],
            "trees": len(have),
            "without_tree": [c - 1 for c in range(1, self.cells + 1) if c not in have],
            "learn_seconds": self.last_learn_seconds,
        }

    def _percept(self, percept: Sequence[str]) -> list[str]:
        p = [str(x) for x in percept]
        if len(p) != self.cells:
            raise InputError(f"a percept of {len(p)} labels for a model of shape "
                             f"{self.shape[0]}x{self.shape[1]} ({self.cells} cells)")
        return p


def next_diff(a: Sequence[str], b: Sequence[str]) -> int:
    """The first index where ``a`` and ``b`` differ."""
    return next(i for i, (x, y) in enumerate(zip(a, b)) if x != y)


def _check_shape(shape, name) -> tuple[int, int]:
    try:
        h, w = shape
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected (H, W), got {shape!r}") from None
    if not all(isinstance(x, int) and x > 0 for x in (h, w)):
        raise InputError(f"{name}: expected positive integers (H, W), got {shape!r}")
    return (h, w)


def load_model_file(path: str | Path, name: str = "file") -> WorldModel:
    """A WorldModel holding the trees of the model file at ``path`` (its shape from the file)."""
    m = WorldModel(name, (1, 1))
    m.load(path)
    return m


# --- reading the rules: restriction to an action, relative laws, wording, diff ----------
#
# A tree here is the nested-list form of rules:model_tree_list/2: ["class", L],
# ["copy", J], ["split", "action" | "cell", J, [[v, T], ...], T | "none"]; cells 1-based.
# ["none"] stands for "no prediction".

NONE = ("none",)


def restrict(tree, action: str):
    """The action-free tree ``tree`` computes after ``action``, as nested tuples."""
    if tree is None or tree == "none":
        return NONE
    kind = tree[0]
    if kind == "class":
        return ("class", tree[1])
    if kind == "copy":
        return ("copy", tree[1])
    if kind == "none":
        return NONE
    _, attr, j, branches, other = tree
    if attr == "action":
        for v, sub in branches:
            if v == action:
                return restrict(sub, action)
        return restrict(other, action)
    # under branch v the tested cell j holds v: a leaf "becomes v" there is "copies j"
    bs = tuple((v, ("copy", j) if (r := restrict(sub, action)) == ("class", v) else r)
               for v, sub in branches)
    o = restrict(other, action)
    subs = {sub for _, sub in bs} | {o}
    if len(subs) == 1:  # every branch the same: the test does not matter for this action
        return o
    return ("split", j, bs, o)


def _cell_pos(c: int, w: int) -> tuple[int, int]:
    return (c - 1) // w, (c - 1) % w


def _wrap(d: int, n: int) -> int:
    return (d + n // 2) % n - n // 2


def relative(tree, cell: int, shape, conditions: str):
    """``tree`` (restricted, absolute cells) with each cell J replaced by a reference.

    Copy sources are ``("C", dr, dc)``: offsets from ``cell``, wrapping around the view's
    edges. Tested cells are ``("A", dr, dc)`` (offsets from the agent's cell) when
    ``conditions == "agent"``, else ``("C", dr, dc)`` as well.
    """
    h, w = shape
    r, k = _cell_pos(cell, w)
    ar, ak = h // 2, w // 2

    def ref(j, kind):
        rj, kj = _cell_pos(j, w)
        if kind == "A":
            return ("A", rj - ar, kj - ak)
        return ("C", _wrap(rj - r, h), _wrap(kj - k, w))

    def go(t):
        if t[0] == "copy":
            return ("copy", ref(t[1], "C"))
        if t[0] == "split":
            _, j, bs, o = t
            return ("split", ref(j, "A" if conditions == "agent" else "C"),
                    tuple((v, go(s)) for v, s in bs), go(o))
        return t
    return go(tree)


def _absolute(ref, cell: int, shape) -> int:
    h, w = shape
    kind, dr, dc = ref
    if kind == "A":
        r, k = h // 2 + dr, w // 2 + dc
    else:
        r0, k0 = _cell_pos(cell, w)
        r, k = (r0 + dr) % h, (k0 + dc) % w
    return r * w + k + 1


_SIDE = {(0, 1): "right of", (0, -1): "left of", (-1, 0): "above", (1, 0): "below"}
_NEIGHBOUR = {(0, 1): "its right neighbour", (0, -1): "its left neighbour",
              (-1, 0): "the cell above it", (1, 0): "the cell below it", (0, 0): "itself"}


def _ref_text(ref, cell: int | None, shape) -> str:
    """Words for a cell reference; with the cell number when it is one fixed cell."""
    kind, dr, dc = ref
    if kind == "A":
        if (dr, dc) == (0, 0):
            words = "the agent's cell"
        elif (dr, dc) in _SIDE:
            words = f"the cell {_SIDE[(dr, dc)]} the agent"
        else:
            words = f"the cell at offset ({dr:+d}, {dc:+d}) from the agent"
        return f"{words} (cell {_absolute(ref, 1, shape)})"
    words = _NEIGHBOUR.get((dr, dc), f"the cell at offset ({dr:+d}, {dc:+d}) from it")
    if cell is not None:
        words += f" (cell {_absolute(ref, cell, shape)})"
    return words


def _leaf_text(t, cell, shape) -> str | None:
    if t[0] == "class":
        return f"becomes {t[1]}"
    if t[0] == "copy":
        if t[1][0] == "cell":
            return f"takes the label of cell {t[1][1]}"
        if t[1][0] == "C" and t[1][1:] == (0, 0):
            return "keeps its label"
        return f"takes the label of {_ref_text(t[1], cell, shape)}"
    if t[0] == "none":
        return "no prediction"
    return None


def describe(t, cell: int | None, shape, indent: str = "") -> list[str]:
    """Lines saying what template ``t`` does; ``cell`` None for a group of cells."""
    leaf = _leaf_text(t, cell, shape)
    if leaf is not None:
        return [indent + leaf]
    _, ref, bs, o = t
    what = _ref_text(ref, cell, shape)
    groups: dict = {}
    for v, sub in bs:
        groups.setdefault(sub, []).append(v)
    o_leaf = _leaf_text(o, cell, shape)
    if len(groups) == 1 and o != NONE and o_leaf is not None:
        (sub, vals), = groups.items()
        sub_leaf = _leaf_text(sub, cell, shape)
        if sub_leaf == "keeps its label":
            return [f"{indent}unless {what} is {'/'.join(vals)}, {o_leaf}; if it is, {sub_leaf}"]
        if sub_leaf is not None:
            return [f"{indent}if {what} is {'/'.join(vals)}, {sub_leaf}; otherwise {o_leaf}"]
    lines = []
    for sub, vals in groups.items():
        head = f"{indent}if {what} is {'/'.join(vals)}:"
        sub_lines = describe(sub, cell, shape, indent + "    ")
        if len(sub_lines) == 1:
            lines.append(f"{head} {sub_lines[0].strip()}")
        else:
            lines.append(head)
            lines.extend(sub_lines)
    sub_lines = describe(o, cell, shape, indent + "    ")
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


def _cells_text(cells) -> str:
    cells = sorted(cells)
    if len(cells) == 1:
        return f"cell {cells[0]}"
    return f"cells {cell_ranges(cells)} ({len(cells)} cells)"


def group_laws(trees: dict, shape, action: str):
    """Cells grouped by the relative law they follow after ``action``.

    Returns ``(groups, unchanged, unknown)``: groups a list of ``(template, cells)``,
    largest first (a template said once for all its cells), unchanged the cells that
    always keep their label, unknown the cells without any prediction for ``action``.
    """
    h, w = shape
    restricted = {c: restrict(trees.get(c), action) for c in range(1, h * w + 1)}
    unknown = [c for c, t in restricted.items() if t == NONE]
    keep = ("copy", ("C", 0, 0))
    keys = {}
    for c, t in restricted.items():
        if t == NONE:
            continue
        keys[c] = (relative(t, c, shape, "agent"), relative(t, c, shape, "cell"))
    count: dict = {}
    for k1, k2 in keys.values():
        count[k1] = count.get(k1, 0) + 1
        if k2 != k1:
            count[k2] = count.get(k2, 0) + 1
    chosen: dict = {}
    for c, (k1, k2) in keys.items():
        key = k2 if count[k2] > count[k1] else k1
        chosen.setdefault(key, []).append(c)
    unchanged = sorted(chosen.pop(keep, []))
    groups = sorted(chosen.items(), key=lambda kv: (-len(kv[1]), min(kv[1])))
    return groups, unchanged, unknown


def describe_rules(trees: dict, shape, actions: Sequence[str], title: str = "") -> str:
    """The readable action definitions of a model (``lead1 rules show``)."""
    h, w = shape
    agent = (h // 2) * w + w // 2 + 1
    out = [f"{title}{h}x{w} view, cells 1..{h * w} row by row, the agent at cell {agent}; "
           f"{len(trees)} of {h * w} cells have a tree",
           "offsets are (rows, columns) and wrap around the view's edges"]
    for action in actions:
        groups, unchanged, unknown = group_laws(trees, shape, action)
        changed = sum(len(cells) for _, cells in groups)
        out.append("")
        out.append(f"{action}: {changed} cells may change, {len(unchanged)} keep their label, "
                   f"{len(unknown)} without a prediction")
        for template, cells in groups:
            cell = cells[0] if len(cells) == 1 else None
            lines = describe(template, cell, shape, "      ")
            label = "every cell" if len(cells) == h * w else _cells_text(cells)
            if len(lines) == 1:
                out.append(f"  {label}: {lines[0].strip()}")
            else:
                out.append(f"  {label}:")
                out.extend(lines)
        if unchanged:
            out.append(f"  keep their label: {_cells_text(unchanged)}")
        if unknown:
            out.append(f"  no prediction: {_cells_text(unknown)}")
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


def _conditions_text(cons: dict, vocab) -> str:
    parts = []
    for j, vals in sorted(cons.items()):
        if len(vals) == 1:
            parts.append(f"cell {j} is {next(iter(vals))}")
        else:
            missing = sorted(set(vocab) - vals)
            parts.append(f"cell {j} is not {'/'.join(missing)}" if missing
                         else f"cell {j} is any label")
    return " and ".join(parts) if parts else "always"


def diff_rules(trees_a: dict, trees_b: dict, shape, name_a: str, name_b: str,
               vocabulary, actions: Sequence[str]) -> str:
    """``lead1 rules diff``: per cell and action identical, different or only in one."""
    h, w = shape
    same, diff, only_a, only_b = {}, [], [], []
    for action in actions:
        for c in range(1, h * w + 1):
            ta, tb = restrict(trees_a.get(c), action), restrict(trees_b.get(c), action)
            if ta == NONE and tb == NONE:
                continue
            if tb == NONE:
                only_a.append((c, action))
            elif ta == NONE:
                only_b.append((c, action))
            else:
                d = first_difference(ta, tb, vocabulary)
                if d is None:
                    same.setdefault(action, []).append(c)
                else:
                    diff.append((c, action, d))
    n_same = sum(len(v) for v in same.values())
    total = n_same + len(diff) + len(only_a) + len(only_b)
    out = [f"{name_a} vs {name_b}: {total} cell-action rules: {n_same} identical, "
           f"{len(diff)} different, {len(only_a)} only in {name_a}, {len(only_b)} only in {name_b}"]
    if diff:
        out.append("different:")
        for c, action, (cons, la, lb) in diff:
            sa = _leaf_text(_abs_leaf(la, c), c, shape)
            sb = _leaf_text(_abs_leaf(lb, c), c, shape)
            out.append(f"  cell {c}, {action}: when {_conditions_text(cons, vocabulary)}: "
                       f"{name_a} {sa}, {name_b} {sb}")
    for name, only in ((name_a, only_a), (name_b, only_b)):
        if only:
            out.append(f"only in {name}:")
            by_action: dict = {}
            for c, action in only:
                by_action.setdefault(action, []).append(c)
            for action, cells in by_action.items():
                out.append(f"  {action}: {_cells_text(cells)}")
    if same:
        out.append("identical:")
        for action, cells in same.items():
            out.append(f"  {action}: {_cells_text(cells)}")
    return "\n".join(out)


def _abs_leaf(t, cell: int):
    """A leaf with an absolute copy source, worded as "the label of cell J"."""
    if t[0] == "copy" and t[1] == cell:
        return ("copy", ("C", 0, 0))
    if t[0] == "copy":
        return ("copy", ("cell", t[1]))
    return t
