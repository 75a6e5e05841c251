"""The ``lead1`` command line: thin commands that parse, call and print.

Every command turns a :class:`lead1.errors.Lead1Error` into one message on stderr and exit
status 1; heavy modules (Prolog, matplotlib) are imported inside the commands that need
them, so ``lead1 --help`` starts nothing.
"""
from __future__ import annotations

import functools
import sys

import click

from lead1 import __version__
from lead1.errors import Lead1Error


class _Lead1Group(click.Group):
    """A click group whose commands report Lead1Error as one line, never a traceback."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except Lead1Error as e:
            click.echo(f"lead1: error: {e}", err=True)
            sys.exit(1)
        except KeyboardInterrupt:
            click.echo("lead1: interrupted", err=True)
            sys.exit(130)


@click.group(cls=_Lead1Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="lead1")
def main():
    """LEAD1: learn explicit action definitions in grid worlds and plan with them."""


def _task_argument(f):
    return click.argument("task", metavar="TASK")(f)


# --- worlds and tasks (issue 3) -------------------------------------------------------

# --- world-model learner (issue 4) ----------------------------------------------------

# --- agents and experiments (issues 5-7) ----------------------------------------------

@main.command()
@click.option("--trials", type=click.IntRange(min=1), default=5, show_default=True,
              help="Trials (seeds) per task and agent.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Directory for results.jsonl, table.md and the plots; rerun to resume.")
@click.option("--jobs", type=click.IntRange(min=1), default=None,
              help="Parallel worker processes [default: the CPUs available]; 1 runs "
                   "trials in this process.")
@click.option("--tasks", "tasks_", default="1,2,3,4,5,6,7,8,9,10", show_default=True,
              help="Comma-separated tasks (numbers, names or task files).")
@click.option("--agents", default="lead1,lead1-shallowest,adp,qlearning", show_default=True,
              help="Comma-separated row sets; lead1-shallowest is LEAD1 with "
                   "search=shallowest.")
@click.option("--epochs", type=click.IntRange(min=1), default=None,
              help="Epochs per trial instead of each task's own (for quick runs).")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Trial k of every task uses seed SEED+k.")
def reproduce(trials, out_dir, jobs, tasks_, agents, epochs, seed):
    """Every task x agent x trial: DIR/results.jsonl, DIR/table.md, DIR/*.png (Figure 8).

    Running it again on the same DIR resumes: finished trials are kept and skipped.
    """
    import time
    from pathlib import Path

    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    from lead1 import reproduce as rep

    agent_list, task_list = rep.parse_agents(agents), rep.parse_tasks(tasks_)
    n_jobs = jobs or rep.default_jobs()
    console = Console(stderr=True)
    t0 = time.monotonic()
    with Progress(TextColumn("[bold]reproduce[/] {task.description}"), BarColumn(),
                  MofNCompleteColumn(), TextColumn("trials"), TimeElapsedColumn(),
                  TextColumn("left"), TimeRemainingColumn(), console=console) as bar:
        task_id = None

        def on_progress(done, total, job):
            nonlocal task_id
            if task_id is None:
                task_id = bar.add_task(f"({n_jobs} jobs)", total=total, completed=done)
            else:
                bar.update(task_id, completed=done,
                           description=f"({n_jobs} jobs) last: {job.describe()}")

        outcome = rep.reproduce(out_dir, trials=trials, jobs=n_jobs, tasks=task_list,
                                agents=agent_list, epochs=epochs, seed=seed,
                                on_progress=on_progress)
    took = time.monotonic() - t0
    if outcome.cut_line or outcome.dropped_rows:
        click.echo(f"resumed: removed a cut last line ({outcome.cut_line}) and "
                   f"{outcome.dropped_rows} rows of unfinished trials", err=True)
    click.echo(f"{outcome.ran} trials run, {outcome.skipped} already finished, of "
               f"{outcome.total}; {took:.1f} s")
    click.echo((Path(out_dir) / "table.md").read_text().splitlines()[0])
    for f in outcome.files:
        click.echo(f"wrote {f}")


@main.command()
@click.argument("results", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Directory for table.md, task-NN.png and fig8.png.")
def plot(results, out_dir):
    """Redraw the verdict table and Figure 8 from any RESULTS file."""
    from lead1 import report

    rows, _, cut = report.parse_results(results)
    if cut:
        click.echo(f"{results}: ignored a cut last line", err=True)
    for f in report.write_report(rows, out_dir):
        click.echo(f"wrote {f}")


if __name__ == "__main__":  # pragma: no cover
    main()
