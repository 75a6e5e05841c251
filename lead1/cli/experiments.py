"""``lead1 reproduce``, ``lead1 sweep`` and ``lead1 plot``: many trials, resumable, and
their report."""
from __future__ import annotations

from pathlib import Path

import click



def _executor_options(f):
    """``--executor local|ray``, ``--address``, ``--retries``: where the trials run
    (lead1.runs.executors)."""
    f = click.option("--retries", type=click.IntRange(min=0), default=None,
                     help="With --executor ray: how many times Ray reruns a trial whose "
                          "worker died [default: 3].")(f)
    f = click.option("--address", default=None, metavar="ADDR",
                     help="With --executor ray: the cluster, 'auto' (the one `ray start` "
                          "runs here), HOST:PORT or ray://HOST:10001 [default: a Ray "
                          "instance started for this run, or RAY_ADDRESS].")(f)
    return click.option("--executor", type=click.Choice(["local", "ray"]), default="local",
                        show_default=True,
                        help="local: worker processes on this machine (--jobs); ray: each "
                             "trial a Ray task (see docs/cluster.md).")(f)


def _print_resumed_run(outcome, seconds: float) -> None:
    """What a resumable run (reproduce, sweep) repaired, ran and skipped."""
    if outcome.cut_line:
        click.echo("resumed: removed a cut last line from results.jsonl", err=True)
    if outcome.dropped_rows:
        click.echo(f"resumed: removed {outcome.dropped_rows} rows of unfinished trials",
                   err=True)
    click.echo(f"{outcome.ran} trials run, {outcome.skipped} already finished, of "
               f"{outcome.total}; {seconds:.1f} s")


@click.command()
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
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Trial k of every task uses seed SEED+k.")
@_executor_options
def reproduce(trials, out_dir, jobs, tasks_, agents, epochs, seed, executor, address,
              retries):
    """Every task x agent x trial: DIR/results.jsonl, DIR/table.md, DIR/*.png (Figure 8).

    Running it again on the same DIR resumes: finished trials are kept and skipped.
    """
    import time

    from lead1.cli.common import Bars
    from lead1.runs import reproduce as rep
    from lead1.runs.executors import make_executor
    from lead1.runs.jobs import default_jobs

    agent_list, task_list = rep.parse_agents(agents), rep.parse_tasks(tasks_)
    n_jobs = jobs or default_jobs()
    runner = make_executor(executor, n_jobs, address, retries)
    t0 = time.monotonic()
    with Bars.for_trials(runner) as bars:  # shown at the first report: once it is planned
        outcome = rep.reproduce(out_dir, trials=trials, jobs=n_jobs, tasks=task_list,
                                agents=agent_list, epochs=epochs, seed=seed,
                                on_progress=bars.show, executor=runner)
    _print_resumed_run(outcome, time.monotonic() - t0)
    click.echo((Path(out_dir) / "table.md").read_text().splitlines()[0])
    for f in outcome.files:
        click.echo(f"wrote {f}")


@click.command("sweep")
@click.argument("spec", metavar="SPEC.toml", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Directory for results.jsonl, summary.md and sweep.png; rerun to resume.")
@click.option("--jobs", type=click.IntRange(min=1), default=None,
              help="With --executor local: parallel worker processes [default: the CPUs "
                   "available].")
@_executor_options
def sweep_cmd(spec, out_dir, jobs, executor, address, retries):
    """Every task x agent setting x trial of the sweep file SPEC.toml (a grid of agent
    parameters, docs/cluster.md): DIR/results.jsonl (the parameters in every row),
    DIR/summary.md (one row per setting) and DIR/sweep.png (ratio against each swept
    parameter). Running it again on the same DIR resumes."""
    import time

    from lead1.cli.common import Bars
    from lead1.runs import sweep
    from lead1.runs.executors import make_executor
    from lead1.runs.jobs import default_jobs

    runner = make_executor(executor, jobs or default_jobs(), address, retries)
    t0 = time.monotonic()
    with Bars.for_trials(runner) as bars:
        outcome = sweep.run_sweep(spec, out_dir, runner, bars.show)
    _print_resumed_run(outcome, time.monotonic() - t0)
    for f in outcome.files:
        click.echo(f"wrote {f}")


@click.command()
@click.argument("results", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Directory for table.md, task-NN.png and fig8.png.")
def plot(results, out_dir):
    """Redraw the verdict table and Figure 8 from any RESULTS file."""
    from lead1.outputs import dir_lock
    from lead1.runs import report
    from lead1.runs.loop import check_out_dir
    from lead1.runs.results import parse_results

    parsed = parse_results(results)
    if parsed.cut:
        click.echo(f"{results}: ignored a cut last line", err=True)
    inputs = {"RESULTS": results}
    report.report_paths(parsed.rows, out_dir, inputs)  # a bad name: said before DIR is made
    with dir_lock(check_out_dir(out_dir), "lead1 plot"):  # not while reproduce writes there
        written = report.write_report(parsed.rows, out_dir, inputs=inputs)
    for f in written:
        click.echo(f"wrote {f}")

