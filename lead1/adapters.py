"""How a Gymnasium environment is seen by the project's agents: the adapter contract.

The agents (:mod:`lead1.agents`) act on *percepts*, tuples of label names (the grid cells
row by row, then one value per named attribute; :mod:`lead1.vocabulary`), and answer with
action *names*. A Gymnasium env speaks in observations and action indices. An adapter
says, for one family of envs:

- ``vocabulary(env)``: the percepts' shape, labels and attributes, and the env's actions
  named in the env's own order (agents index their random choices into that order);
- ``percept(obs)``: an observation as a percept;
- ``action(name)``: a name as the env's action;
- ``reward(reward, terminated, truncated, info)``: the reinforcement the agents get
  (1 for a goal state in the paper's worlds);
- ``reached(reward, terminated, truncated, info)``: whether the epoch ended at the goal
  (an epoch ends when the env says terminated or truncated);
- ``epoch_info(info)``: what ``reset``'s info tells an agent at an epoch's start: the
  goal percept (or None), how the goal is given ("injection" or "reinforcement"), and
  the optimal length of the epoch, or None where the env knows none.

:func:`adapter_for` finds the adapter of an env (:data:`ADAPTERS`, first match) and
:class:`PerceptEnv` drives the env through it: ``reset()`` -> ``(percept, epoch, info)``,
``step(name)`` -> ``(percept, reward, terminated, truncated, info)``. The project's own
:class:`lead1.env.GridEnv` has the first adapter, :class:`GridAdapter`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from lead1.errors import InputError
from lead1.vocabulary import Vocabulary

Percept = tuple[str, ...]
#: Most decoded observations an adapter keeps.
_PERCEPT_CACHE = 50_000


@dataclass(frozen=True)
class EpochInfo:
    """What an env's ``reset`` info says for the agents and the results row."""

    goal_percept: Percept | None
    given_by: str
    optimal: int | None


class Adapter(Protocol):
    """One family of envs, seen as percepts and action names."""

    name: str

    def matches(self, env) -> bool: ...
    def vocabulary(self, env) -> Vocabulary: ...
    def percept(self, obs) -> Percept: ...
    def action(self, name: str): ...
    def reward(self, reward, terminated, truncated, info) -> float: ...
    def reached(self, reward, terminated, truncated, info) -> bool: ...
    def epoch_info(self, info) -> EpochInfo: ...
    def task_name(self, env) -> str: ...


class GridAdapter:
    """The adapter of :class:`lead1.env.GridEnv` (the paper's tasks, any task file).

    Observations are label indices into ``env.label_names``; actions are indices into
    ``env.action_names``; the env's reward is already the paper's reinforcement (1 at a
    goal state, where the env terminates); ``reset``'s info carries the goal percept, how
    the task gives it and the epoch's BFS-optimal length.
    """

    name = "lead1-grid"

    def __init__(self, env=None):
        self._labels: tuple[str, ...] = ()
        self._actions: dict[str, int] = {}
        self._percepts: dict[bytes, Percept] = {}
        if env is not None:
            self.bind(env)

    def matches(self, env) -> bool:
        from lead1.env import GridEnv

        return isinstance(env.unwrapped, GridEnv)

    def bind(self, env) -> "GridAdapter":
        u = env.unwrapped
        self._labels = tuple(u.label_names)
        self._actions = {a: i for i, a in enumerate(u.action_names)}
        self._vocabulary = u.vocabulary
        self._task_name = u.task.name
        return self

    def vocabulary(self, env=None) -> Vocabulary:
        return self._vocabulary

    def percept(self, obs) -> Percept:
        # one tuple per distinct observation: a trial meets few, and steps are many
        key = obs.tobytes()
        p = self._percepts.get(key)
        if p is None:
            if len(self._percepts) >= _PERCEPT_CACHE:    # new worlds every epoch: bounded
                self._percepts.clear()
            labels = self._labels
            p = self._percepts[key] = tuple(labels[i] for i in obs.tolist())
        return p

    def action(self, name: str) -> int:
        try:
            return self._actions[name]
        except KeyError:
            raise InputError(f"unknown action {name!r}: this env's actions are "
                             f"{', '.join(self._actions)}") from None

    def reward(self, reward, terminated, truncated, info) -> float:
        return float(reward)

    def reached(self, reward, terminated, truncated, info) -> bool:
        return bool(terminated)

    def epoch_info(self, info) -> EpochInfo:
        return EpochInfo(info["goal_percept"], info["given_by"], info["optimal"])

    def task_name(self, env=None) -> str:
        return self._task_name


def _adapters() -> list[type]:
    from lead1.adapters_minigrid import MiniGridAdapter

    return [GridAdapter, MiniGridAdapter]


#: Adapter classes, tried in order by :func:`adapter_for`: the project's grid envs, then
#: Farama's MiniGrid (:mod:`lead1.adapters_minigrid`).
ADAPTERS: list[type] = _adapters()


def adapter_for(env, env_id: str | None = None):
    """The adapter bound to ``env``; one InputError if no adapter knows it."""
    for cls in ADAPTERS:
        a = cls()
        if a.matches(env):
            return a.bind(env)
    what = env_id or type(env.unwrapped).__name__
    raise InputError(f"--env {what}: no adapter for this environment (adapters: "
                     f"{', '.join(c.name for c in ADAPTERS)})")


class PerceptEnv:
    """A Gymnasium env driven in percepts and action names, through its adapter.

    ``PerceptEnv(env)`` finds the adapter (:func:`adapter_for`). ``vocabulary`` the
    percepts' vocabulary (actions in the env's order); ``env`` the Gymnasium env itself
    (e.g. for ``render()``).
    """

    def __init__(self, env, adapter=None, env_id: str | None = None):
        self.env = env
        self.adapter = adapter if adapter is not None else adapter_for(env, env_id)
        self.vocabulary: Vocabulary = self.adapter.vocabulary(env)
        self.task_name: str = self.adapter.task_name(env)

    def reset(self, seed: int | None = None):
        """A new epoch: ``(percept, EpochInfo, info)``."""
        obs, info = self.env.reset(seed=seed)
        return self.adapter.percept(obs), self.adapter.epoch_info(info), info

    def step(self, action: str):
        """Take the action named ``action``: ``(percept, reward, terminated, truncated,
        info)``, reward as the adapter says; ``info["reached"]`` the adapter's verdict."""
        a = self.adapter
        obs, reward, terminated, truncated, info = self.env.step(a.action(action))
        r = a.reward(reward, terminated, truncated, info)
        info["reached"] = a.reached(reward, terminated, truncated, info)
        return a.percept(obs), r, bool(terminated), bool(truncated), info

    def close(self) -> None:
        self.env.close()
