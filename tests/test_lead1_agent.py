"""The LEAD1 agent end to end: behaviour control, planning with learned trees, transfer."""
from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from lead1.agents.lead1 import Lead1Agent, Lead1Config
from lead1.errors import InputError
from lead1.envs.tasks import load_task
from lead1.envs.walks import random_walks
from lead1.envs.world import ACTIONS


def solved(rows, last=50):
    tail = rows[-last:]
    return sum(r["actions"] for r in tail) <= 1.5 * sum(r["optimal"] for r in tail)


def test_optimal_on_task1(prolog):
    from lead1.runs.trial import run_trial

    task = load_task(1)
    rows = run_trial(task, "lead1", trial=0, seed=11)
    assert len(rows) == task.epochs
    assert solved(rows)
    tail = rows[-50:]
    # p_rnd = 0.05 allows the odd detour; most late epochs take the shortest path
    assert sum(r["actions"] == r["optimal"] for r in tail) >= 40


def test_zero_shot_transfer_to_fresh_variable_worlds(prolog, tmp_path):
    """A model learned from random walks in a few fixed worlds solves new worlds at once."""
    from lead1.runs.trial import run_trial
    from lead1.model.world_model import WorldModel

    model = WorldModel("transfer_src", (5, 5), search="shallowest")
    for p, a, n in random_walks(np.random.default_rng(3), (5, 5), 1600, 4):
        model.add(p, a, n)
    model.learn()
    path = tmp_path / "walks.pl"
    model.save(path)
    model.clear()

    task = load_task(8)
    agent = Lead1Agent(task, np.random.default_rng(0), model_in=path, search="shallowest")
    rows = run_trial(task, "lead1", trial=0, seed=5, epochs=20, agent=agent)
    actions = sum(r["actions"] for r in rows)
    optimal = sum(r["optimal"] for r in rows)
    assert all(r["reached"] for r in rows)
    assert actions <= 1.2 * optimal, (actions, optimal)
    agent.close()


def test_trace_shows_predictions_and_rebuilds(prolog, tmp_path):
    from lead1.runs.trial import run_trial

    task = load_task(1)
    trace = tmp_path / "trace.jsonl"
    with open(trace, "w") as fh:
        agent = Lead1Agent(task, np.random.default_rng(0), trace=fh)
        run_trial(task, "lead1", trial=0, seed=1, epochs=5, agent=agent)
    lines = [json.loads(s) for s in trace.read_text().splitlines()]
    assert lines, "no trace written"
    first = lines[0]
    for key in ("epoch", "step", "action", "plan_left", "predicted", "actual", "rebuilt_trees"):
        assert key in first
    # the first step's prediction comes from an empty model: every cell is unknown
    assert all(v == "unknown" or v is None for v in first["predicted"])
    assert first["rebuilt_trees"], "a surprise must rebuild trees"
    assert any(not ln["mispredicted_cells"] for ln in lines), "the model never predicted right"
    planned = [ln for ln in lines if ln["new_plan"]]
    assert planned, "the agent never planned"
    # a step that made a plan takes its first action (unless it explored at random)
    assert all(ln["action"] == ln["new_plan"][0] for ln in planned if not ln["random"])
    # where the time went: the plan made at a step, the update that stored it
    assert all(ln["plan_seconds"] >= 0 for ln in planned)
    # a plan found is the last search of its step, and says so
    assert all(ln["searches"][-1]["status"] == "found" and ln["searches"][-1]["nodes"] >= 0
               for ln in planned)
    assert all(ln["plan_seconds"] is None for ln in lines if ln["new_plan"] is None)
    assert all(ln["update_seconds"] >= 0 for ln in lines)
    # nodes are spent where trees were searched again, none where nothing changed
    assert all(ln["update_nodes"] == 0 for ln in lines if not ln["rebuilt_trees"])
    assert any(ln["update_nodes"] > 0 for ln in lines if ln["rebuilt_trees"])


@pytest.mark.parametrize("params,field", [
    ({"p_rnd": 1.5}, "p_rnd"), ({"max_depth": -1}, "max_depth"),
    ({"search": "widest"}, "search"), ({"plan_depth": 0}, "plan_depth"),
    ({"node_cap": -1}, "node_cap"), ({"node_budget": -3}, "node_budget"),
    ({"time_limit": -1}, "time_limit"), ({"colour": "red"}, "colour"),
    ({"p_rnd": "lots"}, "p_rnd"),
])
def test_every_parameter_is_validated(params, field):
    with pytest.raises(InputError, match=f"'{field}'"):
        Lead1Config.from_params(params)


def test_config_from_strings():
    c = Lead1Config.from_params({"p_rnd": "0.1", "max_depth": "2", "search": "shallowest"})
    assert (c.p_rnd, c.max_depth, c.search) == (0.1, 2, "shallowest")


def test_cli_run_lead1_with_model_out_and_in(prolog, tmp_path):
    from lead1.cli import main

    runner = CliRunner()
    out1, m = tmp_path / "r1.jsonl", tmp_path / "m.pl"
    res = runner.invoke(main, ["run", "2", "--agent", "lead1", "--epochs", "15", "--seed", "4",
                               "--search", "shallowest", "--out", str(out1),
                               "--model-out", str(m)])
    assert res.exit_code == 0, res.output
    assert m.read_text().count("next(") > 25
    experience = (tmp_path / "m.experience.jsonl").read_text().splitlines()
    assert len(experience) > 15 and json.loads(experience[0])["shape"] == [5, 5]
    out2 = tmp_path / "r2.jsonl"
    res = runner.invoke(main, ["run", "4", "--agent", "lead1", "--epochs", "5", "--seed", "4",
                               "--search", "shallowest", "--out", str(out2),
                               "--model-in", str(m)])
    assert res.exit_code == 0, res.output
    rows = [json.loads(s) for s in out2.read_text().splitlines()]
    assert len(rows) == 5 and {r["agent"] for r in rows} == {"lead1"}
    assert all(r["seed"] == 4 for r in rows)
    res = runner.invoke(main, ["run", "3", "--agent", "lead1", "--epochs", "2",
                               "--model-in", str(m)])
    assert res.exit_code == 1
    assert "a model of 5x5 percepts, but this task's view is 7x7" in res.output
    res = runner.invoke(main, ["run", "3", "--agent", "adp", "--search", "paper"])
    assert res.exit_code == 1 and "only for --agent lead1" in res.output


def test_model_in_carries_trees_and_experience(prolog, tmp_path):
    """A model saved by one agent and loaded by another predicts the same and keeps its
    experience, so later rebuilds refine the same trees instead of starting over."""
    from lead1.runs.trial import run_trial

    task = load_task(2)
    a = Lead1Agent(task, np.random.default_rng(0), search="shallowest")
    run_trial(task, "lead1", trial=0, seed=2, epochs=8, agent=a)
    path = tmp_path / "m.pl"
    a.save(path)
    b = Lead1Agent(task, np.random.default_rng(0), model_in=path, search="shallowest")
    from lead1.agents.base import EpochStart
    from lead1.envs.grid_env import GridEnv

    env = GridEnv(task, 9)
    _, info = env.reset()
    p = env.percept()
    b.begin_epoch(p, EpochStart(info["goal_percept"], "injection", env.view_shape, 0))
    assert b.model.experience() == a.model.experience()
    for act in ACTIONS:
        assert b.model.predict(p, act) == a.model.predict(p, act)
    a.close()
    b.close()


def test_learned_model_file_brings_its_experience_to_an_agent(prolog, tmp_path):
    """`lead1 learn` writes the experience beside the model; --model-in loads both."""
    from lead1.cli import main
    from lead1.model.transitions import Transition, write_transitions

    triples = random_walks(np.random.default_rng(5), (5, 5), 300, 2)
    walks = tmp_path / "walks.jsonl"
    write_transitions(walks, (Transition((5, 5), p, a, n) for p, a, n in triples))
    m = tmp_path / "w.pl"
    res = CliRunner().invoke(main, ["learn", str(walks), "--out", str(m), "--search",
                                    "shallowest"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "w.experience.jsonl").is_file()
    agent = Lead1Agent(load_task(8), np.random.default_rng(0), model_in=m, search="shallowest")
    agent._ensure_model((5, 5))
    assert set(agent.model.experience()) == set(triples)
    agent.close()


@pytest.mark.parametrize("args", [["--param", "p_rnd=2"], ["--agent", "adp", "--param",
                                                          "epsilon=5"]])
def test_bad_parameter_is_one_line_and_exit_1(tmp_path, args):
    import subprocess
    import sys

    out = tmp_path / "r.jsonl"
    proc = subprocess.run([sys.executable, "-m", "lead1.cli", "run", "1", "--out", str(out),
                           *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("lead1: error: ")
    assert proc.stdout == "" and not out.exists()


def test_node_cap_auto_and_the_heuristic_are_parameters():
    from lead1.agents.lead1 import NODE_CAP_AUTO

    c = Lead1Config.from_params({"node_cap": "auto", "plan_heuristic": "distance"})
    assert (c.node_cap, c.plan_heuristic) == (NODE_CAP_AUTO, "distance")
    assert Lead1Config.from_params({"node_cap": "300"}).node_cap == 300
    with pytest.raises(InputError, match="'plan_heuristic'"):
        Lead1Config.from_params({"plan_heuristic": "astar"})
