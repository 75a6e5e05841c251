"""Farama's MiniGrid envs under the adapter contract (:mod:`lead1.envs.adapter`).

    lead1 run --env MiniGrid-DoorKey-5x5-v0 --agent lead1 --epochs 50 --seed 0

The percept is :mod:`lead1.envs.minigrid_view`'s: the whole world in an egocentric, rotated
S x S view (S = 2 max(H, W) - 1; the agent at the centre facing up, ``outside`` beyond the
grid, the centre showing what lies under the agent), then the attribute ``carrying``. It
is read from the env's state after every ``reset``/``step`` (MiniGrid's own observation,
a 7 x 7 partial view, is not used). Labels name an object's type, colour and state
(``door_yellow_locked``, ``key_red``, ``lava``, ``goal``, ``wall``, ``empty``,
``outside``).

Actions: ``left``, ``right``, ``forward``, ``pickup``, ``drop``, ``toggle``, MiniGrid's
indices 0-5 (``done`` is left out: it changes nothing).

Missions (``docs/minigrid.md#missions``): an env whose mission varies between episodes
(:func:`lead1.envs.missions.has_mission`: GoToDoor, Fetch, PutNear, BabyAI, ...) has
eight more attributes after ``carrying``: the six slots of its mission
(:data:`lead1.envs.missions.MISSION_ATTRIBUTES`), ``last_action``, the action that led
to the percept (``none`` at an episode's start), and ``last_carrying``, what the agent
carried before that action (``carrying`` at the start); and the action ``done`` (index 6).
GoToDoor and GoToObject reward ``done`` beside the right object and end the episode on
``toggle``, steps that change nothing else in view, so without ``last_action`` the same
percept would be rewarded after one action and not after another; PutNear ends an
episode on a ``drop`` only when something was carried, which only ``last_carrying``
shows once it lies on the floor. Envs with a fixed mission keep the percept and actions
above.

Reinforcement: MiniGrid pays ``1 - 0.9 * steps / max_steps`` on reaching the goal and 0
otherwise; the agents get 1 for a reward > 0 (the goal reached, as in the paper's
worlds), -1 for an episode that *terminates* without reward (stepping into lava, hitting
a moving obstacle: a failure state) and 0 otherwise, so that the failure is as visible
to every agent as the goal is. A truncated episode (MiniGrid's ``max_steps``) is neither.

Optimal length: a breadth-first search over the true state (position, direction, carried
object and every cell's object, so doors' states and a key picked up or dropped) from
the epoch's start to a step onto the goal, never through lava (:func:`optimal_plan`);
the rows' ratio and verdicts then mean what they mean on the paper's tasks. Moving
obstacles (``Dynamic-Obstacles``) are taken where they stand at the start. That search
serves the envs that reward a step onto the goal square and, with the rewarded object
marked (:func:`lead1.envs.optimal.pickup_target`), those that reward its pick-up; every
other goal (missions, BabyAI) is searched over the env's own dynamics
(:mod:`lead1.envs.optimal`, which ``epoch_info`` calls).
"""
from __future__ import annotations

import contextlib
import io
import sys
from collections import deque

from lead1.envs.adapter import EpochInfo, Percept
from lead1.envs.defaults import LEAD1_MINIGRID
from lead1.errors import InputError
from lead1.envs.minigrid_view import (ACTIONS, ATTRIBUTES, DIRECTIONS, NOTHING, OUTSIDE,
                                 minigrid_percept, minigrid_shape, object_label)
from lead1.envs.missions import (COLOURS, MISSION_ATTRIBUTES, NONE, has_mission,
                                 mission_labels, mission_slots)
from lead1.model.vocabulary import Vocabulary

#: MiniGrid's colours (lead1.envs.missions.COLOURS) and the kinds of objects its worlds
#: hold (its constants, copied so that the vocabulary is known without importing MiniGrid).
_PLAIN = ("empty", "wall", "floor", "goal", "lava", OUTSIDE)
_CARRIED = ("key", "ball", "box")
#: A mission env's attributes after the mission's slots: what the last step was, which
#: its percept alone may not show (the action; what was carried before it).
STEP_ATTRIBUTES = ("last_action", "last_carrying")


def labels() -> tuple[str, ...]:
    """Every label a MiniGrid percept can show (``carrying``'s values included)."""
    out = list(_PLAIN)
    for c in COLOURS:
        out += [f"{k}_{c}" for k in _CARRIED]
        out += [f"door_{c}_{s}" for s in ("locked", "closed", "open")]
    return tuple(out) + (NOTHING,)


def _passable(label: str) -> bool:
    """MiniGrid's ``can_overlap``: the agent may stand there."""
    return label in ("empty", "floor", "goal", "lava") or label.endswith("_open")


#: In a search state, what marks the object whose pick-up the env rewards (its ``obj``:
#: :func:`lead1.envs.optimal.pickup_target`), and what joins a box's label to its
#: contents' label.
TARGET = "*"
CONTAINS = "|"


def _front(width: int, state) -> int | None:
    """The index in the state's grid of the cell the agent faces (None: off the grid)."""
    x, y, d, _, g = state
    dx, dy = DIRECTIONS[d]
    fx, fy = x + dx, y + dy
    return fy * width + fx if 0 <= fx < width and 0 <= fy < len(g) // width else None


def successor(width: int, state, action: str):
    """MiniGrid's dynamics on a state whose grid is a flat tuple of labels (row by row,
    ``width`` wide):
    ``(next state, outcome)``, outcome ``"goal"`` (a rewarded step: onto the goal square,
    or the pick-up of the label marked :data:`TARGET`), ``"fail"`` (lava) or None. A state
    is ``(x, y, direction, carried label, grid)``; a box's label carries its contents'
    (``box_red|key_blue``, ``box_red|empty``: :func:`true_state`), which a ``toggle``
    leaves in its place."""
    x, y, d, carry, g = state
    if action == "left":
        return (x, y, (d - 1) % 4, carry, g), None
    if action == "right":
        return (x, y, (d + 1) % 4, carry, g), None
    i = _front(width, state)
    if i is None:
        return state, None
    fx, fy = i % width, i // width
    front = g[i]
    if action == "forward":
        if not _passable(front):
            return state, None
        nxt = (fx, fy, d, carry, g)
        return nxt, "goal" if front == "goal" else "fail" if front == "lava" else None
    if action == "pickup":
        if carry == NOTHING and front.split("_")[0] in _CARRIED:
            nxt = (x, y, d, front, g[:i] + ("empty",) + g[i + 1:])
            return nxt, "goal" if front.split(CONTAINS)[0].endswith(TARGET) else None
        return state, None
    if action == "drop":
        if carry != NOTHING and front == "empty":
            return (x, y, d, NOTHING, g[:i] + (carry,) + g[i + 1:]), None
        return state, None
    if action == "toggle" and front.startswith("door_"):
        _, colour, s = front.split("_")
        if s == "locked":
            s = "open" if carry.rstrip(TARGET) == f"key_{colour}" else s
        else:
            s = "closed" if s == "open" else "open"
        return (x, y, d, carry, g[:i] + (f"door_{colour}_{s}",) + g[i + 1:]), None
    if action == "toggle" and CONTAINS in front:     # a box: its contents take its place
        return (x, y, d, carry, g[:i] + (front.split(CONTAINS, 1)[1],) + g[i + 1:]), None
    return state, None


def _search_label(obj, target) -> str:
    """:func:`object_label`, and for the search a box's contents after a
    :data:`CONTAINS` and the rewarded object marked :data:`TARGET`."""
    label = object_label(obj)
    if obj is not None and obj is target:
        label += TARGET
    if obj is not None and obj.type == "box":
        label += CONTAINS + _search_label(obj.contains, target)
    return label


def true_state(env, target=None):
    """``(state, width)`` of a MiniGrid env for :func:`successor`; ``target``: the object
    whose pick-up is rewarded (:func:`lead1.envs.optimal.pickup_target`), marked in
    the state."""
    u = env.unwrapped
    g = tuple(_search_label(u.grid.get(x, y), target) for y in range(u.grid.height)
              for x in range(u.grid.width))
    carry = _search_label(u.carrying, target) if u.carrying is not None else NOTHING
    x, y = (int(v) for v in u.agent_pos)
    return (x, y, int(u.agent_dir), carry, g), u.grid.width


def _dominated(width: int, state, action: str, loose: dict) -> bool:
    """A step no shortest plan takes, so the search need not: closing an open door (a
    closed door only blocks, and opening it again costs a step), or a ``drop`` while no
    other object lies in the world to be picked up (carrying blocks nothing, so the plan
    without the drop and its pick-up is shorter). ``loose``: per grid (by identity, the
    search keeps every grid alive), whether it holds an object to pick up."""
    if action not in ("toggle", "drop"):
        return False
    carry, g = state[3], state[4]
    if action == "drop":
        k = id(g)
        if k not in loose:
            loose[k] = any(c.split("_")[0] in _CARRIED for c in g)
        return carry != NOTHING and not loose[k]
    i = _front(width, state)
    return i is not None and g[i].startswith("door_") and g[i].endswith("_open")


def optimal_plan(env, cap: int = 200_000, target=None) -> list[str] | None:
    """A shortest action sequence from the env's current state to a rewarded step (onto
    the goal; with ``target``, the pick-up of that object:
    :func:`lead1.envs.optimal.pickup_target`), never through lava (None: unreachable, or
    more than ``cap`` states searched). Steps no
    shortest plan takes are not searched (:func:`_dominated`: LockedRoom's six doors and
    its key, droppable anywhere, ran past the cap on some episodes without it)."""
    start, width = true_state(env, target)
    parent = {start: None}
    frontier = deque([start])
    loose: dict = {}
    while frontier:
        s = frontier.popleft()
        for a in ACTIONS:
            if _dominated(width, s, a, loose):
                continue
            t, outcome = successor(width, s, a)
            if outcome == "goal":
                plan = [a]
                while parent[s] is not None:
                    s, step = parent[s]
                    plan.append(step)
                return plan[::-1]
            if outcome == "fail" or t in parent:
                continue
            if len(parent) >= cap:
                return None
            parent[t] = (s, a)
            frontier.append(t)
    return None


#: what BabyAI's level generator prints on stdout at each rejected draw of a level
#: (``RoomGridLevel._gen_grid``): it draws again, so these are retries, not errors
GENERATION_NOTES = ("Sampling rejected:", "Timeout during mission generation:")


def quiet_reset(env, **kwargs):
    """``env.reset(**kwargs)`` without BabyAI's notes of rejected level draws on stdout
    (GoToRedBlueBall: 113 lines in 70 episodes, before the run's summary); whatever
    else the env prints passes."""
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            return env.reset(**kwargs)
    finally:
        kept = [line for line in out.getvalue().splitlines(keepends=True)
                if not line.startswith(GENERATION_NOTES)]
        if kept:
            sys.stdout.write("".join(kept))


class MiniGridAdapter:
    """The adapter of every ``minigrid.minigrid_env.MiniGridEnv`` (any wrappers around it)."""

    name = "minigrid"
    #: the agents' defaults on MiniGrid and BabyAI, beneath --param (lead1.envs.defaults)
    defaults = {"lead1": LEAD1_MINIGRID}
    #: ``lead1 run``'s verdict on MiniGrid and BabyAI (lead1.envs.defaults.env_criterion):
    #: the suite benchmark's, since a failure (lava, a wrong pick-up) ends an episode in
    #: few actions and the ratio alone would count it for the agent
    verdict = {"max_ratio": 1.2, "min_success": 0.95}

    def __init__(self):
        self._env = None

    def matches(self, env) -> bool:
        try:
            from minigrid.minigrid_env import MiniGridEnv
        except ImportError:
            return False
        return isinstance(env.unwrapped, MiniGridEnv)

    def bind(self, env) -> "MiniGridAdapter":
        self._env = env
        self._missions = has_mission(env)
        self._actions = ACTIONS + (("done",) if self._missions else ())
        self._index = {a: i for i, a in enumerate(self._actions)}   # MiniGrid's own indices
        self._last = NONE
        self._last_carrying = NOTHING
        spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
        self._task_name = spec.id if spec is not None else type(env.unwrapped).__name__
        return self

    def vocabulary(self, env=None) -> Vocabulary:
        # the shape is known only once a grid exists: MiniGrid builds it at reset
        u = self._env.unwrapped
        if getattr(u, "grid", None) is None:
            quiet_reset(self._env, seed=0)
        if self._missions:
            extra = tuple(v for v in dict.fromkeys(mission_labels(COLOURS) + self._actions)
                          if v not in labels())
            return Vocabulary(minigrid_shape(self._env), self._actions, labels() + extra,
                              ATTRIBUTES + MISSION_ATTRIBUTES + STEP_ATTRIBUTES, False)
        return Vocabulary(minigrid_shape(self._env), ACTIONS, labels(), ATTRIBUTES, False)

    def reset(self, seed: int | None = None):
        """The env's reset (:class:`lead1.envs.adapter.PerceptEnv` calls it), quiet."""
        return quiet_reset(self._env, seed=seed)

    def percept(self, obs) -> Percept:
        p = minigrid_percept(self._env)
        if not self._missions:
            return p
        u = self._env.unwrapped
        if u.step_count == 0:                               # a reset: no action yet
            return p + mission_slots(u.mission, COLOURS) + (NONE, p[-1])
        return p + mission_slots(u.mission, COLOURS) + (self._last, self._last_carrying)

    def action(self, name: str) -> int:
        try:
            index = self._index[name]
        except KeyError:
            raise InputError(f"unknown action {name!r}: this env's actions are "
                             f"{', '.join(self._actions)}") from None
        self._last = name
        carried = self._env.unwrapped.carrying      # before the step this action starts
        self._last_carrying = object_label(carried) if carried is not None else NOTHING
        return index

    def reward(self, reward, terminated, truncated, info) -> float:
        if reward > 0:
            return 1.0
        return -1.0 if terminated else 0.0

    def reached(self, reward, terminated, truncated, info) -> bool:
        return reward > 0

    def epoch_info(self, info) -> EpochInfo:
        from lead1.envs.optimal import optimal   # any goal, by the env's own dynamics

        best = optimal(self._env, goal_square=optimal_plan,
                       actions=self._index)
        return EpochInfo(None, "reinforcement", best.length, best.note)

    def task_name(self, env=None) -> str:
        return self._task_name
