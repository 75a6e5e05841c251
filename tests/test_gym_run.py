"""``lead1 run --env ID``: a registered Gymnasium id run through its adapter, the same rows
as the task run directly; agents take their actions from the env; bad ids one line."""
from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from lead1.agents.base import EpochStart
from lead1.cli import main
from lead1.runs.trial import run_trial
from lead1.runs.results import read_results, summarize, write_results
from lead1.envs.tasks import load_task


def _rows(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_env_task02_gives_the_rows_of_task_2(prolog, tmp_path):
    """`lead1 run --env lead1/Task02-v0 --agent lead1` and `lead1 run 2`: the same rows
    (the whole 200 epochs), apart from the env field."""
    a, b = tmp_path / "env.jsonl", tmp_path / "task.jsonl"
    runner = CliRunner()
    res = runner.invoke(main, ["run", "--env", "lead1/Task02-v0", "--agent", "lead1",
                               "--out", str(a)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(main, ["run", "2", "--agent", "lead1", "--out", str(b)])
    assert res.exit_code == 0, res.output
    ra, rb = _rows(a), _rows(b)
    assert len(ra) == 200
    assert all(r.pop("env") == "lead1/Task02-v0" for r in ra)
    assert ra == rb
    assert all("env" not in r for r in rb)
    assert read_results(a)[0]["env"] == "lead1/Task02-v0"


@pytest.mark.parametrize("agent", ["adp", "qlearning"])
def test_env_id_and_task_give_the_same_baseline_rows(agent):
    task = load_task(4)
    direct = run_trial(task, agent, trial=0, seed=3, epochs=30)
    via = run_trial(None, agent, trial=0, seed=3, epochs=30, env_id="lead1/Task04-v0")
    assert [{k: v for k, v in r.items() if k != "env"} for r in via] == direct


def test_agents_answer_with_the_env_actions():
    """An env whose actions are other names (here the paper's four, renamed) is driven in
    its own names: every agent's choices come from EpochStart.actions."""
    from lead1.runs.trial import make_agent

    names = ("north", "south", "west", "east")
    task = load_task(4)
    for agent_name in ("adp", "qlearning"):
        agent = make_agent(agent_name, task, 0)
        agent.begin_epoch(("ground",) * 25, EpochStart(None, "reinforcement", (5, 5), 0,
                                                        names))
        seen = {agent.act(("ground",) * 25, 0.0) for _ in range(60)}
        assert seen <= set(names) and len(seen) > 1
        with pytest.raises(Exception, match="differ"):
            agent.begin_epoch(("ground",) * 25, EpochStart(None, "reinforcement", (5, 5), 1))


def test_lead1_agent_answers_with_the_env_actions(prolog):
    from lead1.agents.lead1 import Lead1Agent
    import numpy as np

    names = ("north", "south", "west", "east")
    agent = Lead1Agent(load_task(4), np.random.default_rng(0))
    try:
        agent.begin_epoch(("ground",) * 25, EpochStart(None, "reinforcement", (5, 5), 0,
                                                        names))
        seen = {agent.act(("ground",) * 25, 0.0) for _ in range(20)}
        assert seen <= set(names) and len(seen) > 1     # no goal yet: random actions
    finally:
        agent.close()


def test_summary_without_optimal_lengths(tmp_path):
    rows = [{"task": "x", "agent": "adp", "trial": 0, "seed": 0, "epoch": e, "actions": 4,
             "optimal": None, "reached": e % 2 == 0, "env": "other/Grid-v0"}
            for e in range(10)]
    (s,) = summarize(rows).values()
    assert s.ratio is None and s.success == 0.5 and s.actions_pooled == 4
    write_results(tmp_path / "r.jsonl", rows)
    assert read_results(tmp_path / "r.jsonl") == rows


@pytest.mark.parametrize("args, message", [
    (["run", "--env", "lead1/Task99-v0"], "--env lead1/Task99-v0: Environment `Task99` "
                                          "doesn't exist"),
    (["run", "--env", "nowhere/X-v0"], "--env nowhere/X-v0: Namespace nowhere not found"),
    (["run", "--env", "CartPole-v1", "--epochs", "2"], "--env CartPole-v1: no adapter"),
    (["run", "2", "--env", "lead1/Task02-v0"], "run: give a TASK or --env ID"),
    (["run"], "run: give a TASK or --env ID"),
])
def test_bad_env_is_one_line(args, message):
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 1
    assert res.output.startswith("lead1: error: " + message)
    assert res.output.count("\n") == 1 and "Traceback" not in res.output
