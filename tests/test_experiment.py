"""The experiment runner and ``lead1 run`` (the results files: test_results.py)."""
from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from lead1.agents.base import Agent
from lead1.cli import main
from lead1.errors import InputError
from lead1.runs.trial import run_trial, run_trials
from lead1.runs.results import FIELDS, read_results, write_results
from lead1.envs.tasks import load_task


class Recorder(Agent):
    """A random agent that checks the protocol of lead1.agents.base and records it."""

    name = "recorder"

    def __init__(self, seed=0):
        self.rng = np.random.default_rng(seed)
        self.calls = []
        self.in_epoch = False

    def begin_epoch(self, percept, start):
        assert not self.in_epoch
        self.in_epoch = True
        self.first = True
        self.calls.append(("begin", percept, start))

    def act(self, percept, reward):
        assert self.in_epoch
        if self.first:
            assert reward == 0.0                    # a start is never a goal state
        self.first = False
        self.calls.append(("act", percept, reward))
        return ("up", "down", "left", "right")[int(self.rng.integers(4))]

    def end_epoch(self, percept, reward, reached):
        assert self.in_epoch
        self.in_epoch = False
        self.calls.append(("end", percept, reward, reached))


def test_rows_follow_the_results_format():
    task = load_task(6)
    rows = run_trial(task, "qlearning", trial=2, seed=7, epochs=15)
    assert [r["epoch"] for r in rows] == list(range(15))          # 0-based
    for r in rows:
        assert tuple(r) == FIELDS
        assert (r["task"], r["agent"], r["trial"], r["seed"]) == ("task06", "qlearning", 2, 7)
        assert 1 <= r["optimal"] <= r["actions"] <= task.step_cap
        assert r["reached"] or r["actions"] == task.step_cap


def test_the_loop_follows_the_agent_protocol():
    task = load_task(4)
    agent = Recorder()
    events = []
    rows = run_trial(task, "recorder", trial=0, seed=1, epochs=6, agent=agent,
                     on_step=events.append)
    begins = [c for c in agent.calls if c[0] == "begin"]
    ends = [c for c in agent.calls if c[0] == "end"]
    acts = [c for c in agent.calls if c[0] == "act"]
    assert len(begins) == len(ends) == 6
    assert len(acts) == len(events) == sum(r["actions"] for r in rows)
    assert [b[2].epoch for b in begins] == list(range(6))
    assert all(b[2].goal_percept is not None and b[2].shape == (5, 5) for b in begins)
    for end, row in zip(ends, rows):
        assert end[3] == row["reached"] and end[2] == (1.0 if row["reached"] else 0.0)
    # each step's event chains into the next act's percept within an epoch
    i = 0
    for c in agent.calls:
        if c[0] == "act":
            assert events[i]["percept"] == c[1]
            if i + 1 < len(events) and events[i + 1]["epoch"] == events[i]["epoch"]:
                assert events[i]["next"] == events[i + 1]["percept"]
            i += 1
    assert {"trial", "epoch", "step", "percept", "action", "next", "reward", "terminated",
            "truncated"} <= set(events[0])


def test_agents_of_one_trial_meet_the_same_epochs():
    task = load_task(8)
    q = run_trial(task, "qlearning", trial=0, seed=4, epochs=20)
    a = run_trial(task, "adp", trial=0, seed=4, epochs=20)
    assert [r["optimal"] for r in q] == [r["optimal"] for r in a]
    other = run_trial(task, "adp", trial=0, seed=5, epochs=20)
    assert [r["optimal"] for r in other] != [r["optimal"] for r in a]


@pytest.mark.parametrize("agent", ["qlearning", "adp"])
def test_same_seed_twice_gives_the_same_file(agent, tmp_path):
    task = load_task(5)
    for name in ("a.jsonl", "b.jsonl"):
        write_results(tmp_path / name, run_trial(task, agent, trial=0, seed=9, epochs=25))
    assert (tmp_path / "a.jsonl").read_bytes() == (tmp_path / "b.jsonl").read_bytes()
    write_results(tmp_path / "c.jsonl", run_trial(task, agent, trial=0, seed=10, epochs=25))
    assert (tmp_path / "a.jsonl").read_bytes() != (tmp_path / "c.jsonl").read_bytes()


@pytest.mark.parametrize("kwargs,match", [
    ({"epochs": 0}, "epochs must be an integer >= 1"),
    ({"seed": -1}, "seed must be an integer >= 0"),
    ({"params": {"epsilon": 3}}, "qlearning: parameter 'epsilon'"),
])
def test_run_trial_validates(kwargs, match):
    args = {"trial": 0, "seed": 0, **kwargs}
    with pytest.raises(InputError, match=match):
        run_trial(load_task(1), "qlearning", **args)


def test_unknown_agent():
    with pytest.raises(InputError, match="unknown agent 'sarsa'"):
        run_trial(load_task(1), "sarsa", trial=0, seed=0)


def test_cli_run_writes_results_and_summary(tmp_path):
    out = tmp_path / "r.jsonl"
    args = ["run", "1", "--agent", "adp", "--trials", "2", "--epochs", "12", "--seed", "3",
            "--out", str(out), "--param", "epsilon=0.05"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    rows = read_results(out)
    assert len(rows) == 24 and {r["seed"] for r in rows} == {3, 4}
    assert {r["trial"] for r in rows} == {0, 1}
    assert "mean optimal" in res.output and "wrote 24 rows" in res.output
    first = out.read_bytes()
    assert CliRunner().invoke(main, args).exit_code == 0
    assert out.read_bytes() == first


@pytest.mark.parametrize("extra,match", [
    (["--agent", "sarsa"], "unknown agent 'sarsa'"),
    (["--agent", "qlearning", "--param", "epsilon=2"], "parameter 'epsilon' must be in"),
    (["--agent", "qlearning", "--param", "epsilon"], "expected key=value"),
    (["--agent", "adp", "--param", "gamma=0.9"], "adp: unknown parameter 'gamma'"),
])
def test_cli_run_errors_are_one_line(tmp_path, extra, match):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "1", "--epochs", "2", "--out", str(out), *extra])
    assert res.exit_code == 1
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lead1: error:") and match in lines[0]
    assert not out.exists()                          # nothing written on bad input


def test_cli_rows_equal_run_trial_rows(tmp_path):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "4", "--agent", "qlearning", "--trials", "2",
                                    "--epochs", "8", "--seed", "5", "--out", str(out)])
    assert res.exit_code == 0, res.output
    task = load_task(4)
    expected = (run_trial(task, "qlearning", trial=0, seed=5, epochs=8)
                + run_trial(task, "qlearning", trial=1, seed=6, epochs=8))
    assert read_results(out) == expected


def test_run_trials_takes_an_agent_factory(tmp_path):
    """One agent per trial, built by the factory and closed after its trial."""
    built, closed = [], []

    class Closing(Recorder):
        def close(self):
            closed.append(self)

    def factory(task, trial, seed):
        built.append((task.name, trial, seed))
        return Closing(seed)

    started = []
    rows = run_trials(load_task(1), "recorder", 2, 3, 10, str(tmp_path / "r.jsonl"),
                      agent_factory=factory, on_start=started.append)
    assert built == [("task01", 0, 10), ("task01", 1, 11)] and len(closed) == 2
    assert read_results(tmp_path / "r.jsonl") == rows and len(rows) == 6
    assert started == [6]


@pytest.mark.parametrize("task,verdict", [(1, "solved"), (2, "failed")])
def test_run_verdict_is_the_reports_on_the_same_rows(tmp_path, task, verdict):
    """`lead1 run`'s summary and table.md judge the same rows alike (ADP, 2 trials of 30
    epochs: task 1 at ratio 1.49, task 2 at 1.56)."""
    from lead1.runs import report

    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", str(task), "--agent", "adp", "--trials", "2",
                                    "--epochs", "30", "--out", str(out)])
    assert res.exit_code == 0, res.output
    (pooled,) = [x.split() for x in res.output.splitlines() if x.split()[:1] == ["all"]]
    table = report.verdict_table(read_results(out))
    (line,) = [x for x in table.splitlines() if x.startswith(f"| {task} | ADP |")]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[5] == pooled[3]                                   # the same ratio
    assert cells[6] == verdict
    assert pooled[4:] == (["solved"] if verdict == "solved" else ["not", "solved"])


def test_run_verdict_on_minigrid_asks_success_as_the_suite_does(capsys):
    """Episodes that fail early (lava) lower the ratio: on a MiniGrid id `lead1 run`
    judges as the suite benchmark does (success >= 95% and ratio <= 1.2), the paper's
    tasks by the ratio alone."""
    from lead1.cli.run import _print_summary
    from lead1.envs.defaults import env_criterion
    from lead1.runs.results import PAPER_CRITERION, make_row

    minigrid = env_criterion("MiniGrid-LavaGapS5-v0")
    assert (minigrid.max_ratio, minigrid.min_success) == (1.2, 0.95)
    assert env_criterion("lead1/Task02-v0") == env_criterion(None) == PAPER_CRITERION
    # 50 episodes of optimal length 5: 44 reached in 5 actions, 6 ended in lava after 1
    rows = [make_row("t", "lead1", 0, 7, e, 5 if e >= 6 else 1, 5, e >= 6,
                     env="MiniGrid-LavaGapS5-v0") for e in range(50)]
    pooled = lambda out: [x.split() for x in out.splitlines() if x.split()[:1] == ["all"]][0]
    _print_summary(rows, "lead1", "t")
    assert pooled(capsys.readouterr().out)[-1] == "solved"          # ratio 0.90 <= 1.5
    _print_summary(rows, "lead1", "t", minigrid)
    out = capsys.readouterr().out
    assert pooled(out)[-3:] == ["88%", "not", "solved"]
    assert "success >= 95% and ratio <= 1.2 over the last 50 epochs" in out
    for e in range(6):                                  # all reached: solved there too
        rows[e] = make_row("t", "lead1", 0, 7, e, 5, 5, True, env="MiniGrid-LavaGapS5-v0")
    _print_summary(rows, "lead1", "t", minigrid)
    assert pooled(capsys.readouterr().out)[-2:] == ["100%", "solved"]


def test_run_summary_without_optimal_lengths_gives_success_not_a_verdict(capsys):
    from lead1.cli.run import _print_summary
    from lead1.runs.results import make_row

    rows = [make_row("t", "adp", k, k, e, 4 + e, None, e != 1, env="MiniGrid-Empty-5x5-v0")
            for k in range(2) for e in range(4)]
    _print_summary(rows, "adp", "t")
    out = capsys.readouterr().out
    assert "success" in out and "ratio" not in out and "solved" not in out
    assert out.count("75%") == 3 and "no optimal lengths: no verdict" in out
    assert "3/4" in out and "5.50" in out                   # reached, mean actions
