"""``lead1 sweep SPEC.toml``: a grid of agent parameters over tasks and seeds, resumable.

A sweep file (TOML)::

    tasks = [1, 8]          # numbers, names, or task files (relative to the sweep file)
    trials = 3              # trials per setting; trial k uses seed SEED+k (default 1)
    seed = 0                # default 0
    # seeds = [0, 7, 9]     # or the seeds themselves: trial k uses seeds[k]
    epochs = 40             # optional: epochs per trial instead of each task's own

    [agents.lead1]          # an agent (lead1, adp, qlearning) and its grid:
    p_rnd = [0.0, 0.05, 0.2]    # a list is swept,
    max_depth = [2, 3]
    search = "paper"            # a single value is fixed

    [agents.adp]
    epsilon = [0.05, 0.1]

    [agents.qlearning]      # an empty table: the agent with its defaults

(``agents = ["adp", "qlearning"]``, a list of names, runs each with its defaults.) The
parameters are the fields of the agents' parameter dataclasses
(:class:`lead1.agents.lead1.Lead1Config`, :class:`~lead1.agents.adp.ADPParams`,
:class:`~lead1.agents.qlearning.QLearningParams`). A *setting* is one agent with one value
of each of its parameters; every task x setting x trial is one trial, run by an executor
(:mod:`lead1.runs.executors`: this machine's pool or a Ray cluster). Tasks only: a sweep over
Gymnasium environment ids is not supported yet.

``DIR`` receives:

- ``results.jsonl``: one row per epoch, as ``lead1 reproduce`` writes them plus the
  setting's parameters: ``{"task", "agent", "trial", "seed", "epoch", "actions",
  "optimal", "reached", "params": {"max_depth": 2, "p_rnd": 0.0, ...}}`` (the parameters
  given in the sweep file, by name, with the agent's types: ``p_rnd = 0`` is ``0.0``).
  Appended a whole trial at a time by this process only, as ``lead1 reproduce`` does: a
  kill loses the trials in flight, and running the same command again runs only the
  trials not finished (a trial is ``(task, agent, trial, seed, params)``).
- ``timings.jsonl``: the wall seconds of every trial run.
- ``summary.md``: one row per task and setting: the last 50 epochs of its trials pooled
  as the verdict pools them (``docs/reconstruction.md#tasks-and-verdicts``): mean actions
  and mean optimal per epoch, their ratio, solved or not, the mean of the trials' own
  ratios, and the trials' seconds.
- ``sweep.png``: the pooled ratio against each swept parameter (one panel each, one line
  per task and agent, pooled over the other parameters' values), when one is swept.

A bad sweep file is one error line naming the file and the field.
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from lead1.errors import InputError, where
from lead1.runs.jobs import Job
from lead1.runs.reproduce import RunState
from lead1.runs.results import (LAST_EPOCHS, SOLVED_RATIO, ResultsWriter, parse_results, resume,
                           summarize, summarize_trials, trial_key)

RESULTS = "results.jsonl"
TIMINGS = "timings.jsonl"
SUMMARY = "summary.md"
PLOT = "sweep.png"
AGENTS = ("lead1", "adp", "qlearning")
_TOP = ("tasks", "trials", "seed", "seeds", "epochs", "agents")


# --- the sweep file -------------------------------------------------------------------

@dataclass(frozen=True)
class Setting:
    """One agent and one value of each parameter the sweep file names."""

    agent: str
    params: tuple           # sorted (name, value) pairs

    def text(self) -> str:
        return ", ".join(f"{k}={_fmt(v)}" for k, v in self.params) or "defaults"


@dataclass
class Sweep:
    path: Path
    tasks: list[tuple[str, object]]         # (spec as the jobs carry it, Task)
    seeds: list[int]                        # the seed of trial k
    epochs: int | None
    settings: list[Setting]
    swept: dict[str, list]                  # parameter -> its values, where > 1 value


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _type(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(v), type(v).__name__)


def _params_class(agent: str):
    from lead1.agents.base import agent_class

    return agent_class(agent).Params


def _typed(agent: str, params: dict) -> dict:
    """``params`` as the agent reads them (its types), or the agent's InputError."""
    from lead1.agents.params import make_params

    made = make_params(_params_class(agent), params, agent)
    return {k: getattr(made, k) for k in params}


class _Checker:
    def __init__(self, path: Path):
        self.path = path

    def fail(self, field: str, msg: str):
        raise InputError(f"{where(self.path, field=field)}: {msg}")

    def count(self, data, key, minimum, default):
        v = data.get(key, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            self.fail(key, f"must be an integer >= {minimum}, not {_type(v)} {v!r}")
        return v

    def tasks(self, data) -> list[tuple[str, object]]:
        from lead1.envs.tasks import load_task

        v = data.get("tasks")
        if v is None:
            self.fail("tasks", "missing (a list of tasks: numbers, names or task files)")
        if not isinstance(v, list) or not v:
            self.fail("tasks", f"must be a non-empty array of tasks, not {_type(v)} {v!r}")
        out, names = [], {}
        for i, t in enumerate(v):
            f = f"tasks[{i}]"
            if isinstance(t, bool) or not isinstance(t, (int, str)):
                self.fail(f, f"must be a task number, name or file, not {_type(t)} {t!r}")
            spec = str(t)
            if isinstance(t, str) and (t.endswith(".toml") or "/" in t):
                spec = str((self.path.parent / t).resolve())
            try:
                task = load_task(int(spec) if spec.isdigit() else spec)
            except InputError as e:
                self.fail(f, str(e))
            if task.name in names:
                self.fail(f, f"{t!r} is {task.name}, already tasks[{names[task.name]}]")
            names[task.name] = i
            out.append((spec, task))
        return out

    def seeds(self, data) -> list[int]:
        from lead1.runs.trial import trial_seed

        if "seeds" not in data:
            trials = self.count(data, "trials", 1, 1)
            seed = self.count(data, "seed", 0, 0)
            return [trial_seed(seed, k) for k in range(trials)]
        for k in ("trials", "seed"):
            if k in data:
                self.fail(k, "give either seeds = [...] or trials and seed, not both")
        v = data["seeds"]
        if not isinstance(v, list) or not v:
            self.fail("seeds", f"must be a non-empty array of seeds, not {_type(v)} {v!r}")
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, int) or x < 0:
                self.fail(f"seeds[{i}]", f"must be an integer >= 0, not {_type(x)} {x!r}")
            if x in v[:i]:
                self.fail(f"seeds[{i}]", f"{x} is listed twice")
        return list(v)

    def agents(self, data) -> tuple[list[Setting], dict[str, list]]:
        v = data.get("agents")
        if isinstance(v, list):  # names only: each agent with its defaults
            names = {}
            for i, a in enumerate(v):
                if not isinstance(a, str):
                    self.fail(f"agents[{i}]", f"must be an agent name, not {_type(a)} {a!r}")
                if a in names:
                    self.fail(f"agents[{i}]", f"{a!r} is listed twice")
                names[a] = {}
            v = names
        if v is None:
            self.fail("agents", "missing (a table [agents.NAME] per agent, NAME one of "
                                f"{', '.join(AGENTS)})")
        if not isinstance(v, dict) or not v:
            self.fail("agents", f"must be tables [agents.NAME], NAME one of {', '.join(AGENTS)}")
        settings, swept = [], {}
        for agent, grid in v.items():
            if agent not in AGENTS:
                self.fail(f"agents.{agent}", f"unknown agent (expected one of: "
                                             f"{', '.join(AGENTS)})")
            if not isinstance(grid, dict):
                self.fail(f"agents.{agent}", f"must be a table of parameters, not {_type(grid)}")
            names = [f.name for f in dataclasses.fields(_params_class(agent))]
            axes = []
            for key in sorted(grid):
                f = f"agents.{agent}.{key}"
                if key not in names:
                    self.fail(f, f"unknown parameter of {agent} (parameters: {', '.join(names)})")
                raw = grid[key]
                values = raw if isinstance(raw, list) else [raw]
                if isinstance(raw, list) and not raw:
                    self.fail(f, "an empty array: give one value, or several to sweep")
                typed = []
                for i, x in enumerate(values):
                    fx = f"{f}[{i}]" if isinstance(raw, list) else f
                    if isinstance(x, (list, dict)):
                        self.fail(fx, f"must be a value, not {_type(x)}")
                    try:
                        t = _typed(agent, {key: x})[key]
                    except InputError as e:
                        self.fail(fx, str(e).removeprefix(f"{agent}: "))
                    if t in typed:
                        self.fail(fx, f"{x!r} is listed twice")
                    typed.append(t)
                axes.append([(key, t) for t in typed])
                if len(typed) > 1:
                    seen = swept.setdefault(key, [])
                    seen += [t for t in typed if t not in seen]
            for combo in itertools.product(*axes):
                try:
                    _typed(agent, dict(combo))  # checks between parameters, if any
                except InputError as e:
                    self.fail(f"agents.{agent}", str(e))
                settings.append(Setting(agent, tuple(combo)))
        return settings, swept


def load_sweep(path) -> Sweep:
    """Read and check a sweep file; one InputError naming the file and field if bad."""
    from lead1.inputs import read_toml

    path = Path(path)
    data = read_toml(path, "sweep")   # bounded, regular files only; one line if bad
    c = _Checker(path)
    for k in data:
        if k in ("env", "envs"):
            c.fail(k, "lead1 sweep runs tasks only (no Gymnasium environments yet): "
                      "use tasks = [...]")
        if k not in _TOP:
            c.fail(k, f"unknown field (expected one of: {', '.join(_TOP)})")
    tasks = c.tasks(data)
    seeds = c.seeds(data)
    epochs = c.count(data, "epochs", 1, None)
    settings, swept = c.agents(data)
    return Sweep(path, tasks, seeds, epochs, settings, swept)


# --- jobs and rows ----------------------------------------------------------------------

def params_text(params) -> str:
    """The canonical JSON of a setting's parameters (sorted by name): part of a trial's key."""
    return json.dumps(dict(params), sort_keys=True)


@dataclass(frozen=True)
class SweepJob(Job):
    """A trial of one setting: a :class:`~lead1.runs.jobs.Job` whose key names the
    setting's parameters too (:func:`row_key`)."""

    @property
    def key(self) -> tuple:
        return (self.task, self.agent, self.trial, self.seed, params_text(self.params))

    def describe(self) -> str:
        return (f"{self.task} {self.agent} ({Setting(self.agent, self.params).text()}) "
                f"trial {self.trial} (seed {self.seed})")


def plan(sweep: Sweep) -> list[SweepJob]:
    """Every task x setting x trial, the costliest first (LEAD1, big worlds, many epochs)."""
    jobs, cost = [], {}
    for spec, task in sweep.tasks:
        n = sweep.epochs if sweep.epochs is not None else task.epochs
        h, w = task.world.size
        for s in sweep.settings:
            for k, seed in enumerate(sweep.seeds):
                j = SweepJob(spec, task.name, s.agent, s.agent, s.params, k, seed, n,
                             sweep.epochs)
                jobs.append(j)
                cost[j] = (100 if s.agent == "lead1" else 1) * n * h * w
    jobs.sort(key=lambda j: (-cost[j], j.task, j.agent, params_text(j.params), j.trial))
    return jobs


def row_key(row: dict) -> tuple:
    """A sweep row's trial: its :func:`lead1.runs.results.trial_key`, then its parameters."""
    return (*trial_key(row), params_text(row.get("params", {}).items()))


def read_rows(path) -> tuple[list[dict], bool]:
    """The rows of a sweep results file (:func:`lead1.runs.results.parse_results`) and whether
    its last line was cut (left out)."""
    parsed = parse_results(path)
    return parsed.rows, parsed.cut


# --- running ----------------------------------------------------------------------------

@dataclass
class Outcome:
    out_dir: Path
    total: int
    skipped: int
    ran: int
    dropped_rows: int
    cut_line: bool
    files: list[Path] = field(default_factory=list)


def run_sweep(spec_path, out_dir, executor=None,
              on_progress: Callable[[RunState], None] | None = None) -> Outcome:
    """Run (or finish) the sweep ``spec_path`` into ``out_dir``, then write its summary and
    plot from all the rows there. ``executor``: a :mod:`lead1.runs.executors` executor (default:
    the local pool on every CPU). ``on_progress`` as :func:`lead1.runs.reproduce.reproduce`'s."""
    from lead1.runs.executors import LocalExecutor
    from lead1.envs.tasks import task_files
    from lead1.outputs import check_run_directory, dir_lock
    from lead1.runs.jobs import default_jobs

    sweep = load_sweep(spec_path)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    check_run_directory({"SPEC": sweep.path, **task_files([s for s, _ in sweep.tasks],
                                                          "SPEC's task")},
                        out, (RESULTS, TIMINGS, SUMMARY, PLOT))
    executor = executor or LocalExecutor(default_jobs())
    jobs = plan(sweep)
    with dir_lock(out, "lead1 sweep"):
        results = out / RESULTS
        resumed = resume(results, {j.key: j.epochs for j in jobs}, key=row_key)
        todo = [j for j in jobs if j.key not in resumed.finished]
        outcome = Outcome(out, len(jobs), len(jobs) - len(todo), 0, resumed.dropped_rows,
                          resumed.cut_line)
        ep_total = sum(j.epochs for j in jobs)
        state = {"done": outcome.skipped, "ep": ep_total - sum(j.epochs for j in todo)}
        in_flight: dict[tuple, int] = {}
        last = [0.0]

        def report(job=None, force=False):
            now = time.monotonic()
            if on_progress and (force or now - last[0] >= 0.2):
                last[0] = now
                on_progress(RunState(state["done"], len(jobs),
                                     state["ep"] + sum(in_flight.values()), ep_total, job))

        def on_epochs(key, n):
            in_flight[key] = in_flight.get(key, 0) + n
            report()

        report(force=True)
        with ResultsWriter(results, "a", sync=True) as fh, \
                open(out / TIMINGS, "a", encoding="utf-8") as th:
            for job, rows, seconds in executor.run(todo, on_epochs):
                params = dict(job.params)
                fh.write(*(dict(r, params=params) for r in rows))
                th.write(json.dumps({"task": job.task, "agent": job.agent, "params": params,
                                     "trial": job.trial, "seed": job.seed,
                                     "epochs": job.epochs, "seconds": round(seconds, 3)})
                         + "\n")
                th.flush()
                in_flight.pop(job.key, None)
                state["done"] += 1
                state["ep"] += job.epochs
                outcome.ran += 1
                report(job, force=True)
        rows, _ = read_rows(results)
        seconds = _read_seconds(out / TIMINGS)
        outcome.files = [results, out / TIMINGS, write_summary(rows, seconds, out / SUMMARY)]
        png = write_plot(rows, sweep.swept, out / PLOT)
        if png is not None:
            outcome.files.append(png)
    return outcome


def _read_seconds(path: Path) -> dict[tuple, float]:
    """Trial key -> its seconds (the last run of it recorded)."""
    out = {}
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                t = json.loads(line)
                out[row_key(t)] = float(t["seconds"])
            except (ValueError, KeyError, TypeError, AttributeError):
                continue  # a cut line: its trial's seconds are unknown
    return out


# --- summary and plot -------------------------------------------------------------------

def _groups(rows) -> dict[tuple, dict[tuple, list[dict]]]:
    """(task, agent, params json) -> trial key -> rows."""
    out: dict[tuple, dict[tuple, list[dict]]] = {}
    for r in rows:
        k = row_key(r)
        out.setdefault((k[0], k[1], k[4]), {}).setdefault(k, []).append(r)
    return out


def _pooled(trials: list[list[dict]]) -> dict:
    """The verdict's pooling (:func:`lead1.runs.results.summarize`) of these trials' rows, and
    the mean of the trials' own ratios (:func:`lead1.runs.results.summarize_trials`)."""
    flat = [dict(r, agent="x", trial=i, seed=0) for i, rs in enumerate(trials) for r in rs]
    (pooled,) = summarize(flat).values()
    own = [t.ratio for t in summarize_trials(flat)]
    mean_own = None if any(x is None for x in own) else sum(own) / len(own)
    return {"actions": pooled.actions_pooled, "optimal": pooled.optimal_mean,
            "ratio": pooled.ratio, "solved": pooled.solved, "mean_trial_ratio": mean_own}


def summary_rows(rows, seconds: dict[tuple, float]) -> list[dict]:
    """One entry per task and setting, sorted by task, agent and parameters."""
    out = []
    for (task, agent, ptext), trials in sorted(_groups(rows).items()):
        p = _pooled(list(trials.values()))
        secs = [seconds[k] for k in trials if k in seconds]
        out.append({"task": task, "agent": agent, "params": json.loads(ptext),
                    "trials": len(trials), "actions": p["actions"], "optimal": p["optimal"],
                    "ratio": p["ratio"], "solved": p["solved"],
                    "mean_trial_ratio": p["mean_trial_ratio"],
                    "seconds": sum(secs) if len(secs) == len(trials) else None})
    return out


def summary_table(rows, seconds: dict[tuple, float]) -> str:
    entries = summary_rows(rows, seconds)
    names = sorted({k for e in entries for k in e["params"]})
    head = (["task", "agent", *names, "trials", "mean actions", "mean optimal", "ratio",
             "verdict", "mean trial ratio", "seconds"])
    lines = [f"Sweep: the last {LAST_EPOCHS} epochs of every trial pooled; solved when the "
             f"ratio of mean actions to mean optimal is at most {SOLVED_RATIO:g}.", "",
             "| " + " | ".join(head) + " |",
             "|" + "|".join("---" if h in ("task", "agent", "verdict", *names) else "---:"
                            for h in head) + "|"]
    for e in entries:
        cells = [e["task"], e["agent"],
                 *(_fmt(e["params"][n]) if n in e["params"] else "" for n in names),
                 str(e["trials"]), f"{e['actions']:.2f}", f"{e['optimal']:.2f}",
                 f"{e['ratio']:.2f}", "solved" if e["solved"] else "not solved",
                 f"{e['mean_trial_ratio']:.2f}",
                 "?" if e["seconds"] is None else f"{e['seconds']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(rows, seconds, path: Path) -> Path:
    from lead1.outputs import write_text

    write_text(path, summary_table(rows, seconds), "summary")
    return path


def write_plot(rows, swept: dict[str, list], path: Path) -> Path | None:
    """The pooled ratio against each swept parameter; None (nothing written) when the
    sweep varies no parameter."""
    from lead1.outputs import whole_path

    if not swept:
        return None
    from matplotlib.figure import Figure

    names = sorted(swept)
    fig = Figure(figsize=(4.2 * len(names), 3.4), layout="constrained")
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    lines = sorted({(r["task"], r["agent"]) for r in rows})
    for ax, name in zip(axes, names):
        values = sorted(swept[name], key=lambda v: (isinstance(v, str), v))
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        xs = values if numeric else list(range(len(values)))
        for task, agent in lines:
            ys = []
            for v in values:
                trials: dict[tuple, list[dict]] = {}
                for r in rows:
                    if (r["task"], r["agent"]) == (task, agent) and r["params"].get(name) == v:
                        trials.setdefault(row_key(r), []).append(r)
                ys.append(_pooled(list(trials.values()))["ratio"] if trials else math.nan)
            if not all(math.isnan(y) for y in ys):
                ax.plot(xs, ys, marker="o", label=f"{task} {agent}")
        ax.axhline(SOLVED_RATIO, color="grey", linestyle=":", linewidth=0.9)
        if not numeric:
            ax.set_xticks(xs, [_fmt(v) for v in values])
        ax.set_xlabel(name)
        ax.set_ylabel("actions / optimal (last epochs)")
        ax.legend(fontsize="small")
    with whole_path(path, "plot") as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    return path
