"""``lead1 reproduce``: every task x agent x trial of the paper, in parallel, resumable.

One *job* is one trial of one agent on one task. Jobs run through an executor
(:mod:`lead1.runs.executors`): worker processes on this machine, or Ray tasks on a cluster; each
worker gets its own SWI-Prolog through the bridge, which starts lazily on the first Prolog
call (the baselines never start it). The parent process is the only writer of
``DIR/results.jsonl`` (and holds ``DIR``'s lock): when a trial finishes, all its epoch rows
are appended in one write, flushed and synced. So a Ctrl-C or a kill loses at most the
trials in flight, and running the same command on the same directory again skips every
finished trial. ``DIR/.lead1.json`` marks the directory as a reproduce's: a sweep into it
is refused. The loop is :func:`lead1.runs.loop.run_plan`, the one ``lead1 sweep`` runs.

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

from lead1.errors import InputError
from lead1.runs.executors import LocalExecutor
from lead1.runs.jobs import Job, default_jobs, load_task, run_job  # noqa: F401  (re-exported)
from lead1.envs.tasks import task_files
from lead1.outputs import check_run_directory
from lead1.runs.loop import (MANIFEST, RESULTS, TIMINGS, Group, Outcome, Plan,  # noqa: F401
                             ProgressFn, RunState, TrialSeeds, check_out_dir, run_plan,
                             task_cells)
from lead1.runs.report import (SHALLOWEST, read_timings, report_names, timing_table,
                               write_report, write_text_atomic)
from lead1.runs.results import read_results

#: row-set label -> (registered agent name, agent params)
RUNS: dict[str, tuple[str, dict]] = {
    "lead1": ("lead1", {"search": "paper"}),
    SHALLOWEST: ("lead1", {"search": "shallowest"}),
    "adp": ("adp", {}),
    "qlearning": ("qlearning", {}),
}
DEFAULT_AGENTS = ("lead1", SHALLOWEST, "adp", "qlearning")
DEFAULT_TASKS = tuple(range(1, 11))
#: what DIR/.lead1.json records of a reproduce directory (lead1.runs.loop.MANIFEST)
MADE_BY = {"made_by": "lead1 reproduce"}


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
              epochs: int | None = None) -> Plan:
    """Every task x agent x trial (a :class:`lead1.runs.loop.Plan`: generated as it is
    run, the costliest first)."""
    if trials < 1:
        raise InputError(f"--trials must be at least 1, not {trials}")
    if seed < 0:
        raise InputError(f"--seed must be at least 0, not {seed}")
    if epochs is not None and epochs < 1:
        raise InputError(f"--epochs must be at least 1, not {epochs}")
    groups, names = [], set()
    for spec in task_specs:
        task = load_task(spec)
        if task.name in names:
            raise InputError(f"--tasks: '{spec}' is {task.name}, already listed")
        names.add(task.name)
        n = epochs if epochs is not None else task.epochs
        for label in agents:
            agent, params = RUNS[label]
            groups.append(Group(str(spec), task.name, label, agent,
                                tuple(sorted(params.items())), n, epochs, task_cells(task)))
    return Plan(groups, TrialSeeds(seed, trials), record_params=False)


def reproduce(out_dir, trials: int = 5, jobs: int | None = None, tasks=DEFAULT_TASKS,
              agents=DEFAULT_AGENTS, epochs: int | None = None, seed: int = 0,
              on_progress: ProgressFn | None = None, report: bool = True,
              executor=None) -> Outcome:
    """Run (or finish) every task x agent x trial into ``out_dir``; then the report.

    ``on_progress(state)`` (a :class:`RunState`) is called once before any trial runs
    (counting the trials already finished as done), after every finished trial, and every
    :data:`lead1.runs.executors.TICK` seconds or so while epochs finish. ``executor`` (a
    :mod:`lead1.runs.executors` executor) runs the trials; by default ``jobs`` worker
    processes run them in parallel, and with ``jobs=1`` they run in this process, one after
    another. Writes ``out_dir/results.jsonl`` and, when ``report``, ``table.md``,
    ``task-NN.png``, ``fig8.png`` and ``timings.md`` from all the rows of the results file.
    The loop itself (lock, manifest, resume, timings): :func:`lead1.runs.loop.run_plan`.
    """
    out = check_out_dir(out_dir)
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {jobs}")
    executor = LocalExecutor(jobs) if executor is None else executor
    agents = list(agents)
    for a in agents:
        if a not in RUNS:
            raise InputError(f"unknown agent '{a}': choose from {', '.join(RUNS)}")
    plan = plan_jobs([str(t) for t in tasks], agents, trials, seed, epochs)
    # no file it writes may be one of the task files it reads (lead1/outputs.py)
    check_run_directory(task_files([str(t) for t in tasks], "--tasks"), out,
                        [RESULTS, TIMINGS, "timings.md", MANIFEST,
                         *report_names(sorted({g.task for g in plan.groups}))])
    return run_plan(out, plan, executor, MADE_BY, on_progress,
                    _write_report if report else None)


def _write_report(results) -> list:
    """table.md, the figures and timings.md, from every row of ``results``."""
    out = results.parent
    rows = read_results(results)
    files = [results, *write_report(rows, out)]
    write_text_atomic(out / "timings.md", timing_table(read_timings(out / TIMINGS), rows))
    return [*files, out / "timings.md"]
