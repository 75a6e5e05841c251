"""`lead1 reproduce`: tiny real runs write every file; resuming recomputes nothing finished."""
from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from lead1.runs import trial as experiment, reproduce
from lead1.cli import main
from lead1.errors import InputError
from lead1.runs.jobs import load_task
from lead1.runs.results import read_results

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"



def _assert_png(path):
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert mpimg.imread(path).ndim == 3


class FakeTrials:
    """Stands in for experiment.run_trial: counts calls, returns rows of the right shape,
    optionally raises KeyboardInterrupt at call number ``interrupt_at`` (1-based)."""

    def __init__(self, interrupt_at=None):
        self.calls = []
        self.interrupt_at = interrupt_at

    def __call__(self, task, agent_name, trial, seed, epochs=None, params=None, **kw):
        self.calls.append((task.name, agent_name, trial, seed, dict(params or {})))
        if self.interrupt_at is not None and len(self.calls) == self.interrupt_at:
            raise KeyboardInterrupt
        n = task.epochs if epochs is None else epochs
        for _ in range(n):
            if kw.get("progress"):
                kw["progress"](1)
        return [{"task": task.name, "agent": agent_name, "trial": trial, "seed": seed,
                 "epoch": e, "actions": 3 + trial + seed % 2, "optimal": 3,
                 "reached": True} for e in range(n)]


@pytest.fixture
def fake(monkeypatch):
    f = FakeTrials()
    monkeypatch.setattr(experiment, "run_trial", f)
    return f


def _keys(rows):
    return {(r["task"], r["agent"], r["trial"], r["seed"]) for r in rows}


AGENTS4 = ["lead1", "lead1-shallowest", "adp", "qlearning"]


def test_real_tiny_run_in_parallel_writes_every_file(tmp_path):
    agents = ["qlearning", "adp", "lead1", "lead1-shallowest"]
    out = reproduce.reproduce(tmp_path, trials=2, jobs=2, tasks=[1, 2], agents=agents,
                              epochs=3, seed=4)
    assert (out.total, out.ran, out.skipped) == (2 * len(agents) * 2, out.total, 0)
    rows = read_results(tmp_path / "results.jsonl")
    assert len(rows) == out.total * 3
    assert _keys(rows) == {(t, a, k, 4 + k) for t in ("task01", "task02") for a in agents
                           for k in (0, 1)}
    # the parent wrote each trial's rows together, epochs in order
    lines = (tmp_path / "results.jsonl").read_text().splitlines()
    for i in range(0, len(lines), 3):
        block = [json.loads(x) for x in lines[i:i + 3]]
        assert len(_keys(block)) == 1 and [r["epoch"] for r in block] == [0, 1, 2]
    names = sorted(p.name for p in tmp_path.iterdir() if p.name != ".lead1.lock")
    assert names == [".lead1.json", "fig8.png", "results.jsonl", "table.md", "task-01.png",
                     "task-02.png", "timings.jsonl", "timings.md"]
    assert json.loads((tmp_path / ".lead1.json").read_text()) == {"made_by": "lead1 reproduce"}
    timed = [json.loads(x) for x in (tmp_path / "timings.jsonl").read_text().splitlines()]
    assert {(t["task"], t["agent"], t["trial"], t["seed"]) for t in timed} == _keys(rows)
    for n in ("fig8.png", "task-01.png", "task-02.png"):
        _assert_png(tmp_path / n)
    first = (tmp_path / "table.md").read_text().splitlines()[0]
    assert f" of {2 * len(set(agents) & {'lead1', 'adp', 'qlearning'})} verdicts match" in first
    # the baselines' rows equal lead1 run's: the same seed gives the same trial
    task = load_task("2")
    again = experiment.run_trial(task, "adp", trial=1, seed=5, epochs=3)
    assert [r for r in rows if r["task"] == "task02" and r["agent"] == "adp"
            and r["trial"] == 1] == again


def test_labels_params_and_seeds(tmp_path, fake):
    reproduce.reproduce(tmp_path, trials=2, jobs=1, tasks=[1], agents=AGENTS4, epochs=2,
                        seed=10, report=False)
    calls = sorted((a, k, s, tuple(p.items())) for _, a, k, s, p in fake.calls)
    assert calls == sorted(
        [("lead1", k, 10 + k, (("search", "paper"),)) for k in (0, 1)]
        + [("lead1", k, 10 + k, (("search", "shallowest"),)) for k in (0, 1)]
        + [(a, k, 10 + k, ()) for a in ("adp", "qlearning") for k in (0, 1)])
    rows = read_results(tmp_path / "results.jsonl")
    assert _keys(rows) == {("task01", a, k, 10 + k) for a in AGENTS4 for k in (0, 1)}


def test_resume_after_a_kill_recomputes_nothing_finished(tmp_path, monkeypatch):
    full = FakeTrials()
    monkeypatch.setattr(experiment, "run_trial", full)
    reproduce.reproduce(tmp_path / "a", trials=3, jobs=1, tasks=[1, 4], agents=AGENTS4,
                        epochs=4, report=False)
    text = (tmp_path / "a" / "results.jsonl").read_text()
    lines = text.splitlines(keepends=True)
    assert len(lines) == 2 * 4 * 3 * 4
    # a kill: 5 whole trials, then 2 epoch rows of a sixth, then half a line
    kept = "".join(lines[:5 * 4])
    d = tmp_path / "b"
    d.mkdir()
    (d / "results.jsonl").write_text(kept + "".join(lines[20:22]) + lines[22][:17])
    finished = _keys(json.loads(x) for x in lines[:20])
    again = FakeTrials()
    monkeypatch.setattr(experiment, "run_trial", again)
    out = reproduce.reproduce(d, trials=3, jobs=1, tasks=[1, 4], agents=AGENTS4, epochs=4)
    done_again = {(t, a if not p.get("search") == "shallowest" else "lead1-shallowest", k, s)
                  for t, a, k, s, p in again.calls}
    assert not done_again & finished
    assert len(again.calls) == 24 - 5
    assert (out.skipped, out.ran, out.dropped_rows, out.cut_line) == (5, 19, 2, True)
    new = (d / "results.jsonl").read_text()
    assert new.startswith(kept)  # finished rows untouched, in place
    assert sorted(new.splitlines()) == sorted(text.splitlines())
    # and once all is done, nothing runs at all
    third = FakeTrials()
    monkeypatch.setattr(experiment, "run_trial", third)
    out = reproduce.reproduce(d, trials=3, jobs=1, tasks=[1, 4], agents=AGENTS4, epochs=4)
    assert third.calls == [] and out.skipped == 24
    assert (d / "results.jsonl").read_text() == new
    assert (d / "table.md").exists() and (d / "fig8.png").exists()


def test_ctrl_c_loses_only_the_trial_in_flight(tmp_path, monkeypatch):
    f = FakeTrials(interrupt_at=4)
    monkeypatch.setattr(experiment, "run_trial", f)
    with pytest.raises(KeyboardInterrupt):
        reproduce.reproduce(tmp_path, trials=2, jobs=1, tasks=[1], agents=AGENTS4, epochs=3)
    text = (tmp_path / "results.jsonl").read_text()
    assert text.endswith("\n") and len(text.splitlines()) == 3 * 3
    g = FakeTrials()
    monkeypatch.setattr(experiment, "run_trial", g)
    out = reproduce.reproduce(tmp_path, trials=2, jobs=1, tasks=[1], agents=AGENTS4, epochs=3)
    assert len(g.calls) == 8 - 3 and out.skipped == 3
    assert len(read_results(tmp_path / "results.jsonl")) == 8 * 3


def test_longer_trials_in_the_directory_are_an_error(tmp_path, fake):
    reproduce.reproduce(tmp_path, trials=1, jobs=1, tasks=[1], agents=["adp"], epochs=5,
                        report=False)
    with pytest.raises(InputError, match=r"has 5 epochs there but this run asks for 3"):
        reproduce.reproduce(tmp_path, trials=1, jobs=1, tasks=[1], agents=["adp"],
                            epochs=3, report=False)
    # shorter ones are unfinished: run again, their rows replaced
    out = reproduce.reproduce(tmp_path, trials=1, jobs=1, tasks=[1], agents=["adp"],
                              epochs=8, report=False)
    assert (out.ran, out.dropped_rows) == (1, 5)
    assert [r["epoch"] for r in read_results(tmp_path / "results.jsonl")] == list(range(8))


def test_bad_options_are_one_clear_error(tmp_path):
    with pytest.raises(InputError, match="unknown agent 'sarsa'"):
        reproduce.parse_agents("adp,sarsa")
    r = CliRunner().invoke(main, ["reproduce", "--out", str(tmp_path), "--agents", "x"])
    assert r.exit_code == 1 and r.output.startswith("lead1: error: --agents: unknown agent")
    r = CliRunner().invoke(main, ["reproduce", "--out", str(tmp_path), "--tasks", "11"])
    assert r.exit_code == 1 and r.output.startswith("lead1: error: ")
    r = CliRunner().invoke(main, ["reproduce", "--out", str(tmp_path / "new"), "--tasks",
                                  "1,task01"])
    assert r.exit_code == 1
    assert r.output == "lead1: error: --tasks: 'task01' is task01, already listed\n"
    assert list(tmp_path.iterdir()) == []  # nothing written on a bad option


def test_cli_reproduce_and_plot(tmp_path, fake):
    runner = CliRunner()
    r = runner.invoke(main, ["reproduce", "--trials", "2", "--out", str(tmp_path), "--jobs",
                             "1", "--tasks", "1,5", "--epochs", "2"])
    assert r.exit_code == 0, r.output
    assert "16 trials run, 0 already finished, of 16" in r.output
    # trials take 3-4 actions on optimal 3: all solved, so the paper's Q-learning failure
    # on task 5 is the one mismatch
    assert "5 of 6 verdicts match the paper" in r.output
    r = runner.invoke(main, ["reproduce", "--trials", "2", "--out", str(tmp_path), "--jobs",
                             "1", "--tasks", "1,5", "--epochs", "2"])
    assert "0 trials run, 16 already finished, of 16" in r.output
    plots = tmp_path / "plots"
    r = runner.invoke(main, ["plot", str(tmp_path / "results.jsonl"), "--out", str(plots)])
    assert r.exit_code == 0, r.output
    assert (plots / "table.md").read_text() == (tmp_path / "table.md").read_text()
    _assert_png(plots / "task-05.png")


def test_progress_reports_trials_and_epochs(tmp_path, fake):
    reproduce.reproduce(tmp_path, trials=1, jobs=1, tasks=[1], agents=["adp"], epochs=3,
                        report=False)
    states = []
    reproduce.reproduce(tmp_path, trials=2, jobs=1, tasks=[1, 2], agents=["adp"],
                        epochs=3, report=False, on_progress=states.append)
    # the first report counts the trial already finished, then one per trial run
    assert (states[0].trials_done, states[0].epochs_done, states[0].job) == (1, 3, None)
    finished = [s for s in states if s.job is not None]
    assert [(s.trials_done, s.epochs_done) for s in finished] == [(2, 6), (3, 9), (4, 12)]
    assert {(s.trials_total, s.epochs_total) for s in states} == {(4, 12)}
