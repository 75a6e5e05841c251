"""One trial to run (:class:`Job`), running it in this process (:func:`run_job`), and how
many run at once by default: what the executors (:mod:`lead1.runs.executors`), the run loop
(:mod:`lead1.runs.loop`), reproduce and sweep share, so that none of them imports another
to get it."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Callable

from lead1.errors import Lead1Error


@dataclass(frozen=True)
class Job:
    """One trial to run: what the worker needs, all of it picklable."""

    task_spec: str          # what load_task accepts: "8", "task08" or a path
    task: str               # the task's name, as the rows carry it
    label: str              # row-set label, written as the rows' "agent"
    agent: str              # registered agent name
    params: tuple           # agent params as sorted (name, value) pairs
    trial: int
    seed: int
    epochs: int             # epochs the trial must have (the task's, or the override)
    epochs_override: int | None = None
    #: a sweep's trial: its rows carry ``params`` and its key names them (:func:`params_text`)
    record_params: bool = False

    @property
    def key(self) -> tuple:
        """``(task, label, trial, seed)``, then the parameters' text for a sweep's trial:
        what :func:`lead1.runs.loop.Plan.row_key` makes of the trial's rows."""
        base = (self.task, self.label, self.trial, self.seed)
        return (*base, params_text(self.params)) if self.record_params else base

    def describe(self) -> str:
        setting = f" ({settings_text(self.params)})" if self.record_params else ""
        return f"{self.task} {self.label}{setting} trial {self.trial} (seed {self.seed})"


def params_text(params) -> str:
    """The canonical JSON of a setting's parameters (pairs or a dict, sorted by name): part
    of a sweep trial's key."""
    return json.dumps(dict(params), sort_keys=True)


def value_text(v) -> str:
    """A parameter value as a sweep file writes it: ``true``, ``0.05``, ``paper``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def settings_text(params) -> str:
    """``"epsilon=0.05, n_e=2"`` (``"defaults"`` for none)."""
    return ", ".join(f"{k}={value_text(v)}" for k, v in params) or "defaults"


def load_task(spec):
    from lead1.envs import tasks

    return tasks.load_task(int(spec) if str(spec).isdigit() else spec)



_TASKS: dict[str, object] = {}  # per process: task spec -> Task


def run_job(job: Job, progress: Callable[[int], None] | None = None) -> list[dict]:
    """Run one trial in this process; its rows, labelled with the job's row-set label (and,
    for a sweep's trial, carrying its parameters). ``progress(1)`` is called after every
    epoch."""
    from lead1.runs import trial as experiment

    task = _TASKS.get(job.task_spec)
    if task is None:
        task = _TASKS[job.task_spec] = load_task(job.task_spec)
    rows = experiment.run_trial(task, job.agent, trial=job.trial, seed=job.seed,
                                epochs=job.epochs_override, params=dict(job.params),
                                progress=progress)
    stamp = {"agent": job.label}
    if job.record_params:
        stamp["params"] = dict(job.params)
    rows = [dict(r, **stamp) for r in rows]
    eps = sorted(r["epoch"] for r in rows)
    if eps != list(range(job.epochs)):
        raise Lead1Error(f"{job.describe()}: run_trial returned epochs {eps[:3]}... "
                         f"({len(eps)} rows), expected 0..{job.epochs - 1}")
    for r in rows:
        if r["trial"] != job.trial or r["seed"] != job.seed or r["task"] != job.task:
            raise Lead1Error(f"{job.describe()}: run_trial returned a row of another trial: "
                             f"{r}")
    return rows


def default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)
