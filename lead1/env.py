"""The epochs of a task, Gymnasium-style: ``reset()`` begins an epoch, ``step()`` moves.

    env = GridEnv(load_task(4), seed=0)
    percept, info = env.reset()
    percept, reward, terminated, truncated, info = env.step("right")

All randomness (layouts of variable worlds, random starts and goals) comes from one
``numpy.random.Generator`` (``env.np_random``) made from the seed, so the same seed gives
the same sequence of epochs. ``reset(seed=s)`` re-seeds it, as in Gymnasium.

Every epoch is solvable: the goal (a cell, or some state satisfying the predicate) is
reachable from the start, and the start is never a goal state. A variable world whose
egocentric torus view would show the same percept at two cells (a layout that repeats
under a shift) is redrawn, so a goal percept always names one cell.
"""
from __future__ import annotations

import numpy as np

from lead1.errors import InputError
from lead1.tasks import Task
from lead1.world import ACTIONS, Percept, Pos, World, random_layout, render_layout

#: Draws of a variable layout before generation gives up (it never does at fraction 0.3).
MAX_LAYOUT_TRIES = 1000


class GridEnv:
    """One task's environment. ``task``: a :class:`lead1.tasks.Task`; ``seed``: an int or
    None (fresh entropy).

    ``reset()`` returns ``(percept, info)`` with info keys ``goal_percept`` (the percept at
    the goal cell for a single-state goal, whatever ``given_by`` says; None for a
    predicate goal), ``optimal`` (BFS length start -> goal), ``world`` (the epoch's
    :class:`World`), ``start``, ``goal`` (a position or None), ``goal_states`` (the set of
    goal positions), ``epoch`` (0-based).

    ``step(action)`` returns ``(percept, reward, terminated, truncated, info)``: reward 1.0
    iff the new state is a goal state, and then ``terminated``; ``truncated`` when the
    epoch's ``task.step_cap``-th action did not reach the goal. Info keys: ``position``,
    ``steps`` (actions taken in this epoch).
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, task: Task, seed: int | None = None):
        self.task = task
        self.np_random = np.random.default_rng(seed)
        self._fixed = task.fixed_world() if task.world.kind == "fixed" else None
        self.epoch = -1
        self.world: World | None = None
        self.position: Pos | None = None
        self.start: Pos | None = None
        self.goal: Pos | None = None
        self.goal_states: frozenset[Pos] = frozenset()
        self.steps = 0
        self._done = True

    @property
    def view_shape(self) -> tuple[int, int]:
        """(H, W) of the percept."""
        w = self._fixed if self._fixed is not None else self.world
        if w is not None:
            return w.view_shape
        h, wd = self.task.world.size
        if self.task.world.view == "egocentric" and self.task.world.topology == "bounded":
            return (2 * h - 1, 2 * wd - 1)
        return (h, wd)

    # -- epochs -----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Begin a new epoch (a new random layout for a variable world, a new start and goal
        as the task's modes say). ``seed`` re-seeds the generator first."""
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        rng = self.np_random
        if self._fixed is not None:
            world = self._fixed
            start, goal, goals = self._place(world, rng)
        else:
            for _ in range(MAX_LAYOUT_TRIES):
                ws = self.task.world
                world = World(random_layout(rng, ws.size, ws.obstacle_fraction),
                              ws.topology, ws.view)
                if world.ambiguous_cells():
                    continue
                placed = self._place(world, rng)
                if placed is not None:
                    start, goal, goals = placed
                    break
            else:
                raise InputError(f"{self.task.path or self.task.name}: field "
                                 f"'world.obstacle_fraction': no solvable world in "
                                 f"{MAX_LAYOUT_TRIES} random layouts")
        self.epoch += 1
        self.world, self.start, self.goal, self.goal_states = world, start, goal, goals
        self.position = start
        self.steps = 0
        self._done = False
        optimal = world.shortest_path_length(start, goals)
        info = {
            "goal_percept": world.percept(goal) if goal is not None else None,
            "optimal": optimal,
            "world": world,
            "start": start,
            "goal": goal,
            "goal_states": goals,
            "epoch": self.epoch,
        }
        return world.percept(start), info

    def _place(self, world: World, rng: np.random.Generator):
        """(start, goal or None, goal states) for this epoch, or None if the layout cannot
        host a solvable epoch (only for variable worlds: task files are validated)."""
        s, g = self.task.start, self.task.goal
        cells = world.passable_cells()
        if g.mode == "predicate":
            goals = frozenset(world.goal_states(g.label))
            comps = {world.component(p) for p in goals}
            if s.mode == "fixed":
                start = s.position
                if start in goals or world.component(start) not in comps:
                    return None
            else:
                starts = [p for p in cells if p not in goals and world.component(p) in comps]
                if not starts:
                    return None
                start = starts[rng.integers(len(starts))]
            return start, None, goals
        if s.mode == "fixed":
            start = s.position
        else:
            if g.mode == "fixed":
                starts = [p for p in cells if p != g.position
                          and world.reachable(p, g.position)]
            else:
                starts = [p for p in cells
                          if any(world.reachable(p, q) for q in cells if q != p)]
            if not starts:
                return None
            start = starts[rng.integers(len(starts))]
        if g.mode == "fixed":
            goal = g.position
        else:
            targets = [p for p in cells if p != start and world.reachable(start, p)]
            if not targets:
                return None
            goal = targets[rng.integers(len(targets))]
        return start, goal, frozenset({goal})

    # -- steps ------------------------------------------------------------------------
    def is_goal(self, pos: Pos) -> bool:
        """True iff ``pos`` is a goal state of the current epoch."""
        return pos in self.goal_states

    def step(self, action: str):
        """Take ``action`` (one of :data:`lead1.world.ACTIONS`)."""
        if self._done:
            raise RuntimeError("the epoch is over (or never began): call reset() first")
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}; expected one of {', '.join(ACTIONS)}")
        self.position = self.world.step(self.position, action)
        self.steps += 1
        terminated = self.position in self.goal_states
        truncated = not terminated and self.steps >= self.task.step_cap
        self._done = terminated or truncated
        reward = 1.0 if terminated else 0.0
        info = {"position": self.position, "steps": self.steps}
        return self.world.percept(self.position), reward, terminated, truncated, info

    def percept(self) -> Percept:
        """The current percept."""
        return self.world.percept(self.position)

    def render(self) -> str:
        """The current world as text: ``A`` at the agent, ``G`` at the goal cell, ``g`` at
        the states satisfying a goal predicate."""
        if self.world is None:
            raise RuntimeError("call reset() first")
        marks = {p: "g" for p in self.goal_states} if self.goal is None else {}
        if self.goal is not None:
            marks[self.goal] = "G"
        marks[self.position] = "A"
        return render_layout(self.world.layout, marks)
