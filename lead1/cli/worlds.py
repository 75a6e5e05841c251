"""``lead1 tasks`` and ``lead1 show``: the shipped tasks, and one epoch's world."""
from __future__ import annotations


import click

from lead1.cli.common import print_table, task_argument


@click.command("tasks")
def tasks_cmd():
    """The tasks, one line each, as the paper's Table 1."""
    from rich import box
    from rich.table import Table

    from lead1.envs.tasks import load_task, task_paths

    rows = [load_task(p).table_row() for p in task_paths()]
    table = Table(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
    heads = ["number", "name", "environment", "initial state", "goal", "goal provision",
             "size", "epochs"]
    for h in heads:
        table.add_column("#" if h == "number" else h, no_wrap=True,
                         justify="right" if h in ("number", "epochs") else "left")
    for r in rows:
        table.add_row(*(r[h] for h in heads))
    print_table(table, width=120)


@click.command("show")
@task_argument
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=0, show_default=True,
              help="Seed of the epoch drawn (random layout, start, goal).")
@click.option("--gif", type=click.Path(dir_okay=False), default=None,
              help="Also write an animated GIF of a BFS-optimal path through the epoch.")
def show_cmd(task, seed, gif):
    """Draw TASK's world (S start, G goal, g goal states) and the agent's view.

    For a task with random parts, one epoch generated with --seed is drawn."""
    from lead1.envs.grid_env import GridEnv
    from lead1.envs.tasks import load_task, task_file
    from lead1.envs.world import LABEL_TO_CHAR, render_percept, render_world
    from lead1.outputs import check_files

    check_files({"TASK": task_file(task)}, {"--gif": gif})   # before the work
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
        from lead1.envs.record import optimal_path_frames, write_gif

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
