"""The Python face of a learned world model: one decision tree per percept cell, in Prolog.

A :class:`WorldModel` names a model in the Prolog side (experience store, trees,
vocabulary); every operation is one call of ``prolog/lead1_api.pl`` with a constant query
string. Cells are 0-based here (Python lists) and 1-based in Prolog and in model files; a
percept is the view's grid cells row by row, then one value per attribute of the model's
:class:`~lead1.model.vocabulary.Vocabulary`::

    m = WorldModel("agent", Vocabulary((5, 5), actions, labels), search="shallowest")
    m.add(percept, "right", next_percept)     # True if the triple is new
    m.learn()                                 # build every cell's tree
    m.predict(percept, "right")               # list of labels, None where unknown
    m.update(percept, "right", next_percept)  # add and rebuild the trees that mispredict
    m.save("model.pl"); m.load("model.pl")

A plain ``(H, W)`` in place of the vocabulary is the paper's vocabulary for that view
(:func:`lead1.model.vocabulary.paper_vocabulary`). Two WorldModel objects with the same name
share one Prolog-side model; a new object starts it empty. The readable forms of the
trees (``lead1 rules show`` and ``diff``) are in :mod:`lead1.model.laws`.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from lead1.errors import InputError, Lead1Error, OutputError, where
from lead1.model.orders import SEARCHES
from lead1.model.vocabulary import Vocabulary, paper_vocabulary

#: max_depth's value for each cell's smallest depth with a consistent tree
AUTO_DEPTH = "auto"


_Q_NEW = "lead1_api:new_model(M, H, W, Actions, Labels, Attributes, Wraps, Opts)"
_Q_PUT = "lead1_api:set_trees(M, Trees, Opts)"
_Q_ADD = "lead1_api:add_transition(M, P, A, N, New, Old)"
_Q_LEARN = "lead1_api:learn(M, Opts)"
_Q_UPDATE = "lead1_api:update(M, P, A, N, Rebuilt, Old)"
_Q_PREDICT = "lead1_api:predict(M, P, A, N)"
_Q_PREDICT_ACTIONS = "lead1_api:predict_actions(M, P, As, Ns)"
_Q_SAVE = "lead1_api:save_model(M, F, R)"
_Q_LOAD = "lead1_api:load_model(M, F, Opts, R)"
_Q_TREES = "lead1_api:model_trees(M, Trees)"
_Q_TRIPLES = "lead1_api:experience_triples(M, Triples)"
_Q_SLICE = "lead1_api:experience_slice(M, From, To, Percepts, Triples)"
#: transitions a bridge call carries at most in add_many and save_experience: a whole
#: store of big views in one term costs its size again on each side of the bridge
CHUNK_CELLS = 200_000
_Q_ADD_MANY = "lead1_api:add_transitions(M, Percepts, Triples, Added)"
_Q_STATS = "lead1_api:model_stats(M, N, Cells, S)"
_Q_RESIZE = "lead1_api:resize_model(M, H, W, R)"


def experience_path(model_path: str | Path) -> Path:
    """Where the experience of model file ``M.pl`` is kept: ``M.experience.jsonl`` (a
    transitions file), so that a model loaded later keeps refining the same trees."""
    p = Path(model_path)
    return p.with_name(p.stem + ".experience.jsonl")


def model_outputs(path, name: str) -> dict:
    """The files a model output ``path`` (the option ``name``) writes, for
    :func:`lead1.outputs.check_files`: the model file and its experience beside it (none
    beside a special file such as /dev/null, see :meth:`WorldModel.save_files`)."""
    from lead1.outputs import is_special

    if path is None:
        return {}
    if is_special(path):
        return {name: path}
    return {name: path, f"the experience file of {name}": experience_path(path)}


class ContradictionError(InputError):
    """The same percept and action were already followed by a different next percept."""

    def __init__(self, message: str, old_next: tuple[str, ...]):
        super().__init__(message)
        self.old_next = old_next


def _contradiction(action, old: tuple[str, ...], new) -> ContradictionError:
    cell = next_diff(old, new)
    return ContradictionError(
        f"contradictory transition: after '{action}' in the same percept, cell "
        f"{cell + 1} was '{old[cell]}' before and is '{new[cell]}' now", old)


def as_vocabulary(vocabulary) -> Vocabulary:
    """``vocabulary`` itself, or the paper's vocabulary for a plain ``(H, W)`` shape."""
    if isinstance(vocabulary, Vocabulary):
        return vocabulary
    return paper_vocabulary(_check_shape(vocabulary, "shape"))


@dataclass
class WorldModel:
    """A world model named ``name`` over ``vocabulary`` (a Vocabulary, or a view shape
    ``(rows, columns)`` for the paper's vocabulary).

    ``max_depth`` is BuildTree's MaxDepth (tests on a path), or ``"auto"``: each cell's
    smallest depth with a consistent tree (found by the learner from below and above,
    prolog/learner/tree_search.pl learn_cell/7), ``search`` the search order
    (``paper`` or ``shallowest``, docs/reconstruction.md#the-learner), ``node_budget`` the
    most node expansions per tree and ``time_limit`` the seconds per tree (None: no
    limit); a cell whose search runs out keeps no tree and predicts None (with
    ``max_depth="auto"`` it keeps a consistent tree, the one found or a greedy one,
    listed as ``unproven`` in :meth:`stats`).
    ``learn_budget`` bounds the seconds of tree search of one :meth:`learn` or
    :meth:`update`, all cells together (None: no limit): once spent, the cells not yet
    rebuilt keep their previous tree in an update (and are retried at their next
    misprediction), and keep none in a learn. ``action_fallback``: a cell with no tree
    within ``max_depth`` keeps one for each action that has one within ``max_depth - 1``
    (listed as ``partial`` in :meth:`stats`). ``colour_first``: where the model fills a
    branch for a value a split never saw (``shallowest`` search), its colour siblings (the
    same type and state in another colour) decide before the labels that behaved alike
    (prolog/learner/tree_alike.pl). ``searched_laws``: in search ``relative`` the shared
    laws are read from the sampled cells' trees as searched, not as that fill completed
    them (prolog/learner/tree.pl, law_source/4). ``own_first``: in search ``relative``
    every child of a split is the shallowest tree its instances have, and a split on
    the cell's own label is tried before the agent's attributes
    (prolog/learner/tree_search.pl, own_rank/2).
    """

    name: str
    vocabulary: Vocabulary
    max_depth: int | str = 3
    search: str = "paper"
    node_budget: int | None = None
    time_limit: float | None = None
    learn_budget: float | None = None
    action_fallback: bool = False
    colour_first: bool = False
    searched_laws: bool = False
    own_first: bool = False
    last_learn_seconds: float = field(default=0.0, init=False)

    def __post_init__(self):
        self.vocabulary = as_vocabulary(self.vocabulary)
        if self.max_depth != AUTO_DEPTH and (not isinstance(self.max_depth, int)
                                             or isinstance(self.max_depth, bool)
                                             or self.max_depth < 0):
            raise InputError(f"max_depth: expected an integer >= 0 or {AUTO_DEPTH!r}, "
                             f"got {self.max_depth!r}")
        if self.search not in SEARCHES:
            raise InputError(f"search: expected one of {', '.join(SEARCHES)}, got {self.search!r}")
        if self.node_budget is not None and (not isinstance(self.node_budget, int) or self.node_budget <= 0):
            raise InputError(f"node_budget: expected a positive integer, got {self.node_budget!r}")
        for name in ("time_limit", "learn_budget"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and 0 < v < float("inf")):
                raise InputError(f"{name}: expected a positive number of seconds, got {v!r}")
        self.clear()

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) of the view's grid."""
        return self.vocabulary.shape

    @property
    def cells(self) -> int:
        """Values in a percept: the grid cells, then the attributes."""
        return self.vocabulary.size

    def _q(self, query: str, **inputs) -> dict:
        from lead1.model.bridge import query_once
        return query_once(query, {"M": self.name, **inputs})

    def clear(self) -> None:
        """Forget every transition and tree of this model (the vocabulary stays)."""
        v = self.vocabulary
        self._q(_Q_NEW, H=v.shape[0], W=v.shape[1], Actions=list(v.actions),
                Labels=list(v.labels), Attributes=list(v.attributes), Wraps=bool(v.wraps),
                Opts=self.options())

    def options(self) -> dict:
        """The learner options, as they cross the bridge: one dict, read on the Prolog side
        with option/2,3 (tree:learn_model/2); a budget of None is left out (no limit)."""
        opts = {"max_depth": self.max_depth, "search": self.search,
                "node_budget": self.node_budget,
                "time_limit": None if self.time_limit is None else float(self.time_limit),
                "learn_budget": None if self.learn_budget is None else float(self.learn_budget)}
        if self.action_fallback:            # left out when off: the paper's options
            opts["action_fallback"] = True
        if self.colour_first:
            opts["colour_first"] = True
        if self.searched_laws:
            opts["searched_laws"] = True
        if self.own_first:
            opts["own_first"] = True
        return {k: v for k, v in opts.items() if v is not None}

    def add(self, percept: Sequence[str], action: str, next: Sequence[str]) -> bool:
        """Store one transition; True if it was new. Raises ContradictionError."""
        p, n = self._percept(percept), self._percept(next)
        r = self._q(_Q_ADD, P=p, A=str(action), N=n)
        new = r["New"]
        if new == "contradiction":
            raise _contradiction(action, tuple(r["Old"]), n)
        return new is True or new == "true"

    def learn(self) -> None:
        """Build every cell's tree from all stored transitions (replacing the old trees)."""
        t0 = time.perf_counter()
        self._q(_Q_LEARN, Opts=self.options())
        self.last_learn_seconds = time.perf_counter() - t0

    def update(self, percept: Sequence[str], action: str, next: Sequence[str]) -> list[int]:
        """Add a transition and rebuild only the trees that mispredict it.

        Returns the rebuilt cells, 0-based. Raises ContradictionError (nothing changed)
        when the same percept and action were stored with another next percept.
        """
        n = self._percept(next)
        r = self._q(_Q_UPDATE, P=self._percept(percept), A=str(action), N=n)
        if r["Rebuilt"] == "contradiction":
            raise _contradiction(action, tuple(r["Old"]), n)
        return [c - 1 for c in r["Rebuilt"]]

    def predict(self, percept: Sequence[str], action: str) -> list[str | None]:
        """The predicted next percept: a label per cell, None where the model has none."""
        r = self._q(_Q_PREDICT, P=self._percept(percept), A=str(action))
        return [None if lab == "unknown" else lab for lab in r["N"]]

    def predict_actions(self, percept: Sequence[str], actions: Sequence[str]
                        ) -> list[list[str | None]]:
        """:meth:`predict` for each of ``actions`` in ``percept``, in one bridge call."""
        r = self._q(_Q_PREDICT_ACTIONS, P=self._percept(percept), As=[str(a) for a in actions])
        return [[None if lab == "unknown" else lab for lab in n] for n in r["Ns"]]

    def save(self, path: str | Path) -> None:
        """Write the model file (docs/formats.md), whole or not at all
        (:func:`lead1.outputs.whole_path`); a write error is one OutputError line."""
        from lead1.outputs import whole_path

        with whole_path(path, "model file") as tmp:
            # absolute: Prolog keeps its own working directory
            r = self._q(_Q_SAVE, F=os.path.abspath(tmp))["R"]
            if r != "ok":
                raise OutputError(f"{path}: cannot write model file: {r}")

    def save_files(self, path: str | Path) -> None:
        """Write the model file ``path`` and its experience beside it
        (:func:`experience_path`): both whole, or neither changed. A special file (e.g.
        ``/dev/null``) has no "beside": it gets the model alone."""
        from lead1.outputs import is_special, whole_path

        if is_special(path):
            self.save(path)
            return
        with whole_path(experience_path(path), "experience file") as exp:
            self.save_experience(exp, whole=False)
            self.save(path)

    def load(self, path: str | Path) -> None:
        """Replace this model's vocabulary, trees (and goal test) by those of a model file.

        The experience store is left as it was. A damaged file raises InputError naming
        the file and line.
        """
        from lead1.inputs import check_input

        path = check_input(path, "model")   # a regular file within the bound: Prolog reads it
        r = self._q(_Q_LOAD, F=os.path.abspath(path), Opts=self.options())["R"]
        if r["ok"] is not True:
            raise InputError(f"{where(path, r['line'] or None)}: damaged model file: "
                             f"{r['message']}")
        self.vocabulary = Vocabulary((r["h"], r["w"]), tuple(r["actions"]), tuple(r["labels"]),
                                     tuple(r["attributes"]), r["wraps"])

    def resize(self, shape) -> None:
        """Make this a model of ``shape`` views: the law most of its cells share, relative
        to the agent and the cell, stated for every cell of the new view; cells near the
        agent that follow another law (the cell in front, the agent's own) and the
        attributes keep theirs, at the same offsets from the agent
        (``prolog/learner/tree_relative.pl``). Raises InputError (the reason) for a model whose
        laws are not relative; the model is then unchanged. The experience store is
        left as it was."""
        h, w = _check_shape(shape, "shape")
        r = self._q(_Q_RESIZE, H=h, W=w)["R"]
        if r != "ok":
            raise InputError(r)
        v = self.vocabulary
        self.vocabulary = Vocabulary((h, w), v.actions, v.labels, v.attributes, v.wraps)

    def experience(self) -> list[tuple[tuple[str, ...], str, tuple[str, ...]]]:
        """Every stored transition, in order of arrival, as (percept, action, next)."""
        return [(tuple(p), a, tuple(n)) for p, a, n in self._q(_Q_TRIPLES)["Triples"]]

    def add_many(self, triples) -> int:
        """Store many (percept, action, next) transitions in one call; how many were new.

        The trees are left as they are (call :meth:`learn` to rebuild them).
        """
        added, chunk = 0, self._chunk()
        percepts: list[list[str]] = []          # this call's distinct percepts, once each
        index: dict[tuple, int] = {}
        data: list = []

        def position(percept) -> int:
            key = tuple(percept)
            i = index.get(key)
            if i is None:
                i = index[key] = len(percepts)
                percepts.append(self._percept(key))
            return i

        for p, a, n in triples:
            data.append([position(p), str(a), position(n)])
            if len(data) >= chunk:
                added += int(self._q(_Q_ADD_MANY, Percepts=percepts, Triples=data)["Added"])
                percepts, data = [], []
                index.clear()
        if data:
            added += int(self._q(_Q_ADD_MANY, Percepts=percepts, Triples=data)["Added"])
        return added

    def _chunk(self) -> int:
        """Transitions per bridge call of add_many and save_experience: CHUNK_CELLS
        values (all of them in one call for small views)."""
        return max(1, CHUNK_CELLS // (2 * self.cells))

    def iter_experience(self):
        """:meth:`experience`, read from Prolog a slice at a time (a generator)."""
        from lead1.model.bridge import query_once

        total = self._q(_Q_STATS)["N"]
        step = self._chunk()
        for lo in range(1, total + 1, step):
            r = query_once(_Q_SLICE, {"M": self.name, "From": lo,
                                      "To": min(total, lo + step - 1)})
            percepts = [tuple(p) for p in r["Percepts"]]
            for i, a, j in r["Triples"]:
                yield percepts[i], a, percepts[j]

    def save_experience(self, path: str | Path, whole: bool = True) -> None:
        """Write the stored transitions as a transitions file (docs/formats.md), whole
        (``whole=False``: into ``path`` as it is, a temporary file of
        :func:`lead1.outputs.whole_path`)."""
        from lead1.model.transitions import Transition, write_transitions

        attrs = self.vocabulary.attributes
        write_transitions(path, (Transition(self.shape, p, a, n, attributes=attrs)
                                 for p, a, n in self.iter_experience()), whole=whole)

    def load_experience(self, path: str | Path) -> int:
        """Add the transitions of a transitions file to the store; how many were new."""
        from lead1.model.transitions import read_transitions

        ts = read_transitions(path, what="experience")
        check_transitions(ts, path, self.vocabulary, "")
        try:
            return self.add_many((t.percept, t.action, t.next) for t in ts)
        except Lead1Error as e:
            raise InputError(f"{path}: {e}") from None

    def trees(self) -> dict[int, list]:
        """Every cell's tree as nested lists, keyed by 1-based cell (see rules:model_tree_list/2)."""
        return {cell: tree for cell, tree in self._q(_Q_TREES)["Trees"]}

    def set_trees(self, trees: dict[int, list]) -> None:
        """Replace every tree by ``trees`` (the form :meth:`trees` gives), e.g. hand-built."""
        self._q(_Q_PUT, Trees=[[c, t] for c, t in sorted(trees.items())], Opts=self.options())

    def stats(self) -> dict:
        """``transitions`` stored, ``trees`` built, ``without_tree`` (0-based cells), ``shape``,
        ``learn_seconds``, and ``learner``: what the last learn or update did, from
        tree:model_stats/2 (``nodes``, ``cache_hits``, ``failed``, ``exhausted`` and ``unproven`` cells,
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
        p = list(map(str, percept))
        if len(p) != self.cells:
            v = self.vocabulary
            k = len(v.attributes)
            extra = f" and {k} attribute{'s' if k > 1 else ''}" if k else ""
            raise InputError(f"a percept of {len(p)} labels for a model of shape "
                             f"{self.shape[0]}x{self.shape[1]}{extra} ({self.cells} values)")
        return p


def check_transitions(ts, path, vocab: Vocabulary, model_file) -> None:
    """Refuse transitions (read from ``path``) whose shape, attributes, actions or labels
    are not those of ``vocab``, the vocabulary of the model ``model_file`` ("" when the
    model is the one being loaded): one line naming the transitions file, line and field.
    """
    if not ts:
        return
    model = f"the model {model_file}" if model_file else "the model"
    t0 = ts[0]
    if tuple(t0.shape) != tuple(vocab.shape):
        h, w = vocab.shape
        view = "has no grid (its attributes alone)" if h * w == 0 else f"is for a {h}x{w} view"
        raise InputError(f"{where(path, t0.line, 'shape')}: {list(t0.shape)}, but "
                         f"{model} {view}")
    if tuple(t0.attributes) != tuple(vocab.attributes):
        raise InputError(f"{where(path, t0.line, 'attributes')}: {list(t0.attributes)}, "
                         f"but {model} declares {list(vocab.attributes)}")
    actions, labels = set(vocab.actions), set(vocab.labels)
    for t in ts:
        if t.action not in actions:
            raise InputError(f"{where(path, t.line, 'action')}: {t.action!r} is not an "
                             f"action of {model} ({', '.join(vocab.actions)})")
        for field_name, percept in (("percept", t.percept), ("next", t.next)):
            for i, lab in enumerate(percept or ()):
                if lab not in labels:
                    raise InputError(
                        f"{where(path, t.line, field_name)}: cell {i + 1}: "
                        f"{lab!r} is not a label of {model} ({', '.join(vocab.labels)})")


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
    """A WorldModel holding the model file at ``path`` (its vocabulary from the file)."""
    m = WorldModel(name, (1, 1))
    m.load(path)
    return m
