"""The one interface every agent implements, and the registry ``lead1 run --agent`` uses.

The experiment runner drives an agent through epochs like this::

    agent.begin_epoch(percept, epoch_start)          # new epoch, first percept
    while not done:
        action = agent.act(percept, reward)          # r_t of the current percept
        percept, reward, terminated, truncated, info = env.step(action)
    agent.end_epoch(percept, reward, reached)        # last transition, no action

``act`` receives the reinforcement r_t of the *current* percept (1 iff it is a goal state).
The first ``act`` of an epoch gets the reward of the start state, which is always 0: a
start is never a goal state.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from lead1.model.vocabulary import PAPER_ACTIONS, Vocabulary

Percept = tuple[str, ...]


@dataclass(frozen=True)
class EpochStart:
    """What an agent is told when an epoch begins.

    goal_percept: the percept at the goal cell when this epoch's goal is a single state
        (tasks 1-5 and 8), else None (predicate goals). LEAD1 uses it as the injected goal
        when ``given_by == "injection"``; ADP knows that identity's reward of 1 from the
        epoch's start (``docs/reconstruction.md#baselines``); Q-learning ignores it.
    given_by: "injection" or "reinforcement", as the task says (baselines always use
        reinforcement, whatever it says).
    shape: (H, W) of the percept.
    epoch: 0-based epoch number within the trial.
    actions: the environment's action names, in its order: what ``act`` answers with,
        and the order an agent's random choices index into (the paper's tasks: up,
        down, left, right).
    vocabulary: the environment's :class:`lead1.model.vocabulary.Vocabulary` (shape, actions,
        labels, attributes), or None where the caller gives only the shape.
    """

    goal_percept: Percept | None
    given_by: str
    shape: tuple[int, int]
    epoch: int
    actions: tuple[str, ...] = PAPER_ACTIONS
    vocabulary: Vocabulary | None = None


class Agent(ABC):
    """An agent acting in a grid world through percepts and rewards only."""

    name: str = "agent"
    #: the agent's parameters: a dataclass of ``lead1.agents.params.param`` fields, each
    #: with a docstring-like note, its default and range (what ``--param`` and sweep files
    #: set); None for an agent without any
    Params: type | None = None

    @abstractmethod
    def begin_epoch(self, percept: Percept, start: EpochStart) -> None:
        """A new epoch starts in ``percept``; no transition links it to the last epoch."""

    @abstractmethod
    def act(self, percept: Percept, reward: float) -> str:
        """Choose an action in ``percept``: one of the epoch's ``EpochStart.actions``."""

    @abstractmethod
    def end_epoch(self, percept: Percept, reward: float, reached: bool) -> None:
        """The epoch ended in ``percept`` (goal reached or step cap): learn from it."""

    def stats(self) -> dict:
        """Counters for benchmarks and traces (e.g. trees rebuilt); empty by default."""
        return {}

    def close(self) -> None:
        """Release what the agent holds (e.g. its Prolog model)."""


_REGISTRY: dict[str, str] = {
    # name -> "module:Class", imported on demand so `lead1 --help` stays light
    "lead1": "lead1.agents.lead1:Lead1Agent",
    "qlearning": "lead1.agents.qlearning:QLearningAgent",
    "adp": "lead1.agents.adp:ADPAgent",
    "ppo": "lead1.agents.sb3:PPOAgent",          # optional extra 'deep'
    "dqn": "lead1.agents.sb3:DQNAgent",
}


def agent_class(name: str):
    """The class registered as ``name`` (imported now)."""
    from importlib import import_module

    from lead1.errors import InputError

    if name not in _REGISTRY:
        raise InputError(f"unknown agent '{name}': choose one of {', '.join(_REGISTRY)}")
    module, cls = _REGISTRY[name].split(":")
    return getattr(import_module(module), cls)
