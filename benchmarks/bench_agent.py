"""LEAD1 agent benchmark: steps per second, plan time, trees rebuilt, seconds per trial.

    .venv/bin/python benchmarks/bench_agent.py            # tasks 2, 8, 9, 10, both orders
    .venv/bin/python benchmarks/bench_agent.py --quick    # 100 epochs each

Targets: median plan time under 20 ms at 7x7; at least 10x faster per 500-epoch
trial than a plain Python reference (task 8: 760 s paper / 54 s shallowest; task 9: 475 s /
22 s; task 10: > 1,000 s for 69 epochs paper / 173 s shallowest).
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from lead1.agents.lead1 import Lead1Agent
from lead1.runs.trial import run_trial
from lead1.envs.tasks import load_task


def peak_mb() -> float:
    """This process's peak resident memory so far, in MB (resource.getrusage; Linux
    reports kilobytes). Rows run in order in one process: a row's figure is the peak of
    everything up to and including it."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def bench(task_no: int, search: str, epochs: int | None, seed: int) -> dict:
    task = load_task(task_no)
    agent = Lead1Agent(task, np.random.default_rng(seed), search=search)
    t0 = time.perf_counter()
    rows = run_trial(task, "lead1", trial=0, seed=seed, epochs=epochs, agent=agent)
    wall = time.perf_counter() - t0
    st = agent.stats()
    steps = st["steps"]
    plans = agent.plan_seconds
    tail = rows[-50:]
    agent.close()
    return {
        "task": task_no, "search": search, "epochs": len(rows), "steps": steps,
        "wall": wall, "steps_per_s": steps / wall if wall else 0.0,
        "plan_median_ms": 1000 * statistics.median(plans) if plans else float("nan"),
        "plans_capped": st["plans_capped"], "plans": st["plans"],
        "rebuilt_per_epoch": st["trees_rebuilt"] / max(1, len(rows)),
        "ratio": sum(r["actions"] for r in tail) / max(1, sum(r["optimal"] for r in tail)),
        "s_per_500": wall * 500 / max(1, len(rows)), "peak_mb": peak_mb(),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 epochs per run")
    ap.add_argument("--tasks", default="2,8,9,10")
    ap.add_argument("--search", default="paper,shallowest")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    epochs = 100 if args.quick else None
    console = Console(width=200)
    table = Table(title="LEAD1 agent (seed %d)" % args.seed)
    for col in ("task", "search", "epochs", "steps", "wall s", "steps/s", "median plan ms",
                "capped/plans", "trees rebuilt/epoch", "last-50 ratio", "s per 500 epochs",
                "peak MB"):
        table.add_column(col, justify="right")
    for t in [int(x) for x in args.tasks.split(",")]:
        for search in args.search.split(","):
            r = bench(t, search, epochs, args.seed)
            console.log(r)
            table.add_row(str(r["task"]), r["search"], str(r["epochs"]), str(r["steps"]),
                          f"{r['wall']:.1f}", f"{r['steps_per_s']:.0f}",
                          f"{r['plan_median_ms']:.2f}", f"{r['plans_capped']}/{r['plans']}",
                          f"{r['rebuilt_per_epoch']:.1f}", f"{r['ratio']:.2f}",
                          f"{r['s_per_500']:.1f}", f"{r['peak_mb']:.0f}")
    console.print(table)


if __name__ == "__main__":
    main()
