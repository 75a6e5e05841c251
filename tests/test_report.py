"""The verdict table (golden text on a hand-made results file) and Figure 8's files."""
from __future__ import annotations

import json
import shutil

import pytest
from click.testing import CliRunner

from lead1.runs import report
from lead1.cli import main
from lead1.errors import InputError
from lead1.runs.results import make_row, parse_results, read_results, summarize

DATA = "tests/data/report_results.jsonl"
GOLDEN = "tests/data/report_table.md"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def rows(root):
    return read_results(root / DATA)


def test_table_matches_golden_text(root, rows):
    assert report.verdict_table(rows) == (root / GOLDEN).read_text(encoding="utf-8")


def test_summary_uses_the_last_50_epochs_pooled(rows):
    s = summarize(rows)
    # task05 lead1: 55 epochs, the first 5 at the step cap (200); the last 50 take one
    # action more than their optimal lengths 3, 4, 5, ... which sum to 200: 250 / 200
    t5 = s[("task05", "lead1")]
    assert (t5.trials, t5.actions_mean, t5.optimal_mean, t5.ratio) == (1, 5.0, 4.0, 1.25)
    assert t5.solved
    # task01 qlearning: trials of 24 and 12 actions over 3 epochs of optimal 2
    q = s[("task01", "qlearning")]
    assert (q.actions_mean, q.ratio, q.solved) == (6.0, 3.0, False)
    assert q.actions_spread == pytest.approx(8 ** 0.5)


def test_solved_is_pooled_not_per_trial():
    # one trial at ratio 2.0 (a detour on a 2-step task) and one at 1.0: pooled 1.5, solved
    rows = [dict(task="task01", agent="adp", trial=k, seed=k, epoch=0, actions=a,
                 optimal=2, reached=True) for k, a in enumerate((4, 2))]
    s = summarize(rows)[("task01", "adp")]
    assert s.ratio == 1.5 and s.solved


def test_paper_verdicts_are_the_papers():
    failed = {a: {t for t in range(1, 11) if not report.paper_verdict(t, a)}
              for a in ("lead1", "adp", "qlearning")}
    assert failed == {"lead1": set(), "adp": {8, 9, 10}, "qlearning": {5, 8, 9, 10}}


def test_full_run_first_line_counts_30(rows):
    # every task x main agent solved at the optimum: the paper's failures do not match
    full = [dict(task=f"task{t:02d}", agent=a, trial=0, seed=0, epoch=0, actions=3,
                 optimal=3, reached=True) for t in range(1, 11) for a in report.MAIN_AGENTS]
    first = report.verdict_table(full).splitlines()[0]
    assert first == "23 of 30 verdicts match the paper"


def test_sliding_mean_is_trailing_with_short_start():
    assert report.sliding_mean([1, 2, 3, 5], window=2) == [1, 1.5, 2.5, 4]


def test_curve_averages_trials_then_windows():
    rows = [dict(epoch=e, actions=a) for e, a in [(0, 2), (0, 4), (1, 6), (1, 6)]]
    assert report.curve(rows, window=2) == ([1, 2], [3.0, 4.5])


def test_cut_last_line_is_ignored(tmp_path, root):
    text = (root / DATA).read_text()
    p = tmp_path / "r.jsonl"
    p.write_text(text + '{"task": "task01", "agent": "ad')
    parsed = parse_results(p)
    assert parsed.cut and parsed.spans[-1][1] == len(text.encode())
    assert parsed.rows == read_results(root / DATA)


def test_bad_line_names_file_and_line(tmp_path):
    p = tmp_path / "r.jsonl"
    good = dict(task="task01", agent="adp", trial=0, seed=0, epoch=0, actions=2, optimal=2,
                reached=True)
    p.write_text(json.dumps(good) + "\nnot json\n" + json.dumps(good) + "\n")
    r = CliRunner().invoke(main, ["plot", str(p), "--out", str(tmp_path / "o")])
    assert r.exit_code == 1
    assert r.output == f"lead1: error: {p}:2: not a JSON line (Expecting value at column 1)\n"
    bad = dict(good)
    del bad["optimal"]
    p.write_text(json.dumps(good) + "\n" + json.dumps(bad) + "\n")
    with pytest.raises(InputError, match=r"r\.jsonl:2: field 'optimal'"):
        parse_results(p)


def test_rows_without_optimal_lengths_get_no_verdict(tmp_path):
    rows = [make_row("task01", "adp", 0, 0, e, 3, 2, True) for e in range(3)]
    rows += [make_row("task02", "adp", 0, 0, e, 5, None, e > 0, env="MiniGrid-Empty-5x5-v0")
             for e in range(3)]
    table = report.verdict_table(rows)
    assert table.splitlines()[0].startswith("1 of 1 verdicts match the paper")
    assert "| 2 | ADP | 1 | 5.00 | - | - | no verdict | solved | - |" in table
    assert "task02 adp 67%" in table
    files = report.write_report(rows, tmp_path)     # the curves draw without an optimal line
    assert (tmp_path / "task-02.png").exists() and tmp_path / "fig8.png" in files


def test_panel_styles_are_the_papers(rows):
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    report._draw_panel(ax, "task01", [r for r in rows if r["task"] == "task01"])
    styles = {ln.get_label(): (ln.get_color(), ln.get_linestyle()) for ln in ax.get_lines()}
    assert styles == {"LEAD1": ("black", "-"), "ADP": ("black", "--"),
                      "Q-learning": ("0.6", "-"), "optimal": ("black", ":")}
    (opt,) = [ln for ln in ax.get_lines() if ln.get_label() == "optimal"]
    assert list(opt.get_ydata()) == [2.0, 2.0, 2.0]


def _reaches_past_edges(fig) -> bool:
    """Whether what ``fig`` draws (titles, labels, tick labels, legends) reaches past
    its edges."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)                  # ticks are laid out by a draw
    tight = fig.get_tightbbox(renderer)  # inches
    w, h = fig.get_size_inches()
    eps = 0.01
    return tight.x0 < -eps or tight.y0 < -eps or tight.x1 > w + eps or tight.y1 > h + eps


def test_figures_margins_keep_every_text_inside_and_apart(rows):
    # the margins are fixed (no tight_layout): four-digit tick labels must still fit
    big = [dict(r, actions=r["actions"] * 4000) for r in rows]
    by_task = {}
    for r in big:
        by_task.setdefault(r["task"], []).append(r)
    for task, rs in by_task.items():
        assert not _reaches_past_edges(report.task_figure(task, rs)), task
    fig8 = report.fig8_figure(by_task)
    assert not _reaches_past_edges(fig8)
    boxes = [ax.get_tightbbox() for ax in fig8.axes]    # the panels do not overlap
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:])
    # and the check sees a text that does not fit
    fig = report.task_figure("task01", by_task["task01"])
    fig.axes[0].set_ylabel("a label far too long to fit beside the axis " * 3)
    fig.axes[0].set_title("a title far too long to fit above the axis, " * 4)
    assert _reaches_past_edges(fig)


def _assert_png(path):
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == PNG_SIGNATURE
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100


def test_write_report_writes_table_and_valid_pngs(tmp_path, rows):
    files = report.write_report(rows, tmp_path)
    names = sorted(f.name for f in files)
    assert names == ["fig8.png", "table.md", "task-01.png", "task-05.png",
                     "task-corridor.png"]
    for f in files:
        if f.suffix == ".png":
            _assert_png(f)
    assert sorted(p.name for p in tmp_path.iterdir()) == names  # no temporary files left
    # modes as for any file written here (mkstemp's private 0600 is not kept)
    probe = tmp_path / "probe"
    probe.write_text("")
    assert {f.stat().st_mode & 0o777 for f in files} == {probe.stat().st_mode & 0o777}


def test_plot_command(tmp_path, root):
    res = tmp_path / "r.jsonl"
    shutil.copy(root / DATA, res)
    with open(res, "a") as fh:
        fh.write('{"task": "tas')
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["plot", str(res), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "ignored a cut last line" in r.output
    assert (out / "table.md").read_text() == (root / GOLDEN).read_text()
    _assert_png(out / "fig8.png")


def test_plot_command_missing_file_is_one_error(tmp_path):
    r = CliRunner().invoke(main, ["plot", str(tmp_path / "none.jsonl"), "--out",
                                  str(tmp_path)])
    assert r.exit_code == 1
    assert r.output.startswith("lead1: error: ") and r.output.count("\n") == 1


def test_timing_table_counts_the_last_timing_of_trials_present():
    timings = [dict(task="task02", agent="adp", trial=0, seed=0, epochs=3, seconds=s)
               for s in (9.0, 1.0)]  # timed twice (a rerun): the last counts
    timings += [dict(task="task02", agent="adp", trial=1, seed=1, epochs=3, seconds=2.0),
                dict(task="task01", agent="lead1", trial=0, seed=0, epochs=3, seconds=4.0),
                dict(task="task01", agent="lead1", trial=5, seed=5, epochs=3, seconds=99.0)]
    rows = [dict(task=t["task"], agent=t["agent"], trial=t["trial"], seed=t["seed"])
            for t in timings[:4]]  # trial 5 of task01 is not in the results
    assert report.timing_table(timings, rows) == (
        "Wall seconds per trial, in its worker process (3 trials timed, 7 s of trial time "
        "in all).\n\n"
        "| task | agent | trials | s/trial | slowest |\n|---:|---|---:|---:|---:|\n"
        "| 1 | LEAD1 | 1 | 4.0 | 4.0 |\n"
        "| 2 | ADP | 2 | 1.5 | 2.0 |\n")
