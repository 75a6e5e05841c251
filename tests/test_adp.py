"""ADP over percept identities (docs/reconstruction.md#baselines): model, optimism, per-epoch recompute."""
from __future__ import annotations

import numpy as np
import pytest

from lead1.agents.adp import ADPAgent, ADPParams
from lead1.agents.base import EpochStart
from lead1.errors import InputError
from lead1.runs.trial import run_trial
from lead1.runs.results import summarize
from lead1.envs.tasks import load_task
from lead1.envs.world import ACTIONS

A, B, C, D = ("a",), ("b",), ("c",), ("d",)      # abstract percepts of a test double


def start(epoch=0, goal=None):
    return EpochStart(goal, "reinforcement", (1, 1), epoch)


def agent(seed=0, **params):
    return ADPAgent(None, np.random.default_rng(seed), **params)


def test_defaults_are_the_specs():
    p = ADPParams()
    assert (p.discount, p.epsilon, p.r_plus, p.n_e) == (0.95, 0.1, 1.0, 1)


def test_untried_actions_are_valued_as_reaching_a_reward_one_state():
    d = agent(epsilon=0.0)
    d.begin_epoch(A, start())
    assert d.q_values(A) == [1.0] * 4                # R+ = 1 for every untried action
    assert d.utility(A) == pytest.approx(0.95)
    x = d.act(A, 0.0)
    d.act(B, 0.0)                                    # learned: A -x-> B, B brand new
    q = d.q_values(A)
    assert q[ACTIONS.index(x)] == pytest.approx(0.95)   # U(B) = gamma * R+
    assert max(q) == 1.0                             # the other actions are still untried


def test_plans_to_an_injected_single_state_goal_with_learned_transitions():
    """A -x-> B -y-> C seen once without reward; told C is the goal, ADP goes there."""
    d = agent(epsilon=0.0, r_plus=0.0)               # no optimism: only the goal attracts
    d.begin_epoch(A, start(0))
    x = d.act(A, 0.0)
    y = d.act(B, 0.0)
    d.end_epoch(C, 0.0, reached=False)
    d.begin_epoch(A, start(1, goal=C))
    assert d.utility(C) == 1.0
    assert d.utility(A) == pytest.approx(0.95 ** 2)
    assert d.act(A, 0.0) == x
    assert d.act(B, 0.0) == y


def test_predicate_goals_are_learned_only_from_visited_states():
    d = agent(epsilon=0.0, r_plus=0.0)
    d.begin_epoch(A, start(0))
    x = d.act(A, 0.0)
    d.end_epoch(B, 1.0, reached=True)                # B rewarded on arrival
    d.begin_epoch(A, start(1))                       # predicate goal: goal_percept None
    assert d.utility(B) == 1.0
    assert d.utility(A) == pytest.approx(0.95)
    assert d.act(A, 0.0) == x


def test_utilities_are_recomputed_at_every_epoch_when_the_goal_moves():
    """Task 5: one fixed world, a new goal every epoch; the same start, two goals."""
    task = load_task(5)
    d = ADPAgent(task, np.random.default_rng(0))
    run_trial(task, "adp", trial=0, seed=0, epochs=60, agent=d)
    from lead1.envs.grid_env import GridEnv

    env = GridEnv(task, 0)
    env.reset()
    world = env.world
    cells = world.passable_cells()
    s, g1, g2 = cells[0], cells[len(cells) // 2], cells[-1]
    p, p1, p2 = world.percept(s), world.percept(g1), world.percept(g2)
    shape = world.view_shape
    before = d.stats()["recomputes"]
    d.begin_epoch(p, EpochStart(p1, "injection", shape, 60))
    u1 = {q: d.utility(q) for q in (p, p1, p2)}
    d.begin_epoch(p, EpochStart(p2, "injection", shape, 61))
    u2 = {q: d.utility(q) for q in (p, p1, p2)}
    assert d.stats()["recomputes"] >= before + 2
    assert u1[p1] == 1.0 and u2[p2] == 1.0
    assert u1[p2] < 1.0 and u2[p1] < 1.0             # last epoch's goal is just a state
    d_g1, d_g2 = world.shortest_path_length(s, {g1}), world.shortest_path_length(s, {g2})
    assert u1[p] == pytest.approx(0.95 ** d_g1)      # recomputed: gamma^distance
    assert u2[p] == pytest.approx(0.95 ** d_g2)


def check_incremental_matches_recompute(task_number, epochs, **params):
    """At every third step (when the agent has just acted) the incrementally maintained
    utilities equal a recompute from zero over the states reachable from its state."""
    task = load_task(task_number)
    d = ADPAgent(task, np.random.default_rng(1), **params)
    checked = 0

    def on_step(ev):
        nonlocal checked
        if ev["step"] % 3:
            return
        ref = d.reference_utilities(ev["percept"])
        assert ref
        for percept, v in ref.items():
            assert d.utility(percept) == pytest.approx(v, abs=1e-6)
        checked += 1

    d_rows = run_trial(task, "adp", trial=0, seed=2, epochs=epochs, agent=d, on_step=on_step)
    assert checked > 20 and len(d_rows) == epochs
    return d


def test_incremental_updates_match_a_full_recompute_on_a_fixed_world():
    check_incremental_matches_recompute(7, 40)


def test_incremental_updates_match_a_full_recompute_on_a_variable_world():
    check_incremental_matches_recompute(9, 30)


def test_a_sweep_over_budget_falls_back_to_a_full_recompute():
    d = check_incremental_matches_recompute(7, 20, max_backups=1)
    assert d.stats()["fallbacks"] > 0


def test_per_epoch_work_stays_small_on_a_variable_world():
    """Hundreds of identities, yet each epoch's recompute covers only the new start."""
    task = load_task(8)
    d = ADPAgent(task, np.random.default_rng(0))
    rows = run_trial(task, "adp", trial=0, seed=0, epochs=60, agent=d)
    st = d.stats()
    assert st["states"] > 500
    steps = sum(r["actions"] for r in rows)
    assert st["backups"] < 20 * steps, st           # a few backups a step, not a table sweep
    assert st["fallbacks"] == 0


@pytest.mark.parametrize("params,name", [
    ({"discount": 1.0}, "discount"),
    ({"discount": 0}, "discount"),
    ({"epsilon": -0.1}, "epsilon"),
    ({"epsilon_decay": 1.5}, "epsilon_decay"),
    ({"r_plus": -1}, "r_plus"),
    ({"n_e": 0}, "n_e"),
    ({"n_e": 1.5}, "n_e"),
    ({"theta": 0}, "theta"),
    ({"max_sweeps": 0}, "max_sweeps"),
    ({"max_backups": "many"}, "max_backups"),
    ({"gamma": 0.9}, "gamma"),
])
def test_bad_parameters_name_the_parameter(params, name):
    with pytest.raises(InputError, match=f"adp: .*'{name}'"):
        agent(**params)


def test_same_seed_same_actions():
    task = load_task(4)
    runs = [run_trial(task, "adp", trial=0, seed=3, epochs=30) for _ in range(2)]
    assert runs[0] == runs[1]


@pytest.mark.parametrize("number", [1, 5])
def test_converges_on_fixed_worlds(number):
    """Task 1, and task 5 (a new goal every epoch: the paper's ADP solves it)."""
    task = load_task(number)
    rows = []
    for k in range(2):
        rows += run_trial(task, "adp", trial=k, seed=k)
    (s,) = summarize(rows).values()
    assert s.solved, s


def test_fails_on_a_variable_world():
    task = load_task(8)
    rows = run_trial(task, "adp", trial=0, seed=0, epochs=120)
    (s,) = summarize(rows).values()
    assert s.ratio > 2.0, s
