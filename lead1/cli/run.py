"""``lead1 run``: trials of an agent on a task or a Gymnasium env."""
from __future__ import annotations


import click

from lead1.cli.common import print_table, short_int
from lead1.model.orders import SEARCHES


def _run_with_progress(task_spec, agent_name, trials, epochs, seed, out, params, **options):
    """``experiment.run_trials`` with a progress bar on stderr, then the summary table."""
    from rich.markup import escape

    from lead1.cli.common import Bars
    from lead1.runs import trial as experiment
    from lead1.envs.tasks import load_task

    env_id, record = options.pop("env_id", None), options.pop("record", None)
    if env_id is None:
        from lead1.envs.tasks import task_file

        t = load_task(task_spec)
        options["inputs"] = {"TASK": task_file(task_spec)}   # no output may name it
    else:
        from lead1.envs.registration import env_task

        t = env_task(env_id, epochs)
    if record is not None:                  # (DIR, epochs spec): checked before any run
        from lead1.envs.record import Recording, parse_epochs

        record = Recording(record[0], parse_epochs(record[1], epochs or t.epochs))
    # started once the first agent is built: bad parameters show no bar
    with Bars([("epochs", f"[bold]{escape(agent_name)}[/] on {escape(t.name)}", "epochs",
                True)], terminal_only=True) as bar:
        rows = experiment.run_trials(t, agent_name, trials, epochs, seed, out, params,
                                     on_start=lambda total: bar.start(epochs=total),
                                     progress=lambda n: bar.advance("epochs", n),
                                     env_id=env_id, record=record, **options)
    from lead1.envs.defaults import env_criterion

    _print_summary(rows, agent_name, env_id or t.name, env_criterion(env_id))
    if out:
        click.echo(f"wrote {len(rows)} rows to {out}")
    for f in record.written if record is not None else ():
        click.echo(f"wrote {f}")
    return rows


def _print_summary(rows, agent_name, task_name, criterion=None):
    """The table of ``lead1 run``: each trial, then all pooled with the verdict of
    ``criterion`` (a :class:`lead1.runs.results.Criterion`; the paper's by default); for
    rows without optimal lengths, the success rate instead of the ratio (no verdict).
    Where the criterion asks a success rate, each row shows it beside the ratio."""
    from rich import box
    from rich.table import Table

    from lead1.runs import results

    criterion = criterion or results.PAPER_CRITERION
    last = results.LAST_EPOCHS
    table = Table(title=f"{agent_name} on {task_name}: the last {last} epochs of each trial",
                  box=box.SIMPLE_HEAD)
    (pooled,) = results.summarize(rows, last).values()
    known = pooled.ratio is not None
    with_success = not known or criterion.min_success > 0
    heads = ["trial", "seed", "reached", "mean actions"]
    heads += ["mean optimal", "ratio"] if known else []
    heads += ["success"] if with_success else []
    for h in heads:
        table.add_column(h, justify="right")
    for st in results.summarize_trials(rows, last):
        cells = [str(st.trial), short_int(st.seed), f"{st.reached}/{st.epochs}",
                 f"{st.actions_mean:.2f}"]
        cells += [f"{st.optimal_mean:.2f}", f"{st.ratio:.2f}"] if known else []
        cells += [f"{st.success:.0%}"] if with_success else []
        table.add_row(*cells)
    if known:
        verdict = "solved" if criterion.holds(pooled.ratio, pooled.success) else "not solved"
        cells = ["all", "", "", f"{pooled.actions_pooled:.2f}", f"{pooled.optimal_mean:.2f}"]
        if with_success:
            cells += [f"{pooled.ratio:.2f}", f"{pooled.success:.0%} {verdict}"]
        else:
            cells += [f"{pooled.ratio:.2f} {verdict}"]
        table.add_row(*cells, style="bold")
    else:
        table.add_row("all", "", "", f"{pooled.actions_pooled:.2f}",
                      f"{pooled.success:.0%} (no optimal lengths: no verdict)", style="bold")
    print_table(table, width=100)
    if known and with_success:
        click.echo(f"solved: {criterion.describe()} over the last {last} epochs, pooled")


@click.command("run")
@click.argument("task", metavar="[TASK]", required=False)
@click.option("--env", "env_id", default=None, metavar="ID",
              help="Run a registered Gymnasium id instead of TASK (e.g. lead1/Task02-v0; "
                   "any id an adapter knows).")
@click.option("--agent", "agent_name", default="lead1", show_default=True,
              help="lead1, qlearning, adp, or (extra 'deep') ppo, dqn.")
@click.option("--trials", type=click.IntRange(min=1), default=1, show_default=True,
              help="Trials; trial k uses seed SEED+k.")
@click.option("--epochs", type=click.IntRange(min=1), default=None,
              help="Epochs per trial [default: the task's].")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of trial 0 (the environment's and the agent's randomness).")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Results file (JSON Lines, one row per epoch; overwritten).")
@click.option("--param", "params", multiple=True, metavar="KEY=VALUE",
              help="An agent hyperparameter, e.g. --param epsilon=0.05 (repeatable); it "
                   "overrides the defaults of the env's kind (below).")
@click.option("--search", type=click.Choice(SEARCHES), default=None,
              help="LEAD1's tree search order [default: paper; relative on MiniGrid and "
                   "BabyAI]; relative: laws shared by cells, nearest the agent first "
                   "(docs/minigrid.md).")
@click.option("--model-in", type=click.Path(dir_okay=False, exists=True), default=None,
              help="LEAD1: start from this model file (trees, goal test, and the experience "
                   "saved beside it).")
@click.option("--model-out", type=click.Path(dir_okay=False), default=None,
              help="LEAD1: write the learned model here after the run (the last trial's).")
@click.option("--trace", type=click.Path(dir_okay=False), default=None,
              help="LEAD1: write a JSON line per step (action, plan, predicted vs actual "
                   "percept, trees rebuilt and why).")
@click.option("--record", "record_dir", type=click.Path(file_okay=False), default=None,
              help="Write an animated GIF of chosen epochs of every trial into this "
                   "directory (LEAD1's plan and mispredicted cells drawn).")
@click.option("--view", type=click.Choice(["full", "native"]), default="full",
              show_default=True,
              help="MiniGrid: full (the whole world, agent-centred, from the env's state) "
                   "or native (MiniGrid's own 7x7 observation only; LEAD1 builds its own "
                   "map, docs/minigrid.md#the-native-view).")
@click.option("--record-epochs", default=None,
              help="The epochs --record draws: numbers from 0, or 'last', comma-separated "
                   "[default: 0,last].")
def run(task, env_id, agent_name, trials, epochs, seed, out, params, search, model_in,
        model_out, trace, record_dir, record_epochs, view):
    # (the docstring's {minigrid} is filled in below, from lead1/envs/defaults.py)
    """Run an agent (--agent) on TASK (or --env ID) for some trials; write the results,
    print a summary.

    The summary pools the last 50 epochs of every trial: SOLVED when their actions sum to
    at most 1.5 times their optimal lengths (docs/reconstruction.md#tasks-and-verdicts);
    on a MiniGrid or BabyAI id, as the suite benchmark judges, when at least 95% of
    them reached the goal and their actions sum to at most 1.2 times their optimal
    lengths (a failure there ends an episode early). For an env without optimal lengths
    it gives the success rate instead.

    Defaults by kind of env: the paper's tasks (TASK, a task file, lead1/TaskNN-v0) run
    LEAD1 with the paper's defaults; a MiniGrid or BabyAI id (--env) with {minigrid}
    ({native} with --view native; lead1/envs/defaults.py, docs/minigrid.md). --param
    and --search override either.
    """
    from lead1.agents.base import agent_class
    from lead1.agents.params import merge_option, parse_assignments
    from lead1.errors import InputError

    agent_class(agent_name)  # an unknown agent is an error before anything runs
    if (task is None) == (env_id is None):
        raise InputError("run: give a TASK or --env ID (one of them)")
    if record_epochs is not None and record_dir is None:
        raise InputError("--record-epochs: only with --record DIR (the epochs it draws)")
    record_epochs = "0,last" if record_epochs is None else record_epochs
    where = {"env_id": env_id,
             "record": None if record_dir is None else (record_dir, record_epochs)}
    if view != "full":
        where["view"] = view
    agent_params = parse_assignments(params)
    if agent_name != "lead1":
        lead1_only = {"--search": search, "--model-in": model_in, "--model-out": model_out,
                      "--trace": trace}
        given = [k for k, v in lead1_only.items() if v is not None]
        if given:
            raise InputError(f"{', '.join(given)}: only for --agent lead1")
        _run_with_progress(task, agent_name, trials, epochs, seed, out, agent_params,
                           **where)
        return
    agent_params = merge_option(agent_params, "search", search, "--search")
    _run_with_progress(task, "lead1", trials, epochs, seed, out, agent_params,
                       model_in=model_in, model_out=model_out, trace=trace, **where)
    if model_out:
        click.echo(f"wrote the learned model to {model_out}")


def _defaults_text() -> tuple[str, str]:
    """LEAD1's MiniGrid defaults as ``key=value`` words, for ``lead1 run --help``: the
    full view's, and what the native view's leave out of them."""
    from lead1.envs.defaults import LEAD1_MINIGRID, LEAD1_NATIVE

    full = " ".join(f"{k}={v}" for k, v in LEAD1_MINIGRID.items())
    return full, "without " + " ".join(k for k in LEAD1_MINIGRID if k not in LEAD1_NATIVE)


_FULL, _NATIVE = _defaults_text()
run.help = run.help.replace("{minigrid}", _FULL).replace("{native}", _NATIVE)
