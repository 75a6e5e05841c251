"""The verdict table and Figure 8, computed from results rows.

Pure functions from rows (:mod:`lead1.runs.results`, whose summaries and verdict they print) to
text, plus the drawing of the performance curves. ``task`` is the task's name
(``"task01"`` ... ``"task10"``) and ``agent`` one of the labels of :data:`AGENT_LABELS`
(``lead1-shallowest`` is LEAD1 run with ``search="shallowest"``). The paper's verdicts:
``docs/reconstruction.md#tasks-and-verdicts``.

matplotlib is imported only by the plotting functions, through its object-oriented API
(``matplotlib.figure.Figure``, which renders PNG with the Agg backend), so no GUI backend
and no ``pyplot`` global state is ever involved.
"""
from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Iterable

from lead1.errors import InputError, OutputError
from lead1.runs.results import LAST_EPOCHS, SOLVED_RATIO, summarize

#: sliding window of the curves (paper Fig. 8)
WINDOW = 20

#: the agents of the main table, in the order the table lists them
MAIN_AGENTS = ("lead1", "adp", "qlearning")
#: LEAD1 in the shallowest-first tree-search order: the second table
SHALLOWEST = "lead1-shallowest"
AGENT_LABELS = {"lead1": "LEAD1", "adp": "ADP", "qlearning": "Q-learning",
                SHALLOWEST: "LEAD1 (shallowest)"}


def paper_verdict(task: int, agent: str) -> bool:
    """Whether the paper reports ``agent`` solving task number ``task``.

    Tasks 1-4: all three solve. Q-learning fails the changing-goal tasks 5 and 8-10 (and so
    solves 6-7, the paper naming only those as its failures); ADP solves 5 but fails 8-10;
    LEAD1 solves all ten.
    """
    if agent in ("lead1", SHALLOWEST):
        return True
    if agent == "qlearning":
        return task not in (5, 8, 9, 10)
    if agent == "adp":
        return task not in (8, 9, 10)
    raise ValueError(f"no paper verdict for agent '{agent}'")


def task_number(name: str) -> int | None:
    """10 for ``"task10"``; None for a task name that is not one of the paper's ten."""
    m = re.fullmatch(r"task0*(\d+)", name)
    if m and 1 <= int(m.group(1)) <= 10:
        return int(m.group(1))
    return None


# --- the verdict table ----------------------------------------------------------------

def _task_order(tasks: Iterable[str]) -> list[str]:
    return sorted(set(tasks), key=lambda t: (task_number(t) is None, task_number(t) or 0, t))


def _verdict(solved: bool | None) -> str:
    return "no verdict" if solved is None else "solved" if solved else "failed"


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def _task_cell(task: str) -> str:
    n = task_number(task)
    return str(n) if n is not None else task


def verdict_table(rows: Iterable[dict]) -> str:
    """table.md: the verdict table against the paper, then LEAD1's two search orders.

    The first line says how many of the (task, agent) verdicts of the main table match the
    paper's: "k of 30" for a full run, fewer for runs of fewer tasks or agents.
    """
    s = summarize(rows)
    tasks = _task_order(t for t, _ in s)
    main = [(t, a) for t in tasks for a in MAIN_AGENTS if (t, a) in s]
    judged = [(t, a) for t, a in main
              if task_number(t) is not None and s[(t, a)].solved is not None]
    matches = sum(s[k].solved == paper_verdict(task_number(k[0]), k[1]) for k in judged)
    first = f"{matches} of {len(judged)} verdicts match the paper"
    if len(judged) < 30:
        first += (f" (a partial run: {30 - len(judged)} of the paper's 30 task-agent pairs "
                  f"have no results here)")
    out = [first, ""]
    out += [f"Mean actions per epoch over the last {LAST_EPOCHS} epochs of every trial (mean "
            f"± sample standard deviation over trials), mean optimal length of the same "
            f"epochs, and their ratio (pooled over trials). Solved: ratio <= {SOLVED_RATIO}. "
            f"LEAD1 uses the paper's tree-search order.", ""]
    out += ["| task | agent | trials | actions | optimal | ratio | ours | paper | match |",
            "|---:|---|---:|---:|---:|---:|---|---|---|"]
    for t, a in main:
        x = s[(t, a)]
        n = task_number(t)
        if n is None:
            paper, match = "-", "-"
        else:
            p = paper_verdict(n, a)
            paper = _verdict(p)
            match = "-" if x.solved is None else "yes" if p == x.solved else "**no**"
        out.append(f"| {_task_cell(t)} | {AGENT_LABELS[a]} | {x.trials} | "
                   f"{_mean_spread(x)} | {_num(x.optimal_mean)} | "
                   f"{_num(x.ratio)} | {_verdict(x.solved)} | {paper} | {match} |")
    pairs = [t for t in tasks if (t, "lead1") in s or (t, SHALLOWEST) in s]
    if any((t, SHALLOWEST) in s for t in pairs):
        out += ["", "## LEAD1: the paper's tree-search order beside `shallowest`", ""]
        out += ["| task | paper order: actions | ratio | verdict "
                "| shallowest: actions | ratio | verdict |",
                "|---:|---:|---:|---|---:|---:|---|"]
        for t in pairs:
            cells = []
            for a in ("lead1", SHALLOWEST):
                x = s.get((t, a))
                cells += (["-", "-", "-"] if x is None else
                          [_mean_spread(x), _num(x.ratio),
                           _verdict(x.solved)])
            out.append(f"| {_task_cell(t)} | " + " | ".join(cells) + " |")
    others = sorted({a for _, a in s} - set(MAIN_AGENTS) - {SHALLOWEST})
    if others:
        out += ["", f"Rows of other agents, not judged: {', '.join(others)}."]
    undefined = [x for x in s.values() if x.solved is None]
    if undefined:
        out += ["", "No verdict where the rows have no optimal lengths (external "
                "environments); their success rates over the same epochs: "
                + ", ".join(f"{x.task} {x.agent} {x.success:.0%}" for x in undefined) + "."]
    return "\n".join(out) + "\n"


# --- Figure 8 -------------------------------------------------------------------------

#: (label, matplotlib style) of the curves, as in the paper's Figure 8
CURVES = (("lead1", {"color": "black", "linestyle": "-", "linewidth": 1.4}),
          ("adp", {"color": "black", "linestyle": "--", "linewidth": 1.2}),
          ("qlearning", {"color": "0.6", "linestyle": "-", "linewidth": 1.2}))
OPTIMAL_STYLE = {"color": "black", "linestyle": ":", "linewidth": 0.9}


def sliding_mean(values: list[float], window: int = WINDOW) -> list[float]:
    """Trailing mean over ``window`` values (fewer at the start, where fewer exist)."""
    out, acc = [], 0.0
    for i, v in enumerate(values):
        acc += v
        if i >= window:
            acc -= values[i - window]
        out.append(acc / min(i + 1, window))
    return out


def curve(rows: Iterable[dict], field: str = "actions",
          window: int = WINDOW) -> tuple[list[int], list[float]]:
    """Epochs (1-based) and the sliding mean over ``window`` of the mean over trials of
    ``field`` at each epoch; an epoch counts only the trials that have it."""
    per: dict[int, list[float]] = {}
    for r in rows:
        per.setdefault(r["epoch"], []).append(r[field])
    epochs = sorted(per)
    means = [sum(per[e]) / len(per[e]) for e in epochs]
    return [e + 1 for e in epochs], sliding_mean(means, window)


def _draw_panel(ax, task: str, rows: list[dict]) -> None:
    n = task_number(task)
    ax.set_title(f"Task No. {n}" if n is not None else task, fontsize=10)
    for agent, style in CURVES:
        sub = [r for r in rows if r["agent"] == agent]
        if sub:
            x, y = curve(sub)
            ax.plot(x, y, label=AGENT_LABELS[agent], **style)
    # the optimal line: the epochs' optimal lengths are the same for every agent of a
    # (task, trial) seed; take them from all rows of the main agents
    base = [r for r in rows if r["agent"] in MAIN_AGENTS] or rows
    if all(r["optimal"] is not None for r in base):
        x, y = curve(_dedupe_optimal(base), field="optimal")
        ax.plot(x, y, label="optimal", **OPTIMAL_STYLE)
    ax.set_xlabel("epoch", fontsize=8)
    ax.set_ylabel(f"actions (mean of {WINDOW})", fontsize=8)
    ax.set_ylim(bottom=0)
    ax.set_xlim(left=1)
    ax.tick_params(labelsize=7)


def _dedupe_optimal(rows: list[dict]) -> list[dict]:
    """One row per (trial, seed, epoch): agents on the same seed share the epoch's world."""
    seen = {}
    for r in rows:
        seen.setdefault((r["trial"], r["seed"], r["epoch"]), r)
    return list(seen.values())


def _save_figure(fig, path: Path) -> None:
    """``fig`` as a PNG at ``path``, whole or not at all (:mod:`lead1.outputs`)."""
    from lead1.outputs import write_whole

    with write_whole(path, "figure", binary=True) as fh:
        fig.savefig(fh, format="png", dpi=110)


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (:func:`lead1.outputs.write_text`)."""
    from lead1.outputs import write_text

    write_text(path, text)


def _mean_spread(x) -> str:
    """``mean ± spread`` of a summary's actions; the mean alone for a single trial (a
    sample standard deviation needs two)."""
    if x.trials < 2:
        return f"{x.actions_mean:.2f}"
    return f"{x.actions_mean:.2f} ± {x.actions_spread:.2f}"


def plot_file_name(task: str) -> str:
    """``task-08.png`` for ``task08``; ``task-NAME.png`` for a task outside the ten."""
    n = task_number(task)
    return f"task-{n:02d}.png" if n is not None else f"task-{task}.png"


def report_names(tasks) -> list[str]:
    """The files :func:`write_report` writes for rows of ``tasks`` (names in DIR)."""
    return ["table.md", "fig8.png", *(plot_file_name(t) for t in tasks)]


#: the longest task name a plot file is named after (a file name has at most 255 bytes)
MAX_TASK_NAME = 200


def _plot_path(out: Path, task: str) -> Path:
    """``out / plot_file_name(task)``, refused if the task's name would leave ``out`` or
    cannot be part of a file name (a NUL or control character, too long)."""
    from lead1.errors import printable
    from lead1.outputs import inside

    shown = printable(task, 60)
    if any(ord(c) < 0x20 or ord(c) == 0x7F or 0xD800 <= ord(c) < 0xE000 for c in task):
        raise InputError(f"results of task '{shown}': a task name with control characters "
                         f"(a NUL, an escape) cannot name a plot file")
    if len(task.encode("utf-8", "surrogatepass")) > MAX_TASK_NAME:
        raise InputError(f"results of task '{shown}': a task name of at most "
                         f"{MAX_TASK_NAME} bytes names a plot file")
    try:
        return inside(out, plot_file_name(task))
    except InputError as e:
        raise InputError(f"results of task '{shown}': {e}") from None


#: the figures' margins, fixed: what ``tight_layout`` gives these figures with tick labels
#: of up to four digits, without its text measurements (a quarter of the report's time)
TASK_MARGINS = {"left": 0.13, "right": 0.97, "bottom": 0.15, "top": 0.9}
FIG8_MARGINS = {"left": 0.035, "right": 0.992, "bottom": 0.12, "top": 0.87,
                "wspace": 0.2, "hspace": 0.29}


def plot_figures(rows: Iterable[dict], out_dir: str | os.PathLike) -> list[Path]:
    """DIR/task-NN.png for every task in ``rows`` and DIR/fig8.png with the paper's ten
    tasks as panels (2 x 5; a panel without results says so). Returns the files written."""
    rows = list(rows)
    out = Path(out_dir)
    by_task: dict[str, list[dict]] = {}
    for r in rows:
        by_task.setdefault(r["task"], []).append(r)
    tasks = _task_order(by_task)
    for t in tasks:   # every name from the rows checked before anything is drawn
        _plot_path(out, t)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for t in tasks:
        _save_figure(task_figure(t, by_task[t]), out / plot_file_name(t))
        written.append(out / plot_file_name(t))
    _save_figure(fig8_figure(by_task), out / "fig8.png")
    written.append(out / "fig8.png")
    return written


def task_figure(task: str, rows: list[dict]):
    """The figure of one task's curves (``rows``: that task's)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.4))
    ax = fig.add_subplot()
    _draw_panel(ax, task, rows)
    ax.legend(fontsize=7, frameon=False)
    fig.subplots_adjust(**TASK_MARGINS)
    return fig


def fig8_figure(by_task: dict[str, list[dict]]):
    """The paper's Figure 8: the ten tasks' panels (``by_task``: task -> its rows; a
    task outside the ten has no panel, a missing one says "no results")."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    fig = Figure(figsize=(20, 7.5))
    axes = fig.subplots(2, 5).ravel()
    panels = {task_number(t): t for t in by_task if task_number(t) is not None}
    for i, ax in enumerate(axes):
        t = panels.get(i + 1)
        if t is None:
            ax.set_title(f"Task No. {i + 1}", fontsize=10)
            ax.text(0.5, 0.5, "no results", ha="center", va="center",
                    transform=ax.transAxes, color="0.5")
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        _draw_panel(ax, t, by_task[t])
    keys = [(AGENT_LABELS[a], st) for a, st in CURVES] + [("optimal", OPTIMAL_STYLE)]
    fig.legend([Line2D([], [], **st) for _, st in keys], [k for k, _ in keys],
               loc="lower center", ncol=len(keys), frameon=False)
    fig.suptitle("Figure 8: actions per epoch (sliding window of 20, mean over trials)")
    fig.subplots_adjust(**FIG8_MARGINS)
    return fig


def report_paths(rows: list[dict], out_dir: str | os.PathLike,
                 inputs: dict | None = None) -> list[Path]:
    """The files :func:`write_report` would write, checked (rows to report on, names that
    stay in DIR, none of them one of ``inputs``) without touching anything."""
    from lead1.outputs import check_paths

    if not rows:
        raise InputError("no results rows to report on")
    out = Path(out_dir)
    paths = [out / "table.md", out / "fig8.png"]
    paths += [_plot_path(out, t) for t in sorted({r["task"] for r in rows})]
    check_paths(inputs or {}, {f"--out {p}": p for p in paths})
    return paths


def write_report(rows: Iterable[dict], out_dir: str | os.PathLike,
                 inputs: dict | None = None) -> list[Path]:
    """DIR/table.md and the figures, from ``rows``. Returns the files written.

    A file name built from a row (a task's plot) must stay in DIR, and no file written
    may be one of ``inputs`` (name -> path, e.g. the results file read), both checked
    before anything is written."""
    from lead1.outputs import check_writable

    rows = list(rows)
    out = Path(out_dir)
    paths = report_paths(rows, out, inputs)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{out}: cannot make the output directory: {e.strerror}") from None
    for p in paths:
        check_writable(p, p.name)
    write_text_atomic(out / "table.md", verdict_table(rows))
    return [out / "table.md", *plot_figures(rows, out)]


# --- timings --------------------------------------------------------------------------

def read_timings(path: str | os.PathLike) -> list[dict]:
    """The trial timings ``lead1 reproduce`` appends (``{"task", "agent", "trial", "seed",
    "epochs", "seconds"}`` a line); a missing file or a damaged line yields nothing."""
    from lead1.inputs import read_bytes

    p = Path(path)
    if not p.exists():
        return []
    out = []
    for raw in read_bytes(p, "timings").decode("utf-8", "replace").splitlines():
        try:
            t = json.loads(raw)
            if isinstance(t, dict) and isinstance(t.get("seconds"), (int, float)):
                out.append(t)
        except (ValueError, RecursionError):     # a cut line, a huge integer
            continue
    return out


def timing_table(timings: Iterable[dict], rows: Iterable[dict] | None = None) -> str:
    """timings.md: wall seconds per trial, per task and agent (mean and the slowest), and
    the sum over all. Only trials present in ``rows`` count (when given); a trial timed
    twice counts its last timing."""
    present = None if rows is None else {(r["task"], r["agent"], r["trial"], r["seed"])
                                         for r in rows}
    last = {}
    for t in timings:
        key = (t.get("task"), t.get("agent"), t.get("trial"), t.get("seed"))
        if present is None or key in present:
            last[key] = t["seconds"]
    by: dict[tuple[str, str], list[float]] = {}
    for (task, agent, _, _), sec in last.items():
        by.setdefault((task, agent), []).append(sec)
    order = [*MAIN_AGENTS, SHALLOWEST]
    keys = sorted(by, key=lambda k: (task_number(k[0]) or 99, k[0],
                                     order.index(k[1]) if k[1] in order else 9, k[1]))
    out = [f"Wall seconds per trial, in its worker process ({len(last)} trials timed, "
           f"{sum(last.values()):.0f} s of trial time in all).", "",
           "| task | agent | trials | s/trial | slowest |", "|---:|---|---:|---:|---:|"]
    for task, agent in keys:
        v = by[(task, agent)]
        out.append(f"| {_task_cell(task)} | {AGENT_LABELS.get(agent, agent)} | {len(v)} | "
                   f"{sum(v) / len(v):.1f} | {max(v):.1f} |")
    return "\n".join(out) + "\n"
