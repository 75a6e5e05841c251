"""Grid worlds: labels, actions, views (percepts), steps, shortest paths, random layouts.

A world is an H x W grid of cell labels (``docs/reconstruction.md#grid-worlds``).
Positions are ``(row, col)``, 0-based. The agent stands on a passable cell; moving into an
obstacle (or, in a bounded world, off the edge) fails and leaves the position unchanged.

The percept is a tuple of label names, row by row, for a view of shape ``view_shape``:

- ``torus`` + ``egocentric`` (the paper's, the default): H x W, the agent's cell at the
  centre (row H//2, col W//2), the world wrapping around, so moving right shifts every
  label one column left. The centre shows the label the agent stands on.
- ``bounded`` + ``egocentric``: (2H-1) x (2W-1), the agent's cell at the centre (H-1, W-1),
  cells beyond the world's edge showing ``wall``; the whole world stays in view.
- ``allocentric`` (either topology): H x W in the world's fixed frame, the agent's cell
  showing ``agent``.

Percepts and steps are computed once per position and cached: agents ask for them in
their inner loops.
"""
from __future__ import annotations

from collections import deque
from typing import Iterable

import numpy as np

#: The character a layout is written in -> the label name.
CHAR_TO_LABEL: dict[str, str] = {
    ".": "ground",
    "s": "sand",
    "f": "flower",
    "T": "tree",
    "R": "rock",
    "W": "water",
    "#": "wall",
    "A": "agent",
}
#: The label name -> its layout character.
LABEL_TO_CHAR: dict[str, str] = {v: k for k, v in CHAR_TO_LABEL.items()}

#: The six world labels, passable first.
LABELS: tuple[str, ...] = ("ground", "sand", "flower", "tree", "rock", "water")
PASSABLE_LABELS: tuple[str, ...] = ("ground", "sand", "flower")
OBSTACLE_LABELS: tuple[str, ...] = ("tree", "rock", "water")
#: Labels an agent cannot move into (``wall`` only appears beyond a bounded world's edge).
OBSTACLES: frozenset[str] = frozenset({"tree", "rock", "water", "wall"})
#: Labels a layout may contain: the six, and ``wall``.
LAYOUT_LABELS: frozenset[str] = frozenset(LABELS) | {"wall"}

#: The actions, in this order everywhere.
ACTIONS: tuple[str, ...] = ("up", "down", "left", "right")
TOPOLOGIES: tuple[str, ...] = ("torus", "bounded")
VIEWS: tuple[str, ...] = ("egocentric", "allocentric")

_DELTA: dict[str, tuple[int, int]] = {
    "up": (-1, 0),
    "down": (1, 0),
    "left": (0, -1),
    "right": (0, 1),
}

Pos = tuple[int, int]
Percept = tuple[str, ...]
Layout = tuple[tuple[str, ...], ...]


class World:
    """A static grid world with a topology and a view.

    ``layout`` is a sequence of rows, each a sequence of label names (see
    :data:`LAYOUT_LABELS`). Raises ``ValueError`` on a malformed layout or option (task
    files are validated, with file and field in the message, by :mod:`lead1.envs.tasks`).
    """

    __slots__ = (
        "layout", "height", "width", "topology", "view", "view_shape",
        "_percepts", "_steps", "_passable", "_components", "_goal_states",
    )

    def __init__(self, layout: Iterable[Iterable[str]], topology: str = "torus",
                 view: str = "egocentric"):
        rows = tuple(tuple(row) for row in layout)
        if not rows or not rows[0]:
            raise ValueError("empty layout")
        width = len(rows[0])
        for i, row in enumerate(rows):
            if len(row) != width:
                raise ValueError(f"row {i} has {len(row)} cells, row 0 has {width}")
            for label in row:
                if label not in LAYOUT_LABELS:
                    raise ValueError(f"unknown label {label!r} in row {i}")
        if topology not in TOPOLOGIES:
            raise ValueError(f"unknown topology {topology!r}")
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r}")
        self.layout: Layout = rows
        self.height = len(rows)
        self.width = width
        self.topology = topology
        self.view = view
        if view == "egocentric" and topology == "bounded":
            self.view_shape = (2 * self.height - 1, 2 * self.width - 1)
        else:
            self.view_shape = (self.height, self.width)
        self._percepts: dict[Pos, Percept] = {}
        self._steps: dict[tuple[Pos, str], Pos] = {}
        self._passable = frozenset(
            (r, c) for r in range(self.height) for c in range(self.width)
            if rows[r][c] not in OBSTACLES
        )
        self._components: dict[Pos, int] | None = None
        self._goal_states: dict[str, tuple[Pos, ...]] = {}

    # -- cells ------------------------------------------------------------------------
    def __repr__(self) -> str:
        return (f"World({self.height}x{self.width}, {self.topology}, {self.view})\n"
                + render_layout(self.layout))

    def __eq__(self, other) -> bool:
        return (isinstance(other, World) and self.layout == other.layout
                and self.topology == other.topology and self.view == other.view)

    def __hash__(self) -> int:
        return hash((self.layout, self.topology, self.view))

    def label(self, pos: Pos) -> str:
        """The label at ``pos`` (``wall`` beyond a bounded world's edge; wraps on a torus)."""
        r, c = pos
        if self.topology == "torus":
            return self.layout[r % self.height][c % self.width]
        if 0 <= r < self.height and 0 <= c < self.width:
            return self.layout[r][c]
        return "wall"

    def in_bounds(self, pos: Pos) -> bool:
        return 0 <= pos[0] < self.height and 0 <= pos[1] < self.width

    def passable(self, pos: Pos) -> bool:
        """True iff ``pos`` is inside the grid and not an obstacle."""
        return pos in self._passable

    def passable_cells(self) -> list[Pos]:
        """All passable positions, row by row."""
        return sorted(self._passable)

    # -- dynamics ---------------------------------------------------------------------
    def step(self, pos: Pos, action: str) -> Pos:
        """The position after ``action`` from ``pos``: unchanged if the move is blocked."""
        key = (pos, action)
        nxt = self._steps.get(key)
        if nxt is None:
            try:
                dr, dc = _DELTA[action]
            except KeyError:
                raise ValueError(f"unknown action {action!r}; expected one of "
                                 f"{', '.join(ACTIONS)}") from None
            r, c = pos[0] + dr, pos[1] + dc
            if self.topology == "torus":
                r, c = r % self.height, c % self.width
            nxt = (r, c) if (r, c) in self._passable else pos
            self._steps[key] = nxt
        return nxt

    def neighbours(self, pos: Pos) -> list[Pos]:
        """The four orthogonal neighbour positions (wrapped on a torus; may lie outside a
        bounded world), in the order of :data:`ACTIONS`."""
        out = []
        for a in ACTIONS:
            dr, dc = _DELTA[a]
            r, c = pos[0] + dr, pos[1] + dc
            if self.topology == "torus":
                r, c = r % self.height, c % self.width
            out.append((r, c))
        return out

    def next_to(self, pos: Pos, label: str) -> bool:
        """The goal predicate: one of the 4 orthogonal neighbours of ``pos`` has ``label``
        (wrapping on a torus; beyond a bounded world's edge is ``wall``)."""
        return any(self.label(n) == label for n in self.neighbours(pos))

    # -- percepts ---------------------------------------------------------------------
    def percept(self, pos: Pos) -> Percept:
        """The agent's percept at ``pos``: ``view_shape`` labels, row by row (cached)."""
        p = self._percepts.get(pos)
        if p is None:
            p = self._compute_percept(pos)
            self._percepts[pos] = p
        return p

    def _compute_percept(self, pos: Pos) -> Percept:
        r0, c0 = pos
        if not self.in_bounds(pos):
            raise ValueError(f"position {pos} is outside the {self.height}x{self.width} world")
        if self.view == "allocentric":
            cells = [lab for row in self.layout for lab in row]
            cells[r0 * self.width + c0] = "agent"
            return tuple(cells)
        vh, vw = self.view_shape
        ch, cw = vh // 2, vw // 2
        return tuple(self.label((r0 + i - ch, c0 + j - cw))
                     for i in range(vh) for j in range(vw))

    def ambiguous_cells(self) -> list[tuple[Pos, Pos]]:
        """Pairs of distinct passable cells with the same percept (a symmetric view)."""
        seen: dict[Percept, Pos] = {}
        pairs = []
        for p in self.passable_cells():
            q = seen.setdefault(self.percept(p), p)
            if q != p:
                pairs.append((q, p))
        return pairs

    # -- shortest paths ---------------------------------------------------------------
    def distances_from(self, start: Pos) -> dict[Pos, int]:
        """BFS: the number of actions from ``start`` to every reachable position."""
        dist = {start: 0}
        queue = deque([start])
        while queue:
            p = queue.popleft()
            d = dist[p] + 1
            for a in ACTIONS:
                q = self.step(p, a)
                if q not in dist:
                    dist[q] = d
                    queue.append(q)
        return dist

    def shortest_path(self, start: Pos, goal_positions) -> list[str] | None:
        """A shortest action sequence from ``start`` to any of ``goal_positions`` (BFS,
        actions tried in :data:`ACTIONS` order), ``[]`` if ``start`` is a goal, or None."""
        goals = _as_goal_set(goal_positions)
        if start in goals:
            return []
        parent: dict[Pos, tuple[Pos, str] | None] = {start: None}
        queue = deque([start])
        while queue:
            p = queue.popleft()
            for a in ACTIONS:
                q = self.step(p, a)
                if q in parent:
                    continue
                parent[q] = (p, a)
                if q in goals:
                    path = []
                    while parent[q] is not None:
                        q, act = parent[q]
                        path.append(act)
                    return path[::-1]
                queue.append(q)
        return None

    def shortest_path_length(self, start: Pos, goal_positions) -> int | None:
        """The optimal number of actions from ``start`` to any of ``goal_positions`` (a set
        of positions, or one position), by BFS on the true world; None if unreachable."""
        path = self.shortest_path(start, goal_positions)
        return None if path is None else len(path)

    def component(self, pos: Pos) -> int:
        """An id of the set of passable cells mutually reachable with ``pos`` (moves are
        reversible, so reachability is symmetric); -1 for an obstacle."""
        if self._components is None:
            comp: dict[Pos, int] = {}
            k = 0
            for p in self.passable_cells():
                if p not in comp:
                    for q in self.distances_from(p):
                        comp[q] = k
                    k += 1
            self._components = comp
        return self._components.get(pos, -1)

    def reachable(self, start: Pos, goal: Pos) -> bool:
        return self.passable(start) and self.component(start) == self.component(goal)

    def goal_states(self, label: str) -> list[Pos]:
        """Passable cells where ``next_to(pos, label)`` holds, row by row. Kept per label:
        a fixed world's environment asks at every reset, and the layout never changes."""
        cells = self._goal_states.get(label)
        if cells is None:
            cells = tuple(p for p in self.passable_cells() if self.next_to(p, label))
            self._goal_states[label] = cells
        return list(cells)

    def unsolvable(self, start: Pos | None, goal: Pos | None = None,
                   label: str | None = None) -> tuple[str, str] | None:
        """Why some epoch with this start and goal could not be solved; None if every one
        can.

        ``start``: a position, or None for a start drawn from the passable cells that are
        not goal states. ``goal``: a position; or None with ``label``, the goal states
        being the passable cells next to a ``label``; or None without a label, a goal
        drawn from the passable cells other than the start. The answer is ``(part,
        why)``: ``part`` "start" when the given start is at fault, else "goal"; ``why``
        the reason, positions written ``[row, col]``.
        """
        cells = self.passable_cells()
        if label is not None:
            goals = set(self.goal_states(label))
            if not goals:
                return "goal", f"no passable cell is next to a {label}: the goal is unreachable"
            comps = {self.component(g) for g in goals}
            if start is not None:
                if start in goals:
                    return "start", (f"{_fmt(start)} is already next to a {label} (a start "
                                     f"is never a goal state)")
                if self.component(start) not in comps:
                    return "goal", (f"no cell next to a {label} can be reached from the "
                                    f"start {_fmt(start)}")
                return None
            starts = [c for c in cells if c not in goals]
            if not starts:
                return "goal", (f"every passable cell is next to a {label}: no start that "
                                f"is not a goal state")
            for c in starts:
                if self.component(c) not in comps:
                    return "goal", (f"no cell next to a {label} can be reached from passable "
                                    f"cell {_fmt(c)} (with start mode 'random' every passable "
                                    f"cell must reach the goal)")
            return None
        if goal is not None:
            if start is not None:
                if start == goal:
                    return "goal", (f"{_fmt(goal)} is the start (a start is never a goal "
                                    f"state)")
                if not self.reachable(start, goal):
                    return "goal", (f"unreachable goal: {_fmt(goal)} cannot be reached from "
                                    f"the start {_fmt(start)}")
                return None
            if len(cells) < 2:
                return "goal", "no passable cell other than the goal to start on"
            for c in cells:
                if not self.reachable(c, goal):
                    return "goal", (f"unreachable goal: {_fmt(goal)} cannot be reached from "
                                    f"passable cell {_fmt(c)} (with start mode 'random' "
                                    f"every passable cell must reach the goal)")
            return None
        if start is not None:
            if not any(c != start and self.reachable(start, c) for c in cells):
                return "goal", (f"no cell other than the start {_fmt(start)} can be "
                                f"reached")
            return None
        for c in cells:
            if not self.reachable(cells[0], c):
                return "goal", (f"unreachable goal: passable cells {_fmt(cells[0])} and "
                                f"{_fmt(c)} are not connected (with start and goal mode "
                                f"'random' every cell must reach every other)")
        if len(cells) < 2:
            return "goal", "fewer than 2 passable cells"
        return None


def _fmt(p: Pos) -> str:
    return f"[{p[0]}, {p[1]}]"


def _as_goal_set(goal_positions) -> frozenset[Pos]:
    if (isinstance(goal_positions, tuple) and len(goal_positions) == 2
            and all(isinstance(x, (int, np.integer)) for x in goal_positions)):
        return frozenset({goal_positions})
    return frozenset(goal_positions)


# -- random layouts ---------------------------------------------------------------------
def random_layout(rng: np.random.Generator, size, obstacle_fraction: float = 0.3) -> Layout:
    """A random layout of the six labels: round(fraction * H * W) obstacle cells at random
    places, each a tree, rock or water uniformly; the rest ground, sand or flower uniformly.

    ``size`` is ``(H, W)`` (or one int for a square). Every draw comes from ``rng``.
    """
    h, w = (size, size) if isinstance(size, (int, np.integer)) else tuple(size)
    if not 0.0 <= obstacle_fraction < 1.0:
        raise ValueError(f"obstacle_fraction {obstacle_fraction} not in [0, 1)")
    n = h * w
    k = int(round(obstacle_fraction * n))
    cells = np.empty(n, dtype=object)
    cells[:] = [PASSABLE_LABELS[i] for i in rng.integers(0, len(PASSABLE_LABELS), n)]
    where = rng.choice(n, size=k, replace=False)
    cells[where] = [OBSTACLE_LABELS[i] for i in rng.integers(0, len(OBSTACLE_LABELS), k)]
    return tuple(tuple(str(x) for x in cells[r * w:(r + 1) * w]) for r in range(h))


# -- text -------------------------------------------------------------------------------
def parse_layout(text: str) -> Layout:
    """Rows of blank-separated layout characters -> a layout of label names.

    Raises ``ValueError`` on an unknown character (the task loader adds file and field)."""
    rows = []
    for line in text.strip("\n").splitlines():
        if not line.strip():
            continue
        row = []
        for tok in line.split():
            if tok not in CHAR_TO_LABEL or tok == "A":
                raise ValueError(f"unknown label character {tok!r}")
            row.append(CHAR_TO_LABEL[tok])
        rows.append(tuple(row))
    return tuple(rows)


def render_layout(layout, marks: dict[Pos, str] | None = None) -> str:
    """A layout (rows of label names) as rows of blank-separated characters; ``marks``
    overrides the character at given positions (e.g. ``{start: "S", goal: "G"}``)."""
    marks = marks or {}
    return "\n".join(
        " ".join(marks.get((r, c), LABEL_TO_CHAR[lab]) for c, lab in enumerate(row))
        for r, row in enumerate(layout)
    )


def render_world(world: World, start: Pos | None = None, goal: Pos | None = None,
                 goal_states: Iterable[Pos] = ()) -> str:
    """The world as text: layout characters, ``S`` at the start, ``G`` at the goal, ``g`` at
    every state satisfying a goal predicate."""
    marks = {p: "g" for p in goal_states}
    if goal is not None:
        marks[goal] = "G"
    if start is not None:
        marks[start] = "S"
    return render_layout(world.layout, marks)


def render_percept(percept: Percept, shape: tuple[int, int]) -> str:
    """A percept as rows of blank-separated characters."""
    h, w = shape
    if len(percept) != h * w:
        raise ValueError(f"percept has {len(percept)} labels, shape {h}x{w} needs {h * w}")
    return render_layout([percept[r * w:(r + 1) * w] for r in range(h)])
