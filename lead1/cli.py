"""The ``lead1`` command line: thin commands that parse, call and print.

Every command turns a :class:`lead1.errors.Lead1Error` into one message on stderr and exit
status 1; heavy modules (Prolog, matplotlib) are imported inside the commands that need
them, so ``lead1 --help`` starts nothing.
"""
from __future__ import annotations

import sys
from pathlib import Path

import click

from lead1 import __version__
from lead1.errors import Lead1Error
from lead1.outputs import check_files


class _Lead1Group(click.Group):
    """A click group whose commands report Lead1Error as one line, never a traceback."""

    def invoke(self, ctx):
        import signal
        import threading

        # after a kill -9, multiprocessing's resource tracker (started with the first
        # worker pool, with these -W options) frees the pool's semaphores, as it should,
        # and would warn about "leaked semaphore objects" besides: a cosmetic line
        sys.warnoptions.append("ignore:resource_tracker:UserWarning")
        if threading.current_thread() is threading.main_thread():
            # a plain kill (SIGTERM) unwinds like Ctrl-C: every output's temporary file
            # is removed and a pre-existing output stays as it was
            signal.signal(signal.SIGTERM, _terminated)
        try:
            return super().invoke(ctx)
        except Lead1Error as e:
            click.echo(f"lead1: error: {e}", err=True)
            sys.exit(1)
        except _Terminated:
            click.echo("lead1: terminated", err=True)
            sys.exit(143)
        except KeyboardInterrupt:
            click.echo("lead1: interrupted", err=True)
            sys.exit(130)
        except Exception as e:
            # a signal while C code runs (SWI-Prolog starting) comes back wrapped
            # (as a SystemError that has lost the signal's exception, at times)
            if _SIGNALLED or _caused_by(e, _Terminated):
                click.echo("lead1: terminated", err=True)
                sys.exit(143)
            if _caused_by(e, KeyboardInterrupt):
                click.echo("lead1: interrupted", err=True)
                sys.exit(130)
            raise


def _caused_by(e: BaseException, kind: type) -> bool:
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, kind):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


class _Terminated(BaseException):
    """SIGTERM arrived (raised by the handler, like KeyboardInterrupt for SIGINT)."""


_SIGNALLED = False


def _terminated(signum, frame):
    global _SIGNALLED
    _SIGNALLED = True
    raise _Terminated()


def _print_table(table, width: int) -> None:
    """Print a rich table on stdout; at a fixed width when stdout is not a terminal."""
    from rich.console import Console

    console = Console()
    if not console.is_terminal:
        console = Console(width=width)
    console.print(table)


@click.group(cls=_Lead1Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="lead1")
def main():
    """LEAD1: learn explicit action definitions in grid worlds and plan with them."""


def _task_argument(f):
    return click.argument("task", metavar="TASK")(f)


# --- worlds and tasks -----------------------------------------------------------------
@main.command("tasks")
def tasks_cmd():
    """The tasks, one line each, as the paper's Table 1."""
    from rich import box
    from rich.table import Table

    from lead1.tasks import load_task, task_paths

    rows = [load_task(p).table_row() for p in task_paths()]
    table = Table(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
    heads = ["number", "name", "environment", "initial state", "goal", "goal provision",
             "size", "epochs"]
    for h in heads:
        table.add_column("#" if h == "number" else h, no_wrap=True,
                         justify="right" if h in ("number", "epochs") else "left")
    for r in rows:
        table.add_row(*(r[h] for h in heads))
    _print_table(table, width=120)


@main.command("show")
@_task_argument
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the epoch drawn (random layout, start, goal).")
@click.option("--gif", type=click.Path(dir_okay=False), default=None,
              help="Also write an animated GIF of a BFS-optimal path through the epoch.")
def show_cmd(task, seed, gif):
    """Draw TASK's world (S start, G goal, g goal states) and the agent's view.

    For a task with random parts, one epoch generated with --seed is drawn."""
    from lead1.env import GridEnv
    from lead1.tasks import load_task
    from lead1.world import LABEL_TO_CHAR, render_percept, render_world

    t = load_task(task)
    env = GridEnv(t, seed)
    _, info = env.reset()
    percept = env.percept()
    world = info["world"]
    goal_states = info["goal_states"] if info["goal"] is None else ()
    panels = [("world", render_world(world, info["start"], info["goal"], goal_states)),
              (f"view at S ({world.view})", render_percept(percept, world.view_shape))]
    if info["goal_percept"] is not None:
        panels.append(("view at G", render_percept(info["goal_percept"], world.view_shape)))
    row = t.table_row()
    click.echo(f"{t.name}: {row['environment']} {row['size']} {world.topology} world, "
               f"{row['initial state']} start, goal {row['goal']} by {row['goal provision']}"
               + ("" if t.world.kind == "fixed" and t.start.mode == "fixed"
                  and t.goal.mode == "fixed" else f" (epoch drawn with seed {seed})"))
    click.echo(_side_by_side(panels))
    s = info["start"]
    legend = [f"S start {list(s)} on {world.label(s)}"]
    if info["goal"] is not None:
        legend.append(f"G goal {list(info['goal'])} on {world.label(info['goal'])}")
    else:
        legend.append(f"g goal states: {len(goal_states)} cells "
                      f"{t.goal.predicate.replace('_', ' ')} a {t.goal.label}")
    legend.append(f"optimal path length {info['optimal']}")
    click.echo("; ".join(legend))
    click.echo("labels: " + ", ".join(f"{c} {lab}" for lab, c in LABEL_TO_CHAR.items()))
    if gif:
        from lead1.record import optimal_path_frames, write_gif

        frames = optimal_path_frames(env)
        write_gif(gif, frames)
        click.echo(f"wrote {gif} ({len(frames)} frames: the start and {len(frames) - 1} steps)")


def _side_by_side(panels, gap=4) -> str:
    """Text blocks next to each other, each under its title."""
    blocks = []
    for title, text in panels:
        lines = [title] + text.splitlines()
        width = max(len(x) for x in lines)
        blocks.append([x.ljust(width) for x in lines])
    height = max(len(b) for b in blocks)
    out = []
    for i in range(height):
        out.append((" " * gap).join(b[i] if i < len(b) else " " * len(b[0])
                                    for b in blocks).rstrip())
    return "\n".join(out)


# --- world-model learner ----------------------------------------------------------------

@main.command("learn")
@click.argument("transitions", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="Model file to write (plain Prolog).")
@click.option("--max-depth", type=click.IntRange(min=0), default=3, show_default=True,
              help="MaxDepth: most tests on a root-to-leaf path.")
@click.option("--search", type=click.Choice(["paper", "shallowest", "shallowest_plain", "relative"]),
              default="paper", show_default=True,
              help="Search order (docs/reconstruction.md#the-learner; shallowest_plain: "
                   "shallowest without the frame rule; relative: shallowest for a few "
                   "cells, their shared law for the rest).")
@click.option("--node-budget", type=click.IntRange(min=1), default=None,
              help="Most node expansions per tree (default: no limit).")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Seconds per tree (default: no limit).")
@click.option("--wraps/--no-wraps", default=None,
              help="Whether the view wraps around its edges (default: it does for the "
                   "paper's labels and actions, not otherwise).")
def learn_cmd(transitions, out, max_depth, search, node_budget, time_limit, wraps):
    """Learn a world model from recorded transitions (JSON Lines) and write it.

    The model's vocabulary (actions, labels, attributes) is the file's.
    """
    from lead1.model import WorldModel, model_outputs
    from lead1.rules_text import cell_ranges
    from lead1.transitions import file_vocabulary, read_transitions

    outputs = model_outputs(out, "--out")
    check_files({"T.jsonl": transitions}, outputs)
    ts = read_transitions(transitions)
    vocab = file_vocabulary(ts, wraps)
    h, w = vocab.shape
    n = vocab.size
    k = len(vocab.attributes)
    attrs = f" and {k} attribute{'s' if k > 1 else ''}" if k else ""
    click.echo(f"lead1 learn: {len(ts)} transitions, {h}x{w} view{attrs}, "
               f"{len(vocab.actions)} actions, {len(vocab.labels)} labels, from {transitions}",
               err=True)
    model = WorldModel("lead1_learn", vocab, max_depth=max_depth, search=search,
                       node_budget=node_budget, time_limit=time_limit)
    distinct = model.add_many((t.percept, t.action, t.next) for t in ts)
    click.echo(f"lead1 learn: {distinct} distinct instances; building {n} trees "
               f"(max depth {max_depth}, search {search}) ...", err=True)
    model.learn()
    st = model.stats()
    ls = st["learner"]
    click.echo(f"lead1 learn: built {st['trees']} of {n} trees in "
               f"{model.last_learn_seconds:.2f} s ({ls.get('nodes', 0)} nodes expanded, "
               f"{ls.get('cache_hits', 0)} cache hits)", err=True)
    failed, exhausted = ls.get("failed", []), ls.get("exhausted", [])
    if failed:
        click.echo(f"lead1 learn: no consistent tree within depth {max_depth} for "
                   f"{len(failed)} cells ({cell_ranges(failed)}): they predict nothing", err=True)
    if exhausted:
        click.echo(f"lead1 learn: the search budget ran out for {len(exhausted)} cells "
                   f"({cell_ranges(exhausted)}): they keep no tree and predict nothing", err=True)
    model.save_files(out)
    exp = [p for k, p in outputs.items() if k != "--out"]
    click.echo(f"lead1 learn: wrote {out}"
               + (f" (and its experience, {Path(exp[0]).name})" if exp else ""), err=True)


@main.command("predict")
@click.argument("model_file", metavar="M.pl", type=click.Path(dir_okay=False))
@click.argument("transitions", metavar="T.jsonl", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the predictions here (default: stdout).")
def predict_cmd(model_file, transitions, out):
    """Predict the next percept of every transition: one {"next": [...]} line each.

    Cells without a prediction are null. If the file has "next", the accuracy goes to
    stderr. Input whose labels, actions or attributes are not the model's is refused.
    """
    import json

    from lead1.model import check_transitions, load_model_file
    from lead1.outputs import write_lines
    from lead1.transitions import read_transitions

    check_files({"M.pl": model_file, "T.jsonl": transitions}, {"--out": out})
    model = load_model_file(model_file, "lead1_predict")
    ts = read_transitions(transitions, require_next=False)
    if ts[0].shape != model.shape:
        # a model whose laws are relative to the agent and the cell predicts any view size
        from lead1.errors import InputError, where

        old = model.shape
        try:
            model.resize(ts[0].shape)
        except InputError as e:
            raise InputError(f"{where(transitions, ts[0].line, 'shape')}: {list(ts[0].shape)}, "
                             f"but the model {model_file} is for a {old[0]}x{old[1]} view "
                             f"and {e}") from None
        click.echo(f"lead1 predict: the {old[0]}x{old[1]} model's relative law stated for "
                   f"{ts[0].shape[0]}x{ts[0].shape[1]} views", err=True)
    check_transitions(ts, transitions, model.vocabulary, model_file)
    lines, cells, right, exact, known, scored = [], 0, 0, 0, 0, 0
    for t in ts:
        pred = model.predict(t.percept, t.action)
        lines.append(json.dumps({"next": pred}))
        if t.next is not None:
            scored += 1
            ok = sum(p == n for p, n in zip(pred, t.next))
            cells += len(pred)
            right += ok
            known += sum(p is not None for p in pred)
            exact += ok == len(pred)
    if out:
        write_lines(out, lines)
    else:
        for line in lines:
            click.echo(line)
    if scored:
        click.echo(f"lead1 predict: {right / cells:.1%} of next cells right ({right}/{cells}), "
                   f"{exact}/{scored} percepts exact ({exact / scored:.1%}), "
                   f"{cells - known} cells without a prediction", err=True)


@main.group("rules")
def rules_group():
    """Read learned world models: action definitions, differences."""


@rules_group.command("show")
@click.argument("model_file", metavar="M.pl", type=click.Path(dir_okay=False))
@click.option("--action", default=None, metavar="ACTION",
              help="Only this action, one of the model's (default: all of them).")
def rules_show_cmd(model_file, action):
    """The model's action definitions, readable: a law shared by many cells said once."""
    from lead1.errors import InputError
    from lead1.model import load_model_file
    from lead1.rules_text import describe_rules

    model = load_model_file(model_file, "lead1_show")
    actions = model.vocabulary.actions
    if action is not None and action not in actions:
        raise InputError(f"option '--action': {action!r} is not an action of the model "
                         f"{model_file} (one of {', '.join(actions)})")
    click.echo(describe_rules(model.trees(), model.vocabulary,
                              [action] if action else actions, title=f"{model_file}: "))


@rules_group.command("diff")
@click.argument("model_a", metavar="A.pl", type=click.Path(dir_okay=False))
@click.argument("model_b", metavar="B.pl", type=click.Path(dir_okay=False))
def rules_diff_cmd(model_a, model_b):
    """What two models agree and differ on, per cell and action (summary line first).

    The actions compared are those of both models; the labels a cell may hold, those of
    either.
    """
    from lead1.errors import InputError
    from lead1.model import load_model_file
    from lead1.rules_text import diff_rules

    a = load_model_file(model_a, "lead1_diff_a")
    b = load_model_file(model_b, "lead1_diff_b")
    va, vb = a.vocabulary, b.vocabulary
    if va.shape != vb.shape:
        raise InputError(f"{model_b}: a {vb.shape[0]}x{vb.shape[1]} view, but {model_a} is "
                         f"{va.shape[0]}x{va.shape[1]}: the cells do not correspond")
    if va.attributes != vb.attributes:
        raise InputError(f"{model_b}: attributes {list(vb.attributes)}, but {model_a} has "
                         f"{list(va.attributes)}: the cells do not correspond")
    actions = [x for x in va.actions if x in vb.actions]
    labels = list(dict.fromkeys(va.labels + vb.labels))
    click.echo(diff_rules(a.trees(), b.trees(), va, model_a, model_b, labels, actions))


# --- agents and experiments -----------------------------------------------------------

def _run_with_progress(task_spec, agent_name, trials, epochs, seed, out, params, **options):
    """``experiment.run_trials`` with a progress bar on stderr, then the summary table."""
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    from lead1 import experiment
    from lead1.tasks import load_task

    env_id, record = options.pop("env_id", None), options.pop("record", None)
    if env_id is None:
        t = load_task(task_spec)
    else:
        from lead1.gym_registration import env_task

        t = env_task(env_id, epochs)
    if record is not None:                  # (DIR, epochs spec): checked before any run
        from lead1.record import Recording, parse_epochs

        record = Recording(record[0], parse_epochs(record[1], epochs or t.epochs))
    err = Console(stderr=True)
    bar = Progress(TextColumn(f"[bold]{agent_name}[/] on {t.name}"), BarColumn(),
                   MofNCompleteColumn(), TextColumn("epochs"), TimeElapsedColumn(),
                   TimeRemainingColumn(), console=err, transient=not err.is_terminal,
                   disable=not err.is_terminal)   # else a blank line before an error
    ids = []

    def on_start(total):  # once the first agent is built: bad parameters show no bar
        bar.start()
        ids.append(bar.add_task("", total=total))

    try:
        rows = experiment.run_trials(t, agent_name, trials, epochs, seed, out, params,
                                     on_start=on_start,
                                     progress=lambda n: bar.advance(ids[0], n),
                                     env_id=env_id, record=record, **options)
    finally:
        if ids:
            bar.stop()
    _print_summary(rows, agent_name, env_id or t.name)
    if out:
        click.echo(f"wrote {len(rows)} rows to {out}")
    for f in record.written if record is not None else ():
        click.echo(f"wrote {f}")
    return rows


def _print_summary(rows, agent_name, task_name):
    """The table of ``lead1 run``: each trial, then all pooled with the verdict; for rows
    without optimal lengths, the success rate instead of the ratio (no verdict)."""
    from rich import box
    from rich.table import Table

    from lead1 import results

    last = results.LAST_EPOCHS
    table = Table(title=f"{agent_name} on {task_name}: the last {last} epochs of each trial",
                  box=box.SIMPLE_HEAD)
    (pooled,) = results.summarize(rows, last).values()
    known = pooled.ratio is not None
    heads = ["trial", "seed", "reached", "mean actions"]
    heads += ["mean optimal", "ratio"] if known else ["success"]
    for h in heads:
        table.add_column(h, justify="right")
    for st in results.summarize_trials(rows, last):
        cells = [str(st.trial), str(st.seed), f"{st.reached}/{st.epochs}",
                 f"{st.actions_mean:.2f}"]
        cells += ([f"{st.optimal_mean:.2f}", f"{st.ratio:.2f}"] if known
                  else [f"{st.success:.0%}"])
        table.add_row(*cells)
    if known:
        verdict = "solved" if pooled.solved else "not solved"
        table.add_row("all", "", "", f"{pooled.actions_pooled:.2f}",
                      f"{pooled.optimal_mean:.2f}", f"{pooled.ratio:.2f} {verdict}",
                      style="bold")
    else:
        table.add_row("all", "", "", f"{pooled.actions_pooled:.2f}",
                      f"{pooled.success:.0%} (no optimal lengths: no verdict)", style="bold")
    _print_table(table, width=100)


@main.command("run")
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
              help="An agent hyperparameter, e.g. --param epsilon=0.05 (repeatable).")
@click.option("--search", type=click.Choice(["paper", "shallowest", "relative"]), default=None,
              help="LEAD1's tree search order [default: paper]; relative: laws shared by "
                   "cells, nearest the agent first (docs/minigrid.md).")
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
@click.option("--record-epochs", default="0,last", show_default=True,
              help="The epochs --record draws: numbers from 0, or 'last', comma-separated.")
def run(task, env_id, agent_name, trials, epochs, seed, out, params, search, model_in,
        model_out, trace, record_dir, record_epochs):
    """Run an agent (--agent) on TASK (or --env ID) for some trials; write the results,
    print a summary.

    The summary pools the last 50 epochs of every trial: SOLVED when their actions sum to
    at most 1.5 times their optimal lengths (docs/reconstruction.md#tasks-and-verdicts).
    For an env without optimal lengths it gives the success rate instead.
    """
    from lead1.agents.base import agent_class
    from lead1.agents.params import merge_option, parse_assignments
    from lead1.errors import InputError

    agent_class(agent_name)  # an unknown agent is an error before anything runs
    if (task is None) == (env_id is None):
        raise InputError("run: give a TASK or --env ID (one of them)")
    where = {"env_id": env_id,
             "record": None if record_dir is None else (record_dir, record_epochs)}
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


def _executor_options(f):
    """``--executor local|ray``, ``--address``, ``--retries``: where the trials run
    (lead1.executors)."""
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
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Trial k of every task uses seed SEED+k.")
@_executor_options
def reproduce(trials, out_dir, jobs, tasks_, agents, epochs, seed, executor, address,
              retries):
    """Every task x agent x trial: DIR/results.jsonl, DIR/table.md, DIR/*.png (Figure 8).

    Running it again on the same DIR resumes: finished trials are kept and skipped.
    """
    import time
    from pathlib import Path

    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)
    from rich.text import Text

    from lead1 import reproduce as rep

    from lead1.executors import make_executor

    agent_list, task_list = rep.parse_agents(agents), rep.parse_tasks(tasks_)
    n_jobs = jobs or rep.default_jobs()
    runner = make_executor(executor, n_jobs, address, retries)
    t0 = time.monotonic()
    # started at the first report, once the run is planned: a bad option leaves no bar
    class EpochsLeft(TimeRemainingColumn):
        """Time left, from the rate of finished epochs: on the epochs row only."""

        def render(self, task):
            return super().render(task) if task.fields["left"] else Text("")

    bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), TextColumn("{task.fields[left]}"), EpochsLeft(),
                   console=Console(stderr=True))
    ids = {}

    def on_progress(state):
        if not ids:
            bar.start()
            ids["t"] = bar.add_task(f"trials ({runner.describe()})", total=state.trials_total,
                                    left="")
            ids["e"] = bar.add_task("epochs", total=state.epochs_total, left="left")
        bar.update(ids["t"], completed=state.trials_done)
        bar.update(ids["e"], completed=state.epochs_done)

    try:
        outcome = rep.reproduce(out_dir, trials=trials, jobs=n_jobs, tasks=task_list,
                                agents=agent_list, epochs=epochs, seed=seed,
                                on_progress=on_progress, executor=runner)
    finally:
        if ids:
            bar.stop()
    _print_resumed_run(outcome, time.monotonic() - t0)
    click.echo((Path(out_dir) / "table.md").read_text().splitlines()[0])
    for f in outcome.files:
        click.echo(f"wrote {f}")


@main.command("sweep")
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

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, \
        TimeElapsedColumn

    from lead1 import sweep
    from lead1.executors import make_executor
    from lead1.reproduce import default_jobs

    runner = make_executor(executor, jobs or default_jobs(), address, retries)
    t0 = time.monotonic()
    bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), console=Console(stderr=True))
    ids = {}

    def on_progress(state):
        if not ids:
            bar.start()
            ids["t"] = bar.add_task(f"trials ({runner.describe()})", total=state.trials_total)
            ids["e"] = bar.add_task("epochs", total=state.epochs_total)
        bar.update(ids["t"], completed=state.trials_done)
        bar.update(ids["e"], completed=state.epochs_done)

    try:
        outcome = sweep.run_sweep(spec, out_dir, runner, on_progress)
    finally:
        if ids:
            bar.stop()
    _print_resumed_run(outcome, time.monotonic() - t0)
    for f in outcome.files:
        click.echo(f"wrote {f}")


@main.command()
@click.argument("results", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Directory for table.md, task-NN.png and fig8.png.")
def plot(results, out_dir):
    """Redraw the verdict table and Figure 8 from any RESULTS file."""
    from lead1 import report
    from lead1.results import parse_results

    parsed = parse_results(results)
    if parsed.cut:
        click.echo(f"{results}: ignored a cut last line", err=True)
    for f in report.write_report(parsed.rows, out_dir, inputs={"RESULTS": results}):
        click.echo(f"wrote {f}")


if __name__ == "__main__":  # pragma: no cover
    main()
