"""MiniGrid on its own observation (``lead1 run --env ID --view native``): the adapter.

The agent's percept is what MiniGrid's observation holds and nothing else: the 7 x 7
``image`` (a partial view ahead of the agent, turned so that the agent faces up, walls
hiding what lies behind them), the ``direction`` and the ``mission`` (the reward comes
with every step). Nothing is read from the env's state (no position, no grid): an env
this adapter drives may be wrapped in :class:`ObservationOnly`, which gives nothing else.

The percept: the 49 view cells row by row, the farthest row first (the agent's cell is
the middle of the last row; MiniGrid shows there what the agent carries), each a label as
in :mod:`lead1.envs.minigrid` plus ``unseen`` (a cell MiniGrid hides), then two
attributes: ``carrying`` (the label of the object in the agent's cell, or ``nothing``)
and ``direction`` (``east``, ``south``, ``west``, ``north``: MiniGrid's 0-3). The
mission string is not in the percept: every env run natively here has one mission.

The LEAD1 agent does not learn from these views directly: it places each one in a map it
builds itself (:mod:`lead1.agents.egomap`). The map's side is the one fact given in
advance, the ``map_size`` of :class:`NativeView` (by default 2 max(W, H) - 1 for the env's
width and height, read once when the env is wrapped: the full view's size, so that the
map can hold the whole world wherever the agent stands).

The judge: :class:`NativeView` also puts the epoch's optimal length in ``reset``'s info,
computed from the true state as for the full view (:func:`lead1.envs.optimal.optimal`: a
step onto the goal square, or a search over the env's own dynamics to its first rewarded
step, checked by replay), for the results rows only; the adapter gives it to the runner, never to an agent
(:class:`lead1.agents.base.EpochStart` has no such field).
"""
from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym

from lead1.envs.adapter import EpochInfo, Percept
from lead1.envs.defaults import LEAD1_NATIVE
from lead1.envs.minigrid import COLOURS, MiniGridAdapter, labels as minigrid_labels
from lead1.envs.minigrid_view import ACTIONS, NOTHING
from lead1.errors import InputError
from lead1.model.vocabulary import Vocabulary

#: a cell MiniGrid's observation hides (its object index 0)
UNSEEN = "unseen"
#: MiniGrid's directions 0-3, as the ``direction`` attribute's values
DIRECTION_NAMES: tuple[str, ...] = ("east", "south", "west", "north")
#: the attributes of a native percept
NATIVE_ATTRIBUTES: tuple[str, ...] = ("carrying", "direction")
#: MiniGrid's view side (its ``agent_view_size`` default)
VIEW = 7

# MiniGrid's encoding (minigrid.core.constants), copied so that nothing imports MiniGrid
_OBJECTS = ("unseen", "empty", "wall", "floor", "door", "key", "ball", "box", "goal",
            "lava", "agent")
_DOOR_STATES = ("open", "closed", "locked")


def native_labels() -> tuple[str, ...]:
    """Every label of a native percept: MiniGrid's, ``unseen``, the four directions."""
    return minigrid_labels() + (UNSEEN,) + DIRECTION_NAMES


def hides_behind(label: str) -> bool:
    """Whether a cell showing ``label`` hides what lies behind it from MiniGrid's view
    (its ``see_behind``: walls and closed or locked doors)."""
    return label == "wall" or (label.startswith("door_")
                               and label.endswith(("_closed", "_locked")))


def cell_label(kind: int, colour: int, state: int) -> str:
    """The label of one encoded cell of MiniGrid's ``image`` (type, colour, state)."""
    name = _OBJECTS[kind]
    if name == "door":
        return f"door_{COLOURS[colour]}_{_DOOR_STATES[state]}"
    if name in ("key", "ball", "box"):
        return f"{name}_{COLOURS[colour]}"
    return name


def native_percept(obs) -> Percept:
    """The percept of one MiniGrid observation (a dict with ``image`` and ``direction``)."""
    image = obs["image"]
    side = image.shape[0]
    cells = [cell_label(*(int(v) for v in image[c][r])) for r in range(side)
             for c in range(side)]                    # image[x][y]: row y, column x
    agent = cells[(side - 1) * side + side // 2]
    carrying = agent if agent not in ("empty", UNSEEN) else NOTHING
    return tuple(cells) + (carrying, DIRECTION_NAMES[int(obs["direction"])])


@dataclass(frozen=True)
class NativeVocabulary(Vocabulary):
    """A native percept's vocabulary, with the side of the map the agent builds."""

    map_size: int = 0


class ObservationOnly(gym.Wrapper):
    """A MiniGrid env that gives its observation, reward, terminated and truncated, and
    nothing else: ``info`` is empty, ``unwrapped`` and every attribute not of this class
    raise (what the test of the native view runs the agent under)."""

    def __init__(self, env, name: str = "MiniGrid"):
        super().__init__(env)
        self.name = name

    def reset(self, *, seed=None, options=None):
        obs, _ = self.env.reset(seed=seed, options=options)
        return obs, {}

    def step(self, action):
        obs, reward, terminated, truncated, _ = self.env.step(action)
        return obs, reward, terminated, truncated, {}

    @property
    def unwrapped(self):
        raise AttributeError("ObservationOnly: the env's state is not observable")

    @property
    def spec(self):
        return None

    def __getattr__(self, name):
        raise AttributeError(f"ObservationOnly: no {name!r} (only the observation)")


class NativeView(gym.Wrapper):
    """A MiniGrid env seen natively (:class:`MiniGridNativeAdapter`); ``reset``'s info
    holds only ``optimal`` and ``optimal_note`` (the judge's, from the true state, for the
    rows), ``step``'s nothing. ``map_size``: the side of the agent's map (0: 2 max(W, H) - 1)."""

    def __init__(self, env, map_size: int = 0):
        super().__init__(env)
        u = env.unwrapped
        self.map_size = int(map_size) or 2 * max(int(u.width), int(u.height)) - 1
        if self.map_size < 1 or self.map_size % 2 == 0:
            raise InputError(f"map size: an odd number >= 1, got {self.map_size}")

    def reset(self, *, seed=None, options=None):
        from lead1.envs.minigrid import optimal_plan
        from lead1.envs.optimal import optimal   # the full view's judge, any goal

        obs, _ = self.env.reset(seed=seed, options=options)
        best = optimal(self.env, goal_square=optimal_plan)   # MiniGrid's own six actions
        return obs, {"optimal": best.length, "optimal_note": best.note}

    def step(self, action):
        obs, reward, terminated, truncated, _ = self.env.step(action)
        return obs, reward, terminated, truncated, {}


def native_env(env, env_id: str | None = None, map_size: int = 0) -> NativeView:
    """``env`` (a MiniGrid env) in :class:`NativeView`; one InputError for another env."""
    try:
        from minigrid.minigrid_env import MiniGridEnv
    except ImportError:
        MiniGridEnv = ()
    if not isinstance(env.unwrapped, MiniGridEnv):
        raise InputError(f"--view native: only for MiniGrid envs, not {env_id or env}")
    return NativeView(env, map_size)


class MiniGridNativeAdapter:
    """The adapter of a MiniGrid env in :class:`NativeView` or :class:`ObservationOnly`:
    percepts from the observation alone."""

    name = "minigrid-native"
    #: the agents' defaults on MiniGrid's own observation, beneath --param
    #: (lead1.envs.defaults: the full view's but for the six measured on it alone)
    defaults = {"lead1": LEAD1_NATIVE}

    def matches(self, env) -> bool:
        return isinstance(env, (NativeView, ObservationOnly))

    def bind(self, env) -> "MiniGridNativeAdapter":
        self._env = env
        self._map_size = getattr(env, "map_size", 0) if isinstance(env, NativeView) else 0
        spec = env.spec if isinstance(env, NativeView) else None
        self._task_name = spec.id if spec is not None else getattr(env, "name", "MiniGrid")
        self._index = {a: i for i, a in enumerate(ACTIONS)}
        self._side = int(env.observation_space["image"].shape[0])
        return self

    def vocabulary(self, env=None) -> NativeVocabulary:
        return NativeVocabulary((self._side, self._side), ACTIONS, native_labels(),
                                NATIVE_ATTRIBUTES, False, map_size=self._map_size)

    def percept(self, obs) -> Percept:
        return native_percept(obs)

    def action(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise InputError(f"unknown action {name!r}: this env's actions are "
                             f"{', '.join(ACTIONS)}") from None

    # MiniGrid's reward read as the full view's adapter reads it: 1 on reaching a goal,
    # -1 for an episode ended without reward (a failure: lava), else 0
    reward = MiniGridAdapter.reward
    reached = MiniGridAdapter.reached
    # the bound env's reset, BabyAI's notes of rejected draws kept off stdout (quiet_reset)
    reset = MiniGridAdapter.reset

    def epoch_info(self, info) -> EpochInfo:
        return EpochInfo(None, "reinforcement", info.get("optimal"), info.get("optimal_note"))

    def task_name(self, env=None) -> str:
        return self._task_name
