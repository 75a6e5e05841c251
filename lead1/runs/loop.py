"""The one run loop of ``lead1 reproduce`` and ``lead1 sweep``: a plan of trials run into a
results directory, resumable, one command at a time.

A :class:`Plan` is every trial a command asks for: *groups* (a task and an agent setting,
each trial of it running the same epochs) times *trials* (trial ``k`` seeded
``seeds[k]``). Its jobs are generated as they are needed, never listed, so a plan of a
billion trials takes no more memory than a plan of ten, and a SIGTERM stops it at once.
The costliest groups come first (LEAD1, big worlds, many epochs: :attr:`Group.cost`), so
that parallel workers do not end waiting on one long trial started last.

:func:`run_plan` runs a plan into ``DIR``:

- it holds ``DIR``'s lock (:func:`lead1.outputs.dir_lock`) from start to end;
- ``DIR/.lead1.json`` (:data:`MANIFEST`) says what made the directory (``lead1
  reproduce``, or ``lead1 sweep`` and its sweep file): a command of another kind, or a
  sweep of another file, is refused in one line, so that two experiments never pool their
  trials in one results file;
- ``DIR/results.jsonl`` is resumed (:func:`lead1.runs.results.resume`): a cut last line and
  the rows of unfinished trials are dropped, finished trials are skipped;
- the remaining trials run through an executor (:mod:`lead1.runs.executors`); as each one
  finishes, its rows are appended in one synced write and its wall seconds to
  ``DIR/timings.jsonl``, so a kill loses at most the trials in flight;
- the command's report (its table, its plots) is written before the lock is released.

Nothing here prints: ``on_progress`` receives a :class:`RunState` to show.
"""
from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

from lead1.errors import InputError
from lead1.runs.executors import TICK
from lead1.runs.jobs import Job, params_text
from lead1.runs.trial import trial_seed

RESULTS = "results.jsonl"
#: wall seconds of every trial run, one JSON object a line (not part of the results)
TIMINGS = "timings.jsonl"
#: what made a results directory: ``{"made_by": "lead1 reproduce"}`` or
#: ``{"made_by": "lead1 sweep", "sweep_file": "/absolute/path.toml"}``
MANIFEST = ".lead1.json"


# --- the plan -----------------------------------------------------------------------

class TrialSeeds(Sequence):
    """The seeds of ``trials`` trials seeded from ``seed`` (trial k: ``seed + k``,
    :func:`lead1.runs.trial.trial_seed`), computed when asked, never listed."""

    def __init__(self, seed: int, trials: int):
        self.seed, self.trials = seed, trials

    def __len__(self) -> int:
        return self.trials

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(self.trials))]
        if not 0 <= k < self.trials:
            raise IndexError(k)
        return trial_seed(self.seed, k)


@dataclass(frozen=True)
class Group:
    """One task and one agent setting: what all its trials share."""

    task_spec: str          # what load_task accepts: "8", "task08" or a path
    task: str               # the task's name
    label: str              # the rows' "agent": a row-set label or the agent's name
    agent: str              # the registered agent
    params: tuple           # agent parameters, sorted (name, value) pairs
    epochs: int             # epochs of each trial
    epochs_override: int | None
    cells: int              # the world's cells (rows x columns), for the cost

    @property
    def cost(self) -> int:
        """What one trial costs, roughly: LEAD1 learns trees (a hundred times a baseline's
        work per step), and every epoch of a bigger world takes longer."""
        return (100 if self.agent == "lead1" else 1) * self.epochs * self.cells


def task_cells(task) -> int:
    """The cells of a task's world (1 when it has no grid size)."""
    w = getattr(task, "world", None)
    for attr in ("size", "shape"):
        v = getattr(w, attr, None)
        if isinstance(v, (tuple, list)) and len(v) == 2:
            return int(v[0]) * int(v[1])
    return 1


class Plan:
    """Every group x trial, the costliest groups first, trials in order within a group.

    ``record_params``: a sweep's plan, whose rows carry the setting's parameters and
    whose trials are told apart by them (:meth:`row_key`)."""

    def __init__(self, groups: list[Group], seeds: Sequence[int], record_params: bool):
        self.groups = sorted(groups, key=lambda g: (-g.cost, g.task, g.label,
                                                    params_text(g.params)))
        self.seeds = seeds
        self.record_params = record_params
        self._by_key = {self._group_key(g.task, g.label, params_text(g.params)): g
                        for g in self.groups}

    def _group_key(self, task, label, ptext) -> tuple:
        return (task, label, ptext) if self.record_params else (task, label)

    def __len__(self) -> int:
        return len(self.groups) * len(self.seeds)

    def __iter__(self) -> Iterator[Job]:
        for g in self.groups:
            for k in range(len(self.seeds)):
                yield Job(g.task_spec, g.task, g.label, g.agent, g.params, k, self.seeds[k],
                          g.epochs, g.epochs_override, self.record_params)

    @property
    def epochs_total(self) -> int:
        return sum(g.epochs for g in self.groups) * len(self.seeds)

    def row_key(self, row: dict) -> tuple:
        """The trial a results row belongs to, as :attr:`Job.key` names it."""
        base = (row["task"], row["agent"], row["trial"], row["seed"])
        if self.record_params:
            return (*base, params_text(row.get("params", {})))
        return base

    def epochs_of(self, key: tuple) -> int | None:
        """The epochs the planned trial ``key`` must have; None when it is not planned."""
        g = self._by_key.get(self._group_key(key[0], key[1], key[4] if self.record_params
                                             else None))
        k, seed = key[2], key[3]
        if g is None or not 0 <= k < len(self.seeds) or self.seeds[k] != seed:
            return None
        return g.epochs


class _Planned(Mapping):
    """A plan as :func:`lead1.runs.results.resume` reads it (trial key -> epochs), without
    listing it."""

    def __init__(self, plan: Plan):
        self.plan = plan

    def __getitem__(self, key):
        n = self.plan.epochs_of(key)
        if n is None:
            raise KeyError(key)
        return n

    def __iter__(self):
        return (j.key for j in self.plan)

    def __len__(self) -> int:
        return len(self.plan)


class _Remaining:
    """The plan's trials not finished yet, generated as an executor takes them."""

    def __init__(self, plan: Plan, finished: set, count: int):
        self.plan, self.finished, self.count = plan, finished, count

    def __len__(self) -> int:
        return self.count

    def __iter__(self) -> Iterator[Job]:
        return (j for j in self.plan if j.key not in self.finished)


# --- what a run did, and its progress -----------------------------------------------

@dataclass
class Outcome:
    """What :func:`run_plan` did."""

    out_dir: Path
    total: int                      # trials planned
    skipped: int                    # of them already finished in the results file
    ran: int                        # finished by this call
    dropped_rows: int               # rows of unfinished trials removed on resume
    cut_line: bool                  # a cut last line was removed on resume
    files: list[Path] = field(default_factory=list)


@dataclass(frozen=True)
class RunState:
    """What a progress display shows: trials and epochs done of all planned."""

    trials_done: int
    trials_total: int
    epochs_done: int        # of finished trials, plus those of trials in flight
    epochs_total: int
    job: Job | None         # the trial just finished, None for other reports


ProgressFn = Callable[[RunState], None]


# --- the directory: its manifest, its timings -----------------------------------------

def _manifest_text(m: dict) -> str:
    if m.get("sweep_file"):
        return f"{m['made_by']} {m['sweep_file']}"
    return m["made_by"]


def _read_manifest(path: Path) -> dict | None:
    """The manifest at ``path``; None when there is none. A file there that is not one
    is an error: the directory was made by something else."""
    if not path.exists():
        return None
    try:
        if not path.is_file():      # a FIFO would block the open, a device never end
            raise ValueError
        with open(path, "rb") as fh:
            data = json.loads(fh.read(64 * 1024).decode("utf-8"))
        if not isinstance(data, dict) or not isinstance(data.get("made_by"), str) or \
                not isinstance(data.get("sweep_file", ""), str):
            raise ValueError
        return data
    except (OSError, ValueError, RecursionError):
        raise InputError(f"{path}: not a lead1 results directory's manifest (expected a "
                         f"JSON object with \"made_by\"): choose another --out") from None


def _inferred_manifest(out: Path) -> dict | None:
    """What made a results directory written before manifests existed, told by its first
    row: a sweep's rows carry ``params``. None for no rows at all."""
    if not (out / RESULTS).is_file():
        return None
    try:
        with open(out / RESULTS, "rb") as fh:
            first = fh.readline(1024 * 1024)
        row = json.loads(first)
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(row, dict):
        return None
    return {"made_by": "lead1 sweep" if "params" in row else "lead1 reproduce"}


def claim(out: Path, manifest: dict) -> None:
    """Refuse ``out`` when another kind of command, or a sweep of another file, made it;
    else record ``manifest`` there (if not yet). Called holding ``out``'s lock."""
    from lead1.outputs import write_text

    path = out / MANIFEST
    have = _read_manifest(path)
    recorded = have is not None
    if have is None:
        have = _inferred_manifest(out)
    if have is not None and have.get("made_by") != manifest["made_by"]:
        raise InputError(f"--out {out} holds the results of {_manifest_text(have)} "
                         f"({path}): {manifest['made_by']} would add its rows to them: "
                         f"choose another --out")
    if have is not None and have.get("sweep_file", manifest.get("sweep_file")) != \
            manifest.get("sweep_file"):
        raise InputError(f"--out {out} holds the results of {_manifest_text(have)} "
                         f"({path}): a sweep of {manifest['sweep_file']} would pool its "
                         f"trials with them: choose another --out")
    if not recorded:
        write_text(path, json.dumps(manifest) + "\n", "manifest")


class Timings:
    """Appends the wall seconds of every trial run to ``DIR/timings.jsonl``:
    ``{"task", "agent", ["params",] "trial", "seed", "epochs", "seconds"}`` a line."""

    def __init__(self, path: Path):
        self.fh = open(path, "a", encoding="utf-8")

    def add(self, job: Job, seconds: float) -> None:
        t = {"task": job.task, "agent": job.label}
        if job.record_params:
            t["params"] = dict(job.params)
        t.update(trial=job.trial, seed=job.seed, epochs=job.epochs, seconds=round(seconds, 3))
        self.fh.write(json.dumps(t) + "\n")
        self.fh.flush()

    def close(self) -> None:
        self.fh.close()


# --- the loop -----------------------------------------------------------------------

def run_plan(out: Path, plan: Plan, executor, manifest: dict,
             on_progress: ProgressFn | None = None,
             report: Callable[[Path], list[Path]] | None = None) -> Outcome:
    """Run (or finish) ``plan`` into the directory ``out`` through ``executor``.

    ``manifest`` says what is running (see :data:`MANIFEST`); ``report(results file)``,
    called last while the lock is held, writes the command's report and returns the
    files it wrote. ``on_progress(state)`` is called once before any trial runs (the
    trials already finished counted as done), after every finished trial, and every
    :data:`TICK` seconds or so while epochs finish.
    """
    from lead1.outputs import dir_lock
    from lead1.runs.results import ResultsWriter, resume

    with dir_lock(out, manifest["made_by"]):
        claim(out, manifest)
        results = out / RESULTS
        resumed = resume(results, _Planned(plan), key=plan.row_key)
        finished = resumed.finished
        planned_done = [k for k in finished if plan.epochs_of(k) is not None]
        total, done = len(plan), len(planned_done)
        outcome = Outcome(out, total, done, 0, resumed.dropped_rows, resumed.cut_line)
        ep_total = plan.epochs_total
        ep_done = sum(plan.epochs_of(k) for k in planned_done)
        in_flight: dict[tuple, int] = {}
        last_report = [0.0]

        def report_state(job=None, force=False):
            now = time.monotonic()
            if on_progress and (force or now - last_report[0] >= TICK):
                last_report[0] = now
                on_progress(RunState(done, total, ep_done + sum(in_flight.values()),
                                     ep_total, job))

        def on_epochs(key, n):
            if key not in finished:
                in_flight[key] = in_flight.get(key, 0) + n
                report_state()

        report_state(force=True)
        todo = _Remaining(plan, set(finished), total - done)
        writer, timer = ResultsWriter(results, "a", sync=True), Timings(out / TIMINGS)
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
        if report is not None:
            outcome.files = report(results)
    return outcome


def check_out_dir(out_dir) -> Path:
    """``--out`` as a Path: refused when it exists and is not a directory."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    return out
