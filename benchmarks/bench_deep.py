"""Sample efficiency against deep RL: environment steps until an agent solves a task.

    .venv/bin/python benchmarks/bench_deep.py                  # tasks 2, 4, 5, 8, 9
    .venv/bin/python benchmarks/bench_deep.py --budget 20000 --tasks 2,8

For every task and agent, one trial (seed 0, the same epochs for every agent): the
environment steps taken until the ratio of the last 50 epochs (their actions over their
optimal lengths) first falls to <= 1.5, the paper's "solved", and the ratio of the last 50
epochs of the trial. LEAD1 (both search orders), ADP and Q-learning run the task's own
epochs; PPO and DQN (Stable-Baselines3, RL Zoo hyperparameters: lead1/agents/sb3.py)
train for ``--budget`` environment steps. Needs the extra ``deep`` for PPO and DQN
(``pip install torch==2.13.0 && pip install -e '.[deep]'``); without it their rows
say so.
"""
from __future__ import annotations

import argparse
import time

from rich.console import Console
from rich.table import Table

from lead1.runs.trial import run_trial
from lead1.runs.results import LAST_EPOCHS, SOLVED_RATIO
from lead1.envs.tasks import load_task

AGENTS = (("lead1", {}), ("lead1-shallowest", {"search": "shallowest"}), ("adp", {}),
          ("qlearning", {}), ("ppo", {}), ("dqn", {}))
DEEP = ("ppo", "dqn")


def steps_to_solve(rows, last: int = LAST_EPOCHS, ratio: float = SOLVED_RATIO):
    """(steps until the last-``last`` ratio first is <= ``ratio``, or None; the final
    last-``last`` ratio; total steps)."""
    first, total = None, 0
    acts = [r["actions"] for r in rows]
    opts = [r["optimal"] for r in rows]
    for e in range(len(rows)):
        total += acts[e]
        if first is None and e + 1 >= last:
            window = slice(e + 1 - last, e + 1)
            if sum(acts[window]) <= ratio * sum(opts[window]):
                first = total
    tail = slice(max(0, len(rows) - last), len(rows))
    final = sum(acts[tail]) / sum(opts[tail]) if rows else float("nan")
    return first, final, total


def run(task_no: int, name: str, params: dict, budget: int, seed: int):
    task = load_task(task_no)
    agent = "lead1" if name.startswith("lead1") else name
    if name in DEEP:
        params = {**params, "train_steps": budget}
        epochs = budget            # never the limit: the budget stops training first
    else:
        epochs = None
    t0 = time.perf_counter()
    rows = run_trial(task, agent, trial=0, seed=seed, epochs=epochs, params=params)
    return rows, time.perf_counter() - t0


def peak_mb() -> float:
    """This process's peak resident memory so far, in MB (resource.getrusage; Linux
    reports kilobytes). Rows run in order in one process: a row's figure is the peak of
    everything up to and including it."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="2,4,5,8,9")
    ap.add_argument("--agents", default=",".join(a for a, _ in AGENTS))
    ap.add_argument("--budget", type=int, default=200_000,
                    help="environment steps per deep-RL trial")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    wanted = args.agents.split(",")
    table = Table(title=f"steps until the last-{LAST_EPOCHS}-epoch ratio <= {SOLVED_RATIO} "
                        f"(1 trial, seed {args.seed}; deep agents {args.budget:,} steps)")
    for h in ("task", "agent", "epochs", "steps run", "steps to solve", "final ratio",
              "wall s", "peak MB"):
        table.add_column(h, justify="right")
    console = Console()
    for t in (int(x) for x in args.tasks.split(",")):
        for name, params in AGENTS:
            if name not in wanted:
                continue
            try:
                rows, wall = run(t, name, params, args.budget, args.seed)
            except Exception as e:     # e.g. the extra 'deep' is not installed
                table.add_row(str(t), name, "", "", f"not run: {e}", "", "", "")
                continue
            first, final, total = steps_to_solve(rows)
            table.add_row(str(t), name, str(len(rows)), f"{total:,}",
                          f"{first:,}" if first is not None else "not solved",
                          f"{final:.2f}", f"{wall:.0f}", f"{peak_mb():.0f}")
            console.print(f"task {t} {name}: {len(rows)} epochs, {total} steps, "
                          f"solved at {first}, final {final:.2f}, {wall:.0f} s")
    console.print(table)


if __name__ == "__main__":
    main()
