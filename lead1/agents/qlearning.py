"""Tabular Q-learning over percept identities (the paper's model-free baseline;
docs/reconstruction.md#baselines).

The whole percept tuple is one state identity: two percepts that differ in one cell are
two unrelated states, which is why this agent cannot transfer to a new layout. Q-values
start at 0 and live in one table for the whole run (across epochs and worlds).

Update (Watkins & Dayan), on each transition ``s --a--> s'`` with the reward ``r`` of
``s'`` (1 iff ``s'`` is a goal state)::

    Q(s, a) += alpha * (r + gamma * max_b Q(s', b) - Q(s, a))     s' not terminal
    Q(s, a) += alpha * (r - Q(s, a))                              s' a goal (terminal)

An epoch cut by the step cap is not terminal: its last transition bootstraps from
``s'``. Actions are epsilon-greedy; ties between greedy actions (e.g. the four zeros of a
new state) are broken uniformly at random from the agent's seeded generator.

The goal reaches this agent through the reward only: ``EpochStart.goal_percept`` is
ignored (paper footnote 13; docs/reconstruction.md#baselines).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lead1.agents.base import Agent, EpochStart, Percept
from lead1.agents.params import make_params, param
from lead1.errors import InputError
from lead1.model.vocabulary import PAPER_ACTIONS


def _same_actions(agent, start: EpochStart) -> tuple[str, ...]:
    """The epoch's action names; an agent's tables are per action, so an agent that has
    learned already refuses an epoch with other actions."""
    actions = tuple(start.actions)
    if actions != agent.actions and agent._ids:
        raise InputError(f"{agent.name}: this epoch's actions {', '.join(actions)} differ "
                         f"from those learned so far ({', '.join(agent.actions)})")
    return actions


@dataclass(frozen=True)
class QLearningParams:
    """Hyperparameters of :class:`QLearningAgent` (defaults: ``docs/reconstruction.md#baselines``).

    learning_rate: alpha in (0, 1]. 1.0 suits a deterministic world (a reference
        Q-learner with 0.5 failed task 4 in 500 epochs).
    discount: gamma in [0, 1].
    epsilon: probability in [0, 1] of a uniformly random action, at the first epoch.
    epsilon_decay: in (0, 1]; epoch e (0-based) explores with
        ``max(epsilon_min, epsilon * epsilon_decay ** e)``. 1.0 (default): no decay.
    epsilon_min: floor in [0, 1] of the decayed exploration rate.
    """

    learning_rate: float = param(1.0, lo=0.0, hi=1.0, lo_open=True)
    discount: float = param(0.95, lo=0.0, hi=1.0)
    epsilon: float = param(0.1, lo=0.0, hi=1.0)
    epsilon_decay: float = param(1.0, lo=0.0, hi=1.0, lo_open=True)
    epsilon_min: float = param(0.0, lo=0.0, hi=1.0)


def epsilon_at(epsilon: float, decay: float, floor: float, epoch: int) -> float:
    """The exploration rate of 0-based ``epoch``: ``max(floor, epsilon * decay**epoch)``."""
    if decay == 1.0:
        return epsilon
    return max(floor, epsilon * decay ** epoch)


class QLearningAgent(Agent):
    """Epsilon-greedy tabular Q-learning; the state is the percept's identity.

    ``QLearningAgent(task, rng, **params)``: ``task`` is only used for its name (the agent
    knows nothing of the world), ``rng`` is the numpy Generator all its randomness comes
    from, ``params`` are the fields of :class:`QLearningParams`.
    """

    name = "qlearning"
    Params = QLearningParams

    def __init__(self, task, rng: np.random.Generator, **params):
        self.params = make_params(QLearningParams, params, self.name)
        self.task = task
        self.rng = rng
        self._ids: dict[Percept, int] = {}
        self.actions: tuple[str, ...] = PAPER_ACTIONS  # the env's, from each EpochStart
        self._q: list[list[float]] = []       # state id -> Q of each action (env's order)
        self._prev: tuple[int, int] | None = None  # (state id, action index) just taken
        self._epsilon = self.params.epsilon
        self._steps = 0
        self._updates = 0

    # -- table ------------------------------------------------------------------------
    def _state(self, percept: Percept) -> int:
        sid = self._ids.get(percept)
        if sid is None:
            sid = len(self._q)
            self._ids[percept] = sid
            self._q.append([0.0] * len(self.actions))
        return sid

    def q_values(self, percept: Percept) -> list[float]:
        """The Q-values of ``percept`` in the env's action order (zeros for an unseen
        percept)."""
        sid = self._ids.get(tuple(percept))
        return list(self._q[sid]) if sid is not None else [0.0] * len(self.actions)

    def _update(self, target: float) -> None:
        s, a = self._prev
        row = self._q[s]
        row[a] += self.params.learning_rate * (target - row[a])
        self._updates += 1

    # -- the Agent interface ----------------------------------------------------------
    def begin_epoch(self, percept: Percept, start: EpochStart) -> None:
        p = self.params
        self.actions = _same_actions(self, start)
        self._epsilon = epsilon_at(p.epsilon, p.epsilon_decay, p.epsilon_min, start.epoch)
        self._prev = None

    def act(self, percept: Percept, reward: float) -> str:
        s = self._state(percept)
        row = self._q[s]
        if self._prev is not None:
            self._update(reward + self.params.discount * max(row))
        rng = self.rng
        n = len(row)
        if self._epsilon > 0.0 and rng.random() < self._epsilon:
            a = int(rng.integers(n))
        else:
            best = max(row)
            ties = [i for i in range(n) if row[i] == best]
            a = ties[0] if len(ties) == 1 else ties[int(rng.integers(len(ties)))]
        self._prev = (s, a)
        self._steps += 1
        return self.actions[a]

    def end_epoch(self, percept: Percept, reward: float, reached: bool) -> None:
        if self._prev is not None:
            if reached:
                self._update(reward)
            else:
                row = self._q[self._state(percept)]
                self._update(reward + self.params.discount * max(row))
        self._prev = None

    def stats(self) -> dict:
        return {"states": len(self._q), "steps": self._steps, "updates": self._updates,
                "epsilon": self._epsilon}
