"""Adaptive dynamic programming over percept identities (the paper's model-based baseline).

Like Q-learning, the whole percept is one state identity; unlike it, the agent learns a
model and plans on it (Russell & Norvig's ADP agent with an exploration function):

- transition model: counts ``N(s, a, s')`` of every observed transition, so
  ``P(s' | s, a) = N(s, a, s') / N(s, a)`` (the worlds are deterministic, but a percept
  need not identify the position, so outcomes are kept as counts);
- reward model: the reward last observed on arriving in each state (1 iff a goal state).
  Where the epoch's goal is one state (``EpochStart.goal_percept`` is not None, tasks
  1-5 and 8), the agent knows that identity's reward of 1 from the epoch's start
  (docs/reconstruction.md#baselines): for planning the reward is then 1 at that identity
  and 0 everywhere else (the goal is one state, so the rewards remembered from earlier epochs' goals do not apply).
  Where the goal is a predicate (tasks 6, 7, 9, 10) rewards are known only for the
  states visited. Nothing else of the goal is used: no goal injection.
- utilities, with the optimistic exploration function (R+ = 1, N_e = 1 by default)::

      U(s) = R(s)                                        s a goal (terminal)
      U(s) = R(s) + gamma * max_a Q(s, a)                otherwise
      Q(s, a) = R+                                       if N(s, a) < N_e (untried)
      Q(s, a) = sum_s' P(s' | s, a) U(s')                otherwise

  so an untried action is valued as if it reached a reward-1 state.

When utilities are computed (the part that must stay fast with 10^5 identities):

- at the start of every epoch the utilities are cleared and recomputed from the model
  (paper, section 4), but only over the states reachable in the model from the start
  state: no other state's value can influence this epoch's choices. Value iteration from
  zero (Gauss-Seidel sweeps, reverse breadth-first order), until no value moves by more
  than ``theta`` or ``max_sweeps`` sweeps. On a fixed world that set is the explored part
  of the world (tens of states); on a variable world the start percept is new, so the
  set is one state, whatever the size of the table.
- during the epoch, every observed transition updates the model and then the utilities
  incrementally by prioritised sweeping (Moore & Atkeson 1993): the source state is
  backed up, and any value that moves by more than ``theta`` queues its predecessors
  (priority: the size of the move), at most ``max_backups`` backups per step. A state
  reached for the first time this epoch gets its value first, by the same value
  iteration over the not-yet-valued states reachable from it. If the queue does not
  settle within ``max_backups``, the utilities are recomputed from zero over the states
  reachable from the current one (counted as ``fallbacks`` in :meth:`stats`). So the
  agent re-plans as the model changes, and each step costs a few backups when nothing
  changes (on a variable world: one new state, one backup).

Actions: with probability epsilon a uniformly random action, else the action of
greatest Q, ties broken at random from the agent's seeded generator.
"""
from __future__ import annotations

import heapq
from collections import deque
from dataclasses import dataclass

import numpy as np

from lead1.agents.base import Agent, EpochStart, Percept
from lead1.agents.params import make_params, param
from lead1.agents.qlearning import _same_actions, epsilon_at
from lead1.model.vocabulary import PAPER_ACTIONS

_TIE = 1e-12


@dataclass(frozen=True)
class ADPParams:
    """Hyperparameters of :class:`ADPAgent` (defaults: ``docs/reconstruction.md#baselines``).

    discount: gamma in (0, 1).
    epsilon: probability in [0, 1] of a uniformly random action, at the first epoch.
    epsilon_decay: in (0, 1]; epoch e (0-based) explores with
        ``max(epsilon_min, epsilon * epsilon_decay ** e)``; 1.0 (default): no decay.
    epsilon_min: floor in [0, 1] of the decayed exploration rate.
    r_plus: R+, the optimistic value (>= 0) of an action tried fewer than ``n_e`` times;
        0 turns optimism off (the agent then keeps the first route it finds).
    n_e: N_e, how many times (>= 1) an action must be tried before its model is trusted.
    theta: a utility change (> 0) below which a value counts as settled.
    max_sweeps: cap (>= 1) on the value-iteration sweeps of one recompute.
    max_backups: cap (>= 1) on the prioritised-sweeping backups after one transition,
        beyond which the reachable utilities are recomputed from zero.
    """

    discount: float = param(0.95, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    epsilon: float = param(0.1, lo=0.0, hi=1.0)
    epsilon_decay: float = param(1.0, lo=0.0, hi=1.0, lo_open=True)
    epsilon_min: float = param(0.0, lo=0.0, hi=1.0)
    r_plus: float = param(1.0, lo=0.0)
    n_e: int = param(1, lo=1)
    theta: float = param(1e-9, lo=0.0, lo_open=True)
    max_sweeps: int = param(1000, lo=1)
    max_backups: int = param(5000, lo=1)


class ADPAgent(Agent):
    """Model-based ADP with optimistic exploration over percept identities.

    ``ADPAgent(task, rng, **params)``: ``task`` is only used for its name, ``rng`` is the
    numpy Generator all its randomness comes from, ``params`` are the fields of
    :class:`ADPParams`. The model persists across the epochs and worlds of a run; the
    utilities are cleared at the start of every epoch.
    """

    name = "adp"
    Params = ADPParams

    def __init__(self, task, rng: np.random.Generator, **params):
        self.params = make_params(ADPParams, params, self.name)
        self.task = task
        self.rng = rng
        p = self.params
        self._gamma = p.discount
        self._r_plus = p.r_plus
        self._n_e = p.n_e
        self._theta = p.theta
        self.actions: tuple[str, ...] = PAPER_ACTIONS  # the env's, from each EpochStart
        self._backup = self._backup_four            # the backup for len(self.actions)
        # the model, over state ids
        self._ids: dict[Percept, int] = {}
        self._out: list[list[dict[int, int] | None]] = []   # s -> per action {s': count}
        self._tried: list[list[int]] = []                    # s -> per action N(s, a)
        self._pred: list[set[int]] = []                      # s' -> {s: s -a-> s' seen}
        self._reward: list[float] = []                       # s -> last observed reward
        # this epoch
        self._u: dict[int, float] = {}
        self._goal: int | None = None                        # single-state goal id
        self._prev: tuple[int, int] | None = None
        self._epsilon = p.epsilon
        self._counts = {"steps": 0, "backups": 0, "sweeps": 0, "recomputes": 0,
                        "fallbacks": 0}

    # -- the model --------------------------------------------------------------------
    def _state(self, percept: Percept) -> int:
        sid = self._ids.get(percept)
        if sid is None:
            sid = len(self._out)
            self._ids[percept] = sid
            n = len(self.actions)
            self._out.append([None] * n)
            self._tried.append([0] * n)
            self._pred.append(set())
            self._reward.append(0.0)
        return sid

    def _r(self, s: int) -> float:
        """The reward model used for planning in this epoch."""
        if self._goal is not None:
            return 1.0 if s == self._goal else 0.0
        return self._reward[s]

    def _record(self, s: int, a: int, s2: int) -> None:
        out = self._out[s]
        d = out[a]
        if d is None:
            out[a] = {s2: 1}
        else:
            d[s2] = d.get(s2, 0) + 1
        self._tried[s][a] += 1
        self._pred[s2].add(s)

    # -- utilities --------------------------------------------------------------------
    def _q(self, s: int, a: int) -> float:
        n = self._tried[s][a]
        if n < self._n_e:
            return self._r_plus
        d = self._out[s][a]
        u = self._u
        if len(d) == 1:
            (s2,) = d
            return u.get(s2, 0.0)
        return sum(c * u.get(s2, 0.0) for s2, c in d.items()) / n

    # A Bellman backup of state s. ADP's inner loop: for the paper's four moves it is
    # unrolled, and which of the two runs is chosen once per epoch (begin_epoch binds
    # self._backup), not tested at every call (with the test in the loop ADP on task 8
    # ran 4-10% slower than before the envs became Gymnasium's)
    def _backup_four(self, s: int) -> float:
        r = self._r(s)
        if r > 0.0:                                   # a goal state is terminal
            return r
        q = self._q
        return r + self._gamma * max(q(s, 0), q(s, 1), q(s, 2), q(s, 3))

    def _backup_any(self, s: int) -> float:
        r = self._r(s)
        if r > 0.0:
            return r
        q = self._q
        return r + self._gamma * max([q(s, a) for a in range(len(self.actions))])

    def _closure(self, s0: int, skip_valued: bool) -> list[int]:
        """States reachable in the model from ``s0`` (breadth-first order)."""
        u = self._u
        seen = {s0}
        order = [s0]
        queue = deque(order)
        out = self._out
        while queue:
            s = queue.popleft()
            if self._r(s) > 0.0:                      # nothing beyond a goal matters
                continue
            for d in out[s]:
                if d:
                    for s2 in d:
                        if s2 not in seen and not (skip_valued and s2 in u):
                            seen.add(s2)
                            order.append(s2)
                            queue.append(s2)
        return order

    def _value_iteration(self, states: list[int]) -> None:
        """Utilities of ``states`` from zero, the others held fixed."""
        u = self._u
        for s in states:
            u[s] = 0.0
        order = states[::-1]
        backup = self._backup
        theta = self._theta
        self._counts["recomputes"] += 1
        for _ in range(self.params.max_sweeps):
            self._counts["sweeps"] += 1
            delta = 0.0
            for s in order:
                v = backup(s)
                dv = abs(v - u[s])
                if dv > delta:
                    delta = dv
                u[s] = v
            self._counts["backups"] += len(order)
            if delta <= theta:
                break

    def _ensure_valued(self, s: int) -> None:
        if s not in self._u:
            self._value_iteration(self._closure(s, skip_valued=True))

    def _sweep(self, sources: list[int], current: int) -> None:
        """Prioritised sweeping from ``sources`` after a model change."""
        u = self._u
        theta = self._theta
        pred = self._pred
        heap = [(-np.inf, s) for s in sources]
        budget = self.params.max_backups
        backups = 0
        while heap:
            if backups >= budget:
                self._counts["backups"] += backups
                self._counts["fallbacks"] += 1
                self._u = {}
                self._value_iteration(self._closure(current, skip_valued=False))
                return
            _, s = heapq.heappop(heap)
            v = self._backup(s)
            backups += 1
            dv = abs(v - u[s])
            if dv > theta:
                u[s] = v
                for p in pred[s]:
                    if p in u:
                        heapq.heappush(heap, (-dv, p))
        self._counts["backups"] += backups

    def utility(self, percept: Percept) -> float | None:
        """This epoch's utility of ``percept``, None if it has none (not valued)."""
        sid = self._ids.get(tuple(percept))
        return None if sid is None else self._u.get(sid)

    def reference_utilities(self, percept: Percept) -> dict[Percept, float]:
        """Utilities recomputed from zero over the states reachable from ``percept``, as
        at an epoch's start, leaving the agent's own utilities and counters untouched
        (a check on the incremental updates)."""
        sid = self._ids.get(tuple(percept))
        if sid is None:
            return {}
        saved_u, saved_counts = self._u, dict(self._counts)
        try:
            self._u = {}
            self._value_iteration(self._closure(sid, skip_valued=False))
            by_id = self._u
        finally:
            self._u, self._counts = saved_u, saved_counts
        names = {i: p for p, i in self._ids.items() if i in by_id}
        return {names[i]: v for i, v in by_id.items()}

    def q_values(self, percept: Percept) -> list[float] | None:
        """This epoch's Q of ``percept``'s actions (the env's order), None if not valued."""
        sid = self._ids.get(tuple(percept))
        if sid is None or sid not in self._u:
            return None
        return [self._q(sid, a) for a in range(len(self.actions))]

    # -- the Agent interface ----------------------------------------------------------
    def begin_epoch(self, percept: Percept, start: EpochStart) -> None:
        p = self.params
        self.actions = _same_actions(self, start)
        self._backup = self._backup_four if len(self.actions) == 4 else self._backup_any
        self._epsilon = epsilon_at(p.epsilon, p.epsilon_decay, p.epsilon_min, start.epoch)
        self._prev = None
        self._goal = None if start.goal_percept is None else self._state(
            tuple(start.goal_percept))
        s = self._state(percept)
        self._reward[s] = 0.0                          # a start is never a goal state
        self._u = {}                                   # cleared, then recomputed
        self._value_iteration(self._closure(s, skip_valued=False))

    def _observe(self, percept: Percept, reward: float) -> int:
        s2 = self._state(percept)
        changed = self._reward[s2] != reward
        self._reward[s2] = float(reward)
        if self._prev is not None:
            s, a = self._prev
            self._record(s, a, s2)
            if s2 not in self._u:
                self._ensure_valued(s2)
                sources = [s]
            elif changed and self._goal is None:
                sources = [s2, s]
            else:
                sources = [s]
            self._sweep(sources, s2)
        elif s2 not in self._u:
            self._ensure_valued(s2)
        return s2

    def act(self, percept: Percept, reward: float) -> str:
        s = self._observe(percept, reward)
        rng = self.rng
        n = len(self.actions)
        if self._epsilon > 0.0 and rng.random() < self._epsilon:
            a = int(rng.integers(n))
        else:
            q = [self._q(s, b) for b in range(n)]
            best = max(q) - _TIE
            ties = [b for b in range(n) if q[b] >= best]
            a = ties[0] if len(ties) == 1 else ties[int(rng.integers(len(ties)))]
        self._prev = (s, a)
        self._counts["steps"] += 1
        return self.actions[a]

    def end_epoch(self, percept: Percept, reward: float, reached: bool) -> None:
        # learn the last transition and reward; the utilities are recomputed next epoch
        s2 = self._state(percept)
        self._reward[s2] = float(reward)
        if self._prev is not None:
            s, a = self._prev
            self._record(s, a, s2)
        self._prev = None

    def stats(self) -> dict:
        return {"states": len(self._out),
                "transitions": sum(len(d) for row in self._out for d in row if d),
                **self._counts}
