"""`lead1 sweep`: a grid of agent parameters, its rows, summary and plot, resuming, and
one clear line for every bad sweep file."""
from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from lead1.runs import trial as experiment, results, sweep
from lead1.cli import main
from lead1.runs.executors import LocalExecutor
from lead1.outputs import dir_lock
from lead1.envs.tasks import load_task

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: baselines only (fast): 2 tasks x (2 ADP settings + 1 Q-learning setting) x 2 trials
FAST = """
tasks = [1, 3]
trials = 2
seed = 5
epochs = 6

[agents.adp]
epsilon = [0.05, 0.4]
discount = 0.9

[agents.qlearning]
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _run(spec, out, jobs=1):
    return sweep.run_sweep(spec, out, LocalExecutor(jobs))


def test_rows_carry_the_setting_and_equal_the_trials_run_alone(tmp_path):
    out = _run(_write(tmp_path, FAST), tmp_path / "o")
    assert (out.total, out.ran, out.skipped) == (12, 12, 0)
    rows, cut = sweep.read_rows(tmp_path / "o" / "results.jsonl")
    assert not cut and len(rows) == 12 * 6
    settings = {(r["agent"], json.dumps(r["params"], sort_keys=True)) for r in rows}
    assert settings == {("adp", '{"discount": 0.9, "epsilon": 0.05}'),
                        ("adp", '{"discount": 0.9, "epsilon": 0.4}'), ("qlearning", "{}")}
    # every trial is the trial `lead1 run` gives with the same parameters and seed
    for task in ("task01", "task03"):
        for k in range(2):
            mine = [r for r in rows if r["task"] == task and r["agent"] == "adp"
                    and r["params"]["epsilon"] == 0.4 and r["trial"] == k]
            alone = experiment.run_trial(load_task(task), "adp", trial=k, seed=5 + k, epochs=6,
                                         params={"epsilon": 0.4, "discount": 0.9})
            assert sorted((dict(r, params=None) for r in mine), key=lambda r: r["epoch"]) == \
                [dict(r, params=None) for r in alone]


def test_summary_has_one_row_per_setting_and_the_plot_one_panel_per_swept_parameter(
        tmp_path):
    o = tmp_path / "o"
    out = _run(_write(tmp_path, FAST), o)
    names = sorted(p.name for p in o.iterdir() if not p.name.startswith("."))
    assert names == ["results.jsonl", "summary.md", "sweep.png", "timings.jsonl"]
    table = [x for x in (o / "summary.md").read_text().splitlines() if x.startswith("| task0")]
    assert len(table) == 2 * 3
    rows, _ = sweep.read_rows(o / "results.jsonl")
    entries = sweep.summary_rows(rows, {})
    e = next(x for x in entries if x["task"] == "task03" and x["params"].get("epsilon") == 0.4)
    mine = [r for r in rows if r["task"] == "task03" and r["params"].get("epsilon") == 0.4]
    acts, opt = sum(r["actions"] for r in mine), sum(r["optimal"] for r in mine)
    assert e["ratio"] == pytest.approx(acts / opt)  # 6 epochs: all of them pooled
    assert e["solved"] == (acts / opt <= results.SOLVED_RATIO)
    assert (o / "sweep.png").read_bytes()[:8] == PNG_SIGNATURE
    assert out.files[-1] == o / "sweep.png"
    import matplotlib.image as mpimg

    h, w, _ = mpimg.imread(o / "sweep.png").shape
    assert w > h  # one panel: epsilon (the only parameter with two values)


def test_nothing_swept_writes_no_plot(tmp_path):
    spec = _write(tmp_path, "tasks = [1]\nepochs = 2\n[agents.qlearning]\nepsilon = 0.2\n")
    _run(spec, tmp_path / "o")
    assert not (tmp_path / "o" / "sweep.png").exists()
    assert (tmp_path / "o" / "summary.md").exists()


def test_resume_runs_only_the_unfinished_trials_and_gives_the_same_rows(tmp_path):
    spec = _write(tmp_path, FAST)
    full = tmp_path / "full"
    _run(spec, full)
    o = tmp_path / "o"
    _run(spec, o)
    lines = (o / "results.jsonl").read_text().splitlines(keepends=True)
    # a kill mid-write: the first 3 trials whole, the 4th cut within its second line
    (o / "results.jsonl").write_text("".join(lines[:3 * 6 + 1]) + lines[3 * 6 + 1][:20])
    out = _run(spec, o)
    assert (out.skipped, out.ran, out.dropped_rows, out.cut_line) == (3, 9, 1, True)
    assert sorted((o / "results.jsonl").read_text().splitlines()) == \
        sorted((full / "results.jsonl").read_text().splitlines())
    again = _run(spec, o)
    assert (again.skipped, again.ran) == (12, 0)


def test_cli_sweep_and_its_lock(tmp_path):
    spec = _write(tmp_path, FAST)
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o"),
                                  "--jobs", "1"])
    assert r.exit_code == 0, r.output
    assert "12 trials run, 0 already finished, of 12" in r.output
    with dir_lock(tmp_path / "o", "a test"):
        r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o")])
    assert r.exit_code == 1
    assert r.output.strip().splitlines()[-1].startswith(f"lead1: error: {tmp_path / 'o'} is in use")


@pytest.mark.parametrize("text, field, says", [
    ("trials = 2\n[agents.adp]\n", "tasks", "missing"),
    ("tasks = []\n[agents.adp]\n", "tasks", "non-empty array"),
    ("tasks = [11]\n[agents.adp]\n", "tasks[0]", "no task 11"),
    ("tasks = [1, 'task01']\n[agents.adp]\n", "tasks[1]", "already tasks[0]"),
    ("tasks = ['nope.toml']\n[agents.adp]\n", "tasks[0]", "no such task file"),
    ("tasks = [1]\ntrials = 0\n[agents.adp]\n", "trials", "integer >= 1"),
    ("tasks = [1]\nseed = -1\n[agents.adp]\n", "seed", "integer >= 0"),
    ("tasks = [1]\nepochs = 1.5\n[agents.adp]\n", "epochs", "integer >= 1"),
    ("tasks = [1]\nseedz = 3\n[agents.adp]\n", "seedz", "unknown field"),
    ("tasks = [1]\nseeds = 3\n[agents.adp]\n", "seeds", "non-empty array"),
    ("tasks = [1]\n", "agents", "missing"),
    ("tasks = [1]\n[agents.sarsa]\n", "agents.sarsa", "unknown agent"),
    ("tasks = [1]\n[agents.lead1]\np_rndd = 0.1\n", "agents.lead1.p_rndd", "unknown parameter"),
    ("tasks = [1]\n[agents.lead1]\np_rnd = [0.1, 1.5]\n", "agents.lead1.p_rnd[1]", "p_rnd"),
    ("tasks = [1]\n[agents.lead1]\nsearch = 'widest'\n", "agents.lead1.search", "search"),
    ("tasks = [1]\n[agents.lead1]\nmax_depth = []\n", "agents.lead1.max_depth", "empty array"),
    ("tasks = [1]\n[agents.lead1]\nmax_depth = [2, 2]\n", "agents.lead1.max_depth[1]", "twice"),
    ("tasks = [1]\n[agents.adp]\nepsilon = [[0.1]]\n", "agents.adp.epsilon[0]", "a value"),
    ("tasks = [1]\n[agents.adp]\nepsilon = 'lots'\n", "agents.adp.epsilon", "epsilon"),
    ("tasks = [1]\nseeds = [1, 1]\n[agents.adp]\n", "seeds[1]", "twice"),
    ("tasks = [1]\nseeds = [-2]\n[agents.adp]\n", "seeds[0]", "integer >= 0"),
    ("tasks = [1]\nseeds = [1]\ntrials = 2\n[agents.adp]\n", "trials", "not both"),
    ("tasks = [1]\nagents = ['adp', 'adp']\n", "agents[1]", "twice"),
    ("tasks = [1]\nagents = ['sarsa']\n", "agents.sarsa", "unknown agent"),
    ("envs = ['MiniGrid-Empty-5x5-v0']\n[agents.adp]\n", "envs", "tasks only"),
])
def test_a_bad_sweep_file_is_one_line_naming_file_and_field(tmp_path, text, field, says):
    spec = _write(tmp_path, text)
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o")])
    assert r.exit_code == 1
    (line,) = r.output.strip().splitlines()
    assert line.startswith(f"lead1: error: {spec}: field '{field}': "), line
    assert says in line
    assert not (tmp_path / "o").exists()


def test_bad_toml_names_the_file(tmp_path):
    spec = _write(tmp_path, "tasks = [1\n")
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o")])
    assert r.exit_code == 1
    assert r.output.startswith(f"lead1: error: {spec}: bad TOML")


def test_a_task_file_is_found_beside_the_sweep_file(tmp_path, root):
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "mine.toml").write_text(
        (root / "tasks" / "task01.toml").read_text().replace('"task01"', '"mine"'))
    spec = _write(tmp_path, "tasks = ['t/mine.toml']\nepochs = 2\n[agents.qlearning]\n")
    _run(spec, tmp_path / "o")
    rows, _ = sweep.read_rows(tmp_path / "o" / "results.jsonl")
    assert {r["task"] for r in rows} == {"mine"}


def test_the_params_of_a_row_are_checked_and_written_sorted(tmp_path):
    row = {"task": "task01", "agent": "adp", "trial": 0, "seed": 0, "epoch": 0, "actions": 3,
           "optimal": 2, "reached": True, "params": {"n_e": 2, "epsilon": 0.1}}
    assert results.row_line(row).endswith('"params": {"epsilon": 0.1, "n_e": 2}}\n')
    p = tmp_path / "r.jsonl"
    p.write_text(results.row_line(row) + results.row_line(dict(row, params={"x": [1]})))
    with pytest.raises(results.InputError, match=rf"^{p}:2: field 'params': expected an object"):
        sweep.read_rows(p)


def test_without_ray_the_ray_executor_is_one_line_saying_what_to_install(tmp_path,
                                                                         monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails, as when not installed
    spec = _write(tmp_path, FAST)
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o"),
                                  "--executor", "ray"])
    assert r.exit_code == 1
    (line,) = r.output.strip().splitlines()
    assert line.startswith("lead1: error: --executor ray needs Ray: pip install 'lead1[ray]'")
    assert not (tmp_path / "o").exists()


def test_seeds_and_agent_names_as_lists(tmp_path):
    spec = _write(tmp_path, "tasks = [1]\nseeds = [7, 2]\nepochs = 2\n"
                            "agents = ['adp', 'qlearning']\n")
    _run(spec, tmp_path / "o")
    rows, _ = sweep.read_rows(tmp_path / "o" / "results.jsonl")
    assert {(r["agent"], r["trial"], r["seed"]) for r in rows} == {
        (a, k, s) for a in ("adp", "qlearning") for k, s in ((0, 7), (1, 2))}
    assert all(r["params"] == {} for r in rows)
