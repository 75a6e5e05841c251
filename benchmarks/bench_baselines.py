"""Baseline benchmark: steps per second and seconds per trial of Q-learning and ADP.

    .venv/bin/python benchmarks/bench_baselines.py             # tables below, ~1 min
    .venv/bin/python benchmarks/bench_baselines.py --quick     # fewer epochs and trials
    .venv/bin/python benchmarks/bench_baselines.py --against ../old --repeats 5

Table 1: one 500-epoch trial (the task's own epochs) of each baseline on a fixed task
(7, 7x7) and a variable one (10, 7x7), and a long variable run (task 8 for --long epochs)
where the table of percept identities grows past 10^5: steps per second must not fall as
it grows (ADP recomputes over the reachable states only). A random agent gives the
environment's own cost. Table 2: the verdict of each baseline on tasks 1-10, pooled over
--trials trials (docs/reconstruction.md#tasks-and-verdicts: last 50 epochs within 1.5 x optimal).

``--against TREE``: table 1 only, side by side with another checkout of the project (e.g.
a worktree of an older commit, whose own ``benchmarks/bench_baselines.py`` is used): each
row runs ``--repeats`` times in a fresh process per tree, the two trees alternating, each
process warmed up by a short run first; the median seconds of each and their ratio, wall
and (in brackets) the process's CPU seconds, which a loaded machine disturbs less.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from lead1.agents.base import Agent
from lead1.runs.trial import agent_rng, make_agent, run_trial
from lead1.runs.results import summarize
from lead1.envs.tasks import load_task
from lead1.envs.world import ACTIONS

# the paper's verdicts (docs/reconstruction.md#tasks-and-verdicts): solved tasks per agent
PAPER = {
    "qlearning": {1, 2, 3, 4, 6, 7},
    "adp": {1, 2, 3, 4, 5, 6, 7},
}


class RandomAgent(Agent):
    """Uniformly random actions: the cost of the environment and the loop alone."""

    name = "random"

    def __init__(self, task, rng, **params):
        self.rng = rng

    def begin_epoch(self, percept, start):
        pass

    def act(self, percept, reward):
        return ACTIONS[int(self.rng.integers(4))]

    def end_epoch(self, percept, reward, reached):
        pass


def bench(agent_name: str, task_no: int, epochs: int | None, seed: int = 0) -> dict:
    task = load_task(task_no)
    if agent_name == "random":
        agent = RandomAgent(task, agent_rng(seed))
    else:
        agent = make_agent(agent_name, task, seed)
    t0 = time.perf_counter()
    rows = run_trial(task, agent_name, trial=0, seed=seed, epochs=epochs, agent=agent)
    wall = time.perf_counter() - t0
    steps = sum(r["actions"] for r in rows)
    st = agent.stats()
    return {"agent": agent_name, "task": task_no, "kind": task.world.kind,
            "epochs": len(rows), "steps": steps, "wall": wall,
            "per_500": wall * 500 / len(rows), "steps_per_s": steps / wall,
            "states": st.get("states"), "backups": st.get("backups")}


def peak_mb() -> float:
    """This process's peak resident memory so far, in MB (resource.getrusage; Linux
    reports kilobytes). Rows run in order in one process: a row's figure is the peak of
    everything up to and including it."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

SPEED_ROWS = [(a, n) for n in (7, 10) for a in ("random", "qlearning", "adp")] + \
    [(a, 8) for a in ("qlearning", "adp")]

# one row of table 1 in a fresh interpreter of the tree given as argv[1]: a short warm-up
# run first (imports, caches), then the timed run; its result as one JSON line
_CHILD = """
import json, sys, time
sys.path.insert(0, sys.argv[1] + "/benchmarks")
import bench_baselines as b
agent, task, epochs = sys.argv[2], int(sys.argv[3]), sys.argv[4]
b.bench(agent, task, 20)
c0 = time.process_time()
r = b.bench(agent, task, None if epochs == "-" else int(epochs))
cpu = time.process_time() - c0
print(json.dumps({"wall": r["wall"], "cpu": cpu, "steps": r["steps"]}))
"""


def _run_in(tree: Path, agent: str, task: int, epochs: int | None) -> dict:
    # the tree first on the path, and as the cwd (-c puts the cwd before PYTHONPATH)
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", _CHILD, str(tree), agent, str(task),
                          "-" if epochs is None else str(epochs)],
                         capture_output=True, text=True, env=env, cwd=tree,
                         check=True).stdout
    return json.loads(out.splitlines()[-1])


def against(other: Path, repeats: int, epochs: int | None, long_epochs: int,
            console) -> None:
    """Table 1 side by side with the checkout ``other`` (see the module's docstring)."""
    here = Path(__file__).resolve().parent.parent
    t = Table(title=f"Baselines: seconds per trial, this tree against {other} "
                    f"(median of {repeats}, alternating)")
    for h in ("agent", "task", "epochs", "steps", "this tree s (CPU)", "other s (CPU)",
              "this / other (CPU)"):
        t.add_column(h, justify="left" if h == "agent" else "right")
    for a, n in SPEED_ROWS:
        e = long_epochs if n == 8 else epochs
        mine, theirs = [], []
        for _ in range(repeats):
            r = _run_in(here, a, n, e)
            mine.append(r)
            o = _run_in(other, a, n, e)
            theirs.append(o)
            if o["steps"] != r["steps"]:
                raise SystemExit(f"{a} task {n}: {r['steps']} steps here, "
                                 f"{o['steps']} there: not the same run")
        m, o = (statistics.median(x["wall"] for x in mine),
                statistics.median(x["wall"] for x in theirs))
        mc, oc = (statistics.median(x["cpu"] for x in mine),
                  statistics.median(x["cpu"] for x in theirs))
        t.add_row(a, str(n), str(e or load_task(n).epochs), f"{r['steps']:,}",
                  f"{m:.3f} ({mc:.3f})", f"{o:.3f} ({oc:.3f})", f"{m / o:.2f} ({mc / oc:.2f})")
        console.print(f"  {a} task {n}: {m:.3f} s against {o:.3f} s", style="dim")
    console.print(t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 epochs, 1 trial, short long run")
    ap.add_argument("--trials", type=int, default=2, help="trials per verdict (default 2)")
    ap.add_argument("--long", type=int, default=20000,
                    help="epochs of the long variable run (default 20000)")
    ap.add_argument("--against", type=Path, metavar="TREE",
                    help="table 1 side by side with the checkout TREE (another commit)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="runs of each row and tree with --against (default 5)")
    args = ap.parse_args()
    epochs = 100 if args.quick else None
    trials = 1 if args.quick else args.trials
    long_epochs = 2000 if args.quick else args.long
    console = Console()
    if not console.is_terminal:
        console = Console(width=140)
    if args.against is not None:
        against(args.against.resolve(), args.repeats, epochs, long_epochs, console)
        return

    t = Table(title="Baselines: speed (one trial each, seed 0)")
    for h in ("agent", "task", "world", "epochs", "steps", "seconds", "s per 500 epochs",
              "steps/s", "identities", "backups/step", "peak MB"):
        t.add_column(h, justify="left" if h in ("agent", "world") else "right")
    runs = [(a, n, long_epochs if n == 8 else epochs) for a, n in SPEED_ROWS]
    for a, n, e in runs:
        r = bench(a, n, e)
        bps = "" if r["backups"] is None else f"{r['backups'] / r['steps']:.1f}"
        t.add_row(a, str(n), r["kind"], str(r["epochs"]), f"{r['steps']:,}",
                  f"{r['wall']:.2f}", f"{r['per_500']:.2f}", f"{r['steps_per_s']:,.0f}",
                  "" if r["states"] is None else f"{r['states']:,}", bps, f"{peak_mb():.0f}")
        console.print(f"  {a} task {n}: {r['wall']:.1f} s", style="dim")
    console.print(t)

    v = Table(title=f"Baselines: verdicts on tasks 1-10 ({trials} trials pooled, last 50 epochs)")
    v.add_column("task", justify="right")
    v.add_column("peak MB", justify="right")
    for a in ("qlearning", "adp"):
        v.add_column(f"{a} actions/optimal", justify="right")
        v.add_column(f"{a} verdict")
    agree = 0
    for n in range(1, 11):
        cells = [str(n)]
        for a in ("qlearning", "adp"):
            rows = []
            for k in range(trials):
                rows += run_trial(load_task(n), a, trial=k, seed=k, epochs=epochs)
            (s,) = summarize(rows).values()
            paper = n in PAPER[a]
            agree += s.solved == paper
            mark = "" if s.solved == paper else " (paper: " + (
                "solved" if paper else "fails") + ")"
            cells += [f"{s.ratio:.2f}", ("solved" if s.solved else "fails") + mark]
        v.add_row(cells[0], f"{peak_mb():.0f}", *cells[1:])
    console.print(v)
    console.print(f"{agree}/20 verdicts as in the paper")


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
