"""``lead1 reproduce``: every task x agent x trial of the paper, in parallel, resumable.

One *job* is one trial of one agent on one task. Jobs run through an executor
(:mod:`lead1.runs.executors`): worker processes on this machine, or Ray tasks on a cluster; each
worker gets its own SWI-Prolog through the bridge, which starts lazily on the first Prolog
call (the baselines never start it). The parent process is the only writer of
``DIR/results.jsonl`` (and holds ``DIR``'s lock): when a trial finishes, all its epoch rows
are appended in one write, flushed and synced. So a Ctrl-C or a kill loses at most the
trials in flight, and running the same command on the same directory again skips every
finished trial.

A trial is identified by ``(task, agent, trial, seed)``, ``agent`` being the row-set label
(``lead1``, ``lead1-shallowest``, ``adp``, ``qlearning``), and is finished when its rows
hold exactly the epochs 0..N-1. On resume, a cut last line (a write interrupted by a kill)
and the rows of unfinished trials are dropped (:func:`lead1.runs.results.resume`); finished
rows are never touched. No time limit cuts a trial short.

Seeds: trial ``k`` of every task and agent uses seed ``seed + k`` (recorded in every row),
so the agents of a (task, trial) meet the same sequence of worlds, and ``lead1 run TASK
--trials N --seed S`` repeats the same trials.

Nothing here prints: the caller passes ``on_progress`` to show progress.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from lead1.errors import InputError
from lead1.runs.executors import TICK, LocalExecutor
from lead1.runs.jobs import Job, default_jobs, load_task, run_job  # noqa: F401  (re-exported)
from lead1.runs.trial import trial_seed
from lead1.envs.tasks import task_files
from lead1.outputs import check_run_directory, dir_lock
from lead1.runs.report import (SHALLOWEST, read_timings, report_names, timing_table,
                               write_report, write_text_atomic)
from lead1.runs.results import ResultsWriter, read_results, resume

#: row-set label -> (registered agent name, agent params)
RUNS: dict[str, tuple[str, dict]] = {
    "lead1": ("lead1", {"search": "paper"}),
    SHALLOWEST: ("lead1", {"search": "shallowest"}),
    "adp": ("adp", {}),
    "qlearning": ("qlearning", {}),
}
DEFAULT_AGENTS = ("lead1", SHALLOWEST, "adp", "qlearning")
DEFAULT_TASKS = tuple(range(1, 11))
RESULTS = "results.jsonl"
#: wall seconds of every trial run, one JSON object a line (not part of the results)
TIMINGS = "timings.jsonl"


@dataclass
class Outcome:
    """What :func:`reproduce` did."""

    out_dir: Path
    total: int                      # trials planned
    skipped: int                    # of them already finished in the results file
    ran: int                        # finished by this call
    dropped_rows: int               # rows of unfinished trials removed on resume
    cut_line: bool                  # a cut last line was removed on resume
    files: list[Path] = field(default_factory=list)


def parse_agents(text: str) -> list[str]:
    """``"lead1,adp"`` -> ``["lead1", "adp"]``, each a key of :data:`RUNS`."""
    names = [a.strip() for a in text.split(",") if a.strip()]
    if not names:
        raise InputError("--agents: give at least one agent")
    for a in names:
        if a not in RUNS:
            raise InputError(f"--agents: unknown agent '{a}': choose from {', '.join(RUNS)}")
    return list(dict.fromkeys(names))


def parse_tasks(text: str) -> list[str]:
    """``"1,2,8"`` -> ``["1", "2", "8"]`` (task specs: numbers, names or paths)."""
    specs = [t.strip() for t in text.split(",") if t.strip()]
    if not specs:
        raise InputError("--tasks: give at least one task")
    return list(dict.fromkeys(specs))


def plan_jobs(task_specs, agents, trials: int, seed: int = 0,
              epochs: int | None = None) -> list[Job]:
    """Every task x agent x trial, the costliest first (LEAD1, big worlds, many epochs),
    so that parallel workers do not end waiting on one long trial started last."""
    if trials < 1:
        raise InputError(f"--trials must be at least 1, not {trials}")
    if seed < 0:
        raise InputError(f"--seed must be at least 0, not {seed}")
    if epochs is not None and epochs < 1:
        raise InputError(f"--epochs must be at least 1, not {epochs}")
    jobs, cost, names = [], {}, set()
    for spec in task_specs:
        task = load_task(spec)
        if task.name in names:
            raise InputError(f"--tasks: '{spec}' is {task.name}, already listed")
        names.add(task.name)
        n = epochs if epochs is not None else task.epochs
        size = _cells(task)
        for label in agents:
            agent, params = RUNS[label]
            for k in range(trials):
                j = Job(str(spec), task.name, label, agent, tuple(sorted(params.items())),
                        k, trial_seed(seed, k), n, epochs)
                jobs.append(j)
                cost[j] = (100 if agent == "lead1" else 1) * n * size
    jobs.sort(key=lambda j: (-cost[j], j.task, j.label, j.trial))
    return jobs


def _cells(task) -> int:
    w = getattr(task, "world", None)
    for attr in ("size", "shape"):
        v = getattr(w, attr, None)
        if isinstance(v, (tuple, list)) and len(v) == 2:
            return int(v[0]) * int(v[1])
    return 1


# --- timings ------------------------------------------------------------------------

class _Timings:
    """Appends the wall seconds of every trial run to DIR/timings.jsonl."""

    def __init__(self, path: Path):
        self.fh = open(path, "a", encoding="utf-8")

    def add(self, job: Job, seconds: float) -> None:
        t = {"task": job.task, "agent": job.label, "trial": job.trial, "seed": job.seed,
             "epochs": job.epochs, "seconds": round(seconds, 3)}
        self.fh.write(json.dumps(t) + "\n")
        self.fh.flush()

    def close(self) -> None:
        self.fh.close()


@dataclass(frozen=True)
class RunState:
    """What a progress display shows: trials and epochs done of all planned."""

    trials_done: int
    trials_total: int
    epochs_done: int        # of finished trials, plus those of trials in flight
    epochs_total: int
    job: Job | None         # the trial just finished, None for other reports


ProgressFn = Callable[[RunState], None]


def reproduce(out_dir, trials: int = 5, jobs: int | None = None, tasks=DEFAULT_TASKS,
              agents=DEFAULT_AGENTS, epochs: int | None = None, seed: int = 0,
              on_progress: ProgressFn | None = None, report: bool = True,
              executor=None) -> Outcome:
    """Run (or finish) every task x agent x trial into ``out_dir``; then the report.

    ``on_progress(state)`` (a :class:`RunState`) is called once before any trial runs
    (counting the trials already finished as done), after every finished trial, and every
    :data:`TICK` seconds or so while epochs finish. ``executor`` (a
    :mod:`lead1.runs.executors` executor) runs the trials; by default ``jobs`` worker processes
    run them in parallel, and with ``jobs=1`` they run in this process, one after another.
    Writes
    ``out_dir/results.jsonl`` and, when ``report``, ``table.md``, ``task-NN.png`` and
    ``fig8.png`` from all the rows of the results file.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {jobs}")
    executor = LocalExecutor(jobs) if executor is None else executor
    agents = list(agents)
    for a in agents:
        if a not in RUNS:
            raise InputError(f"unknown agent '{a}': choose from {', '.join(RUNS)}")
    planned = plan_jobs([str(t) for t in tasks], agents, trials, seed, epochs)
    # no file it writes may be one of the task files it reads (lead1/outputs.py)
    check_run_directory(task_files([str(t) for t in tasks], "--tasks"), out,
                        [RESULTS, TIMINGS, "timings.md",
                         *report_names(sorted({j.task for j in planned}))])
    with dir_lock(out, "lead1 reproduce"):
        return _reproduce_locked(out, planned, executor, on_progress, report)


def _reproduce_locked(out: Path, planned: list[Job], executor, on_progress, report) -> Outcome:
    """:func:`reproduce` once it holds ``out``'s lock."""
    results = out / RESULTS
    resumed = resume(results, {j.key: j.epochs for j in planned})
    finished = resumed.finished
    todo = [j for j in planned if j.key not in finished]
    total, done = len(planned), len(planned) - len(todo)
    outcome = Outcome(out, total, done, 0, resumed.dropped_rows, resumed.cut_line)
    ep_total = sum(j.epochs for j in planned)
    ep_done = ep_total - sum(j.epochs for j in todo)
    in_flight: dict[tuple, int] = {}
    last_report = [0.0]

    def report_state(job=None, force=False):
        now = time.monotonic()
        if on_progress and (force or now - last_report[0] >= TICK):
            last_report[0] = now
            on_progress(RunState(done, total, ep_done + sum(in_flight.values()), ep_total,
                                 job))

    def on_epochs(key, n):
        if key not in finished:
            in_flight[key] = in_flight.get(key, 0) + n
            report_state()

    report_state(force=True)
    writer, timer = ResultsWriter(results, "a", sync=True), _Timings(out / TIMINGS)
    try:
        for job, rows, seconds in executor.run(todo, on_epochs):
            writer.write(*rows)
            timer.add(job, seconds)
            finished.add(job.key)
            in_flight.pop(job.key, None)
            done += 1
            ep_done += job.epochs
            outcome.ran += 1
            report_state(job, force=True)
    finally:
        writer.close()
        timer.close()
    if report:
        rows = read_results(results)
        outcome.files = [results, *write_report(rows, out)]
        write_text_atomic(out / "timings.md", timing_table(read_timings(out / TIMINGS), rows))
        outcome.files.append(out / "timings.md")
    return outcome
