"""The epochs of a task as a Gymnasium environment: ``reset()`` begins an epoch, ``step()`` moves.

    import gymnasium as gym, lead1
    env = gym.make("lead1/Task04-v0", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(3)      # 3: "right"

Spaces. The observation is the percept as label indices, row by row:
``MultiDiscrete([len(labels)] * H*W)``, ``labels`` the paper's eight (``env.label_names``,
also ``env.metadata["label_names"]``). A categorical space says what a percept is (each
cell one of eight labels, no order between them), where a ``Box`` would invent a
distance between "sand" and "water"; Stable-Baselines3 accepts ``MultiDiscrete``
observations as they are (its policies one-hot encode each cell), and LEAD1's agents
decode it back to label names (:mod:`lead1.envs.adapter`). The actions are
``Discrete(4)``: ``env.action_names`` (``metadata["action_names"]``), the paper's order
up, down, left, right.

Seeding. All randomness (layouts of variable worlds, random starts and goals) comes from
one ``numpy.random.Generator``, Gymnasium's ``env.np_random``: ``reset(seed=s)`` seeds it
through ``super().reset``, and ``GridEnv(task, seed=s)`` seeds it at construction (the
same generator: ``np.random.default_rng(s)``), so the same seed gives the same sequence of
epochs, whichever way it was given.

Every epoch is solvable: the goal (a cell, or some state satisfying the predicate) is
reachable from the start, and the start is never a goal state. A variable world whose
egocentric torus view would show the same percept at two cells (a layout that repeats
under a shift) is redrawn, so a goal percept always names one cell.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from lead1.errors import InputError
from lead1.envs.tasks import Task, load_task
from lead1.model.vocabulary import PAPER_ACTIONS, PAPER_LABELS, Vocabulary
from lead1.envs.world import Percept, Pos, World, random_layout, render_layout, render_percept

#: Draws of a variable layout before generation gives up (it never does at fraction 0.3).
MAX_LAYOUT_TRIES = 1000


class GridEnv(gym.Env):
    """One task's environment. ``task``: a :class:`lead1.envs.tasks.Task`, or what
    :func:`lead1.envs.tasks.load_task` takes (a number, a name, a task file); ``seed``: an int
    or None (fresh entropy at the first reset); ``render_mode``: None, "ansi" or
    "rgb_array".

    ``reset()`` returns ``(observation, info)`` with info keys ``goal_percept`` (the
    percept, as label names, at the goal cell for a single-state goal, whatever
    ``given_by`` says; None for a predicate goal), ``given_by`` (the task's),
    ``optimal`` (BFS length start -> goal), ``world`` (the epoch's :class:`World`),
    ``start``, ``goal`` (a position or None), ``goal_states`` (the set of goal positions),
    ``epoch`` (0-based).

    ``step(action)`` (an index into :attr:`action_names`) returns ``(observation, reward,
    terminated, truncated, info)``: reward 1.0 iff the new state is a goal state, and then
    ``terminated``; ``truncated`` when the epoch's ``task.step_cap``-th action did not
    reach the goal. Info keys: ``position``, ``steps`` (actions taken in this epoch).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(self, task: Task | int | str, seed: int | None = None,
                 render_mode: str | None = None):
        if not isinstance(task, Task):
            task = load_task(task)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"render_mode {render_mode!r}: expected one of "
                             f"{', '.join(self.metadata['render_modes'])} (or none)")
        self.task = task
        self.render_mode = render_mode
        self.action_names: tuple[str, ...] = PAPER_ACTIONS
        self.label_names: tuple[str, ...] = PAPER_LABELS
        self._label_index = {lab: i for i, lab in enumerate(self.label_names)}
        self._fixed = task.fixed_world() if task.world.kind == "fixed" else None
        self.world: World | None = None
        h, w = self.view_shape
        self.observation_space = spaces.MultiDiscrete(
            np.full(h * w, len(self.label_names), dtype=np.int64))
        self.action_space = spaces.Discrete(len(self.action_names))
        self.metadata = {**type(self).metadata, "label_names": self.label_names,
                         "action_names": self.action_names, "view_shape": (h, w)}
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        self.epoch = -1
        self.position: Pos | None = None
        self.start: Pos | None = None
        self.goal: Pos | None = None
        self.goal_states: frozenset[Pos] = frozenset()
        self.steps = 0
        self._done = True
        self._obs_cache: dict[Pos, np.ndarray] = {}
        self._obs_world: World | None = None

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

    @property
    def vocabulary(self) -> Vocabulary:
        """The shape, actions and labels of this env's percepts (wrapping on a torus seen
        egocentrically)."""
        ws = self.task.world
        return Vocabulary(self.view_shape, self.action_names, self.label_names, (),
                          ws.topology == "torus" and ws.view == "egocentric")

    def observation(self, percept: Percept) -> np.ndarray:
        """``percept`` (label names) as an observation (a new array every call)."""
        index = self._label_index
        return np.array([index[lab] for lab in percept], dtype=np.int64)

    def _obs_at(self, pos: Pos) -> np.ndarray:
        """The observation at ``pos`` in this epoch's world: computed once per cell (the
        loop's inner step), a fresh copy returned every time."""
        obs = self._obs_cache.get(pos)
        if obs is None:
            obs = self._obs_cache[pos] = self.observation(self.world.percept(pos))
        return obs.copy()

    def percept(self) -> Percept:
        """The current percept, as label names."""
        return self.world.percept(self.position)

    # -- epochs -----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Begin a new epoch (a new random layout for a variable world, a new start and goal
        as the task's modes say). ``seed`` re-seeds the generator first; ``options`` are
        accepted and unused (the task decides everything)."""
        info = self._new_epoch(seed)
        return self._obs_at(self.start), info

    def reset_percept(self, *, seed: int | None = None):
        """:meth:`reset` with the percept (label names) for the observation:
        ``(percept, info)``, no array made (the agents' loop, :mod:`lead1.envs.adapter`)."""
        info = self._new_epoch(seed)
        return self.world.percept(self.start), info

    def _new_epoch(self, seed: int | None) -> dict:
        """The body of :meth:`reset`: the epoch's world, start and goal; its info."""
        super().reset(seed=seed)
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
        if world is not self._obs_world:
            self._obs_cache, self._obs_world = {}, world
        optimal = world.shortest_path_length(start, goals)
        info = {
            "goal_percept": world.percept(goal) if goal is not None else None,
            "given_by": self.task.goal.given_by,
            "optimal": optimal,
            "world": world,
            "start": start,
            "goal": goal,
            "goal_states": goals,
            "epoch": self.epoch,
        }
        return info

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
    def step(self, action):
        """Take ``action``, an index into :attr:`action_names` (an int or numpy integer)."""
        n = self.action_space.n
        # a plain int in range is the common case; anything else as Gymnasium decides
        if not (type(action) is int and 0 <= action < n) and \
                not self.action_space.contains(action):
            self._check_running()
            names = ", ".join(f"{i} {a}" for i, a in enumerate(self.action_names))
            raise InputError(f"action {action!r}: expected an integer in 0..{n - 1} "
                             f"({names})")
        name = self.action_names[int(action)]
        _, reward, terminated, truncated, info = self.step_percept(name)
        del info["reached"]                 # the agents' loop's key, not Gymnasium's
        return self._obs_at(self.position), reward, terminated, truncated, info

    def step_percept(self, name: str):
        """:meth:`step` by action name, with the percept (label names) for the
        observation: ``(percept, reward, terminated, truncated, info)``, no array made;
        ``info["reached"]`` is ``terminated`` (the agents' loop through
        :class:`lead1.envs.adapter.PerceptEnv`, whose adapter checks the name)."""
        # the one body of a step (step() calls it): the baselines' inner loop, where a
        # call more a step was 2-3% of ADP's trial on task 8
        if self._done:
            self._check_running()
        self.position = position = self.world.step(self.position, name)
        self.steps += 1
        terminated = position in self.goal_states
        truncated = not terminated and self.steps >= self.task.step_cap
        self._done = terminated or truncated
        return (self.world.percept(position), 1.0 if terminated else 0.0, terminated,
                truncated, {"position": position, "steps": self.steps, "reached": terminated})

    def _check_running(self) -> None:
        if self._done:
            raise RuntimeError("the epoch is over (or never began): call reset() first")

    # -- rendering --------------------------------------------------------------------
    def render(self):
        """The current epoch as ``render_mode`` says: "ansi", the world as text (``A`` at the
        agent, ``G`` at the goal cell, ``g`` at the states satisfying a goal predicate)
        beside the agent's view; "rgb_array", the same drawn as an image
        (:func:`lead1.envs.render.frame`); None without a render mode."""
        if self.render_mode is None:
            return None
        if self.world is None:
            raise RuntimeError("call reset() first")
        if self.render_mode == "rgb_array":
            from lead1.envs.render import frame

            return frame(self.world, self.position, self.goal, self.goal_states)
        marks = {p: "g" for p in self.goal_states} if self.goal is None else {}
        if self.goal is not None:
            marks[self.goal] = "G"
        marks[self.position] = "A"
        world = render_layout(self.world.layout, marks).splitlines()
        view = render_percept(self.percept(), self.world.view_shape).splitlines()
        width = max(len(x) for x in world)
        lines = [f"{'world':<{width}}    view"]
        for k in range(max(len(world), len(view))):
            left = world[k] if k < len(world) else ""
            right = view[k] if k < len(view) else ""
            lines.append(f"{left:<{width}}    {right}".rstrip())
        return "\n".join(lines) + "\n"

    def close(self) -> None:
        """Nothing to release (no window); safe to call twice."""
