"""Tabular Q-learning over percept identities (docs/reconstruction.md#baselines)."""
from __future__ import annotations

import numpy as np
import pytest

from lead1.agents.base import EpochStart
from lead1.agents.qlearning import QLearningAgent, QLearningParams
from lead1.errors import InputError
from lead1.runs.trial import run_trial
from lead1.runs.results import summarize
from lead1.envs.tasks import load_task

A, B, C = ("a",), ("b",), ("c",)          # abstract percepts of a test double


def start(epoch=0, goal=None):
    return EpochStart(goal, "reinforcement", (1, 1), epoch)


def agent(seed=0, **params):
    return QLearningAgent(None, np.random.default_rng(seed), **params)


def test_defaults_are_the_specs():
    p = QLearningParams()
    assert (p.learning_rate, p.discount, p.epsilon) == (1.0, 0.95, 0.1)
    assert p.epsilon_decay == 1.0


def test_update_backs_up_reward_and_discounted_value():
    """A -x-> B -y-> C (goal): Q(B, y) = 1, then Q(A, x) = 0.95 * 1 next epoch."""
    q = agent(epsilon=0.0)
    for epoch in range(2):
        q.begin_epoch(A, start(epoch))
        x = q.act(A, 0.0)
        y = q.act(B, 0.0)
        q.end_epoch(C, 1.0, reached=True)
    ix, iy = ("up", "down", "left", "right").index(x), ("up", "down", "left", "right").index(y)
    assert q.q_values(B)[iy] == 1.0
    assert q.q_values(A)[ix] == pytest.approx(0.95)
    # the greedy agent now repeats the route it learned
    q.begin_epoch(A, start(2))
    assert q.act(A, 0.0) == x
    assert q.act(B, 0.0) == y


def test_truncated_epoch_bootstraps_from_last_state():
    q = agent(epsilon=0.0, learning_rate=0.5)
    q.begin_epoch(B, start())
    y = q.act(B, 0.0)
    q.end_epoch(C, 1.0, reached=True)               # Q(B, y) = 0.5
    q.begin_epoch(A, start(1))
    x = q.act(A, 0.0)
    q.end_epoch(B, 0.0, reached=False)              # cut by the step cap: not terminal
    i = ("up", "down", "left", "right").index(x)
    assert q.q_values(A)[i] == pytest.approx(0.5 * 0.95 * 0.5)


def test_ties_are_broken_at_random_from_the_seed():
    def first_actions(seed):
        q = agent(seed, epsilon=0.0)
        out = []
        for i in range(30):
            q.begin_epoch((str(i),), start(i))
            out.append(q.act((str(i),), 0.0))
            q.end_epoch(("x",), 0.0, reached=False)
        return out

    assert first_actions(1) == first_actions(1)
    assert first_actions(1) != first_actions(2)
    assert len(set(first_actions(1))) == 4          # not always the first action


def test_goal_percept_is_ignored():
    """Q-learning feels the goal only on arrival: telling it the goal changes nothing."""
    def actions(goal):
        q = agent(3)
        out = []
        for e in range(5):
            q.begin_epoch(A, start(e, goal))
            out.append(q.act(A, 0.0))
            out.append(q.act(B, 0.0))
            q.end_epoch(C, 0.0, reached=False)
        return out

    assert actions(None) == actions(C)


def test_epsilon_decays_per_epoch_to_its_floor():
    q = agent(epsilon=0.5, epsilon_decay=0.5, epsilon_min=0.1)
    seen = []
    for e in range(4):
        q.begin_epoch(A, start(e))
        seen.append(q.stats()["epsilon"])
    assert seen == [0.5, 0.25, 0.125, 0.1]


@pytest.mark.parametrize("params,name", [
    ({"learning_rate": 0.0}, "learning_rate"),
    ({"learning_rate": 1.5}, "learning_rate"),
    ({"discount": -0.1}, "discount"),
    ({"epsilon": 2}, "epsilon"),
    ({"epsilon": "lots"}, "epsilon"),
    ({"epsilon": True}, "epsilon"),
    ({"epsilon_decay": 0}, "epsilon_decay"),
    ({"epsilon_min": 1.1}, "epsilon_min"),
    ({"alpha": 0.5}, "alpha"),
])
def test_bad_parameters_name_the_parameter(params, name):
    with pytest.raises(InputError, match=f"qlearning: .*'{name}'"):
        agent(**params)


def test_parameters_from_strings():
    q = agent(epsilon="0.2", learning_rate="1")
    assert q.params.epsilon == 0.2 and q.params.learning_rate == 1.0


def test_table_persists_across_epochs():
    task = load_task(1)
    q = QLearningAgent(task, np.random.default_rng(0))
    run_trial(task, "qlearning", trial=0, seed=0, epochs=5, agent=q)
    n = q.stats()["states"]
    run_trial(task, "qlearning", trial=0, seed=1, epochs=5, agent=q)
    assert n > 0 and q.stats()["states"] >= n
    assert any(any(v > 0 for v in q.q_values(p)) for p in list(q._ids))


def test_converges_on_task1():
    task = load_task(1)
    rows = []
    for k in range(2):
        rows += run_trial(task, "qlearning", trial=k, seed=k)
    (s,) = summarize(rows).values()
    assert s.solved, s                            # pooled last 50 <= 1.5 x optimal


def test_fails_on_a_variable_world():
    """A new layout every epoch: percept identities never repeat, nothing transfers."""
    task = load_task(9)
    rows = run_trial(task, "qlearning", trial=0, seed=0, epochs=120)
    (s,) = summarize(rows).values()
    assert s.ratio > 2.0, s
