"""How a Gymnasium environment is seen by the project's agents: the adapter contract.

The agents (:mod:`lead1.agents`) act on *percepts*, tuples of label names (the grid cells
row by row, then one value per named attribute; :mod:`lead1.model.vocabulary`), and answer with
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

:func:`adapter_for` finds the adapter of an env (:data:`ADAPTERS`, by name, first match) and
:class:`PerceptEnv` drives the env through it: ``reset()`` -> ``(percept, epoch, info)``,
``step(name)`` -> ``(percept, reward, terminated, truncated, info)``. The project's own
:class:`lead1.envs.grid_env.GridEnv` has the first adapter,
:class:`lead1.envs.grid_adapter.GridAdapter`.

An adapter may also offer ``direct(env)``: an env that speaks percepts and action names
itself (``reset_percept(seed=)`` -> ``(percept, info)``, ``step_percept(name)`` -> the
five values with ``info["reached"]``), or None. :class:`PerceptEnv` then skips the
observation round trip (label names -> index array -> label names), which cost the
baselines more than the rest of the environment's step (benchmarks/README.md).

An adapter may offer ``reset(seed)`` too, the bound env's reset as :class:`PerceptEnv`
makes it (MiniGrid's: without BabyAI's notes of rejected level draws on stdout).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Protocol

from lead1.errors import InputError
from lead1.model.vocabulary import Vocabulary

Percept = tuple[str, ...]
#: Most decoded observations an adapter keeps.
PERCEPT_CACHE = 50_000


@dataclass(frozen=True)
class EpochInfo:
    """What an env's ``reset`` info says for the agents and the results row."""

    goal_percept: Percept | None
    given_by: str
    optimal: int | None
    #: why ``optimal`` is None where the env could not tell (the rows' ``optimal_note``)
    optimal_note: str | None = None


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


#: The adapters by name, tried in this order by :func:`adapter_for`: MiniGrid on its own
#: observation (only envs wrapped for it: ``--view native``), the project's grid envs,
#: then Farama's MiniGrid. Each is ``"module:Class"``, imported on first use, so this
#: contract imports none of its implementations (no import circle) and ``lead1 --help``
#: imports no environment library.
ADAPTERS: dict[str, str] = {
    "minigrid-native": "lead1.envs.minigrid_native:MiniGridNativeAdapter",
    "lead1-grid": "lead1.envs.grid_adapter:GridAdapter",
    "minigrid": "lead1.envs.minigrid:MiniGridAdapter",
}


def adapter_class(name: str) -> type:
    """The adapter class registered as ``name`` (:data:`ADAPTERS`), imported on use."""
    try:
        module, cls = ADAPTERS[name].split(":")
    except KeyError:
        raise InputError(f"no adapter named {name!r} (adapters: {', '.join(ADAPTERS)})") from None
    return getattr(importlib.import_module(module), cls)


def adapter_for(env, env_id: str | None = None):
    """The adapter bound to ``env``; one InputError if no adapter knows it."""
    for name in ADAPTERS:
        a = adapter_class(name)()
        if a.matches(env):
            return a.bind(env)
    what = env_id or type(env.unwrapped).__name__
    raise InputError(f"--env {what}: no adapter for this environment (adapters: "
                     f"{', '.join(ADAPTERS)})")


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
        direct = getattr(self.adapter, "direct", None)
        self._direct = direct(env) if direct is not None else None
        self._names = frozenset(self.vocabulary.actions)

    def reset(self, seed: int | None = None):
        """A new epoch: ``(percept, EpochInfo, info)``."""
        if self._direct is not None:
            percept, info = self._direct.reset_percept(seed=seed)
            return percept, self.adapter.epoch_info(info), info
        reset = getattr(self.adapter, "reset", None)
        obs, info = reset(seed) if reset is not None else self.env.reset(seed=seed)
        return self.adapter.percept(obs), self.adapter.epoch_info(info), info

    def step(self, action: str):
        """Take the action named ``action``: ``(percept, reward, terminated, truncated,
        info)``, reward as the adapter says; ``info["reached"]`` the adapter's verdict."""
        if self._direct is not None and action in self._names:
            return self._direct.step_percept(action)
        a = self.adapter
        obs, reward, terminated, truncated, info = self.env.step(a.action(action))
        r = a.reward(reward, terminated, truncated, info)
        info["reached"] = a.reached(reward, terminated, truncated, info)
        return a.percept(obs), r, bool(terminated), bool(truncated), info

    def close(self) -> None:
        self.env.close()
