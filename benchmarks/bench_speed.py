"""Speed of a LEAD1 step against MiniGrid's own step, and wall-clock to 20 successes in a row.

    .venv/bin/python benchmarks/bench_speed.py                          # every env, LEAD1
    .venv/bin/python benchmarks/bench_speed.py --envs DoorKey-5x5 --ppo ppo-nonorm,ppo

Table 1, per env of the MiniGrid benchmark (``bench_minigrid.ENVS``), one LEAD1 trial of
``--epochs`` episodes seeded ``--seed`` (7000 and on: seeds the project never used), in a
fresh process each (so that its peak memory is its own): ms per agent step (the whole
run's wall time over its environment steps: planning, model updates, the env, the
loop), ms per plan (median and 95th percentile of the planner calls, wall and CPU), ms per model update
(mean of ``WorldModel.update``, the store and the rebuild of mispredicting trees), the
process's peak resident memory (Python, the embedded Prolog), and MiniGrid's own
``env.step`` (the ``gym.make``'d env's, its wrappers included, timed around every call the
run made) in the same process, with the ratio of the agent's step to it; each also in CPU
seconds (the process's over the run, the thread's around each env.step), which a loaded
machine disturbs less than wall time. Besides: the environment steps until 20
successes in a row, the ratio over the last 50 episodes (mean actions / mean BFS-optimal
actions) and the run's CPU seconds. LEAD1 runs with the defaults of MiniGrid envs
(``lead1/envs/defaults.py``, ``LEAD1_MINIGRID``: what ``lead1 run --env ID`` runs with no
``--param``), each ``--param KEY=VALUE`` over them (``--param node_cap=0`` for the cap by
world size).

Table 2 (``--ppo AGENTS``, bench_minigrid's keys: ``ppo`` is RL Baselines3 Zoo's settings,
``ppo-nonorm`` the same without ``VecNormalize``): wall-clock seconds from the start of
the trial to the end of the 20th successful episode in a row, and the environment steps
until then, for LEAD1 and for each PPO agent, each in its own fresh process, one after the
other on the same machine (PPO stops at its 20th success in a row, or at its 100,000-step
budget). What each observes: LEAD1 the agent-centred view of the whole grid
(:mod:`lead1.envs.minigrid`), PPO MiniGrid's 7x7 partial view and the mission
(``FlatObsWrapper``, as the Zoo's agents).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_minigrid import AGENTS, ENVS  # noqa: E402

STREAK = 20


class _Streak(Exception):
    """Raised from the row callback to end a trainer's run at its streak."""


def _timed(fn, spent: list, cpu: list | None = None):
    """``fn`` recording each call's wall seconds in ``spent`` (and its CPU seconds, this
    thread's, in ``cpu``)."""
    def call(*args, **kwargs):
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            return fn(*args, **kwargs)
        finally:
            spent.append(time.perf_counter() - t0)
            if cpu is not None:
                cpu.append(time.thread_time() - c0)
    return call


def _pct(xs, q):
    return statistics.quantiles(xs, n=100, method="inclusive")[q - 1] if len(xs) > 1 else xs[0]


def one(env_name: str, agent_key: str, seed: int, epochs: int, stop_at_streak: bool,
        extra: dict | None = None) -> dict:
    """One trial in this process; its figures as a dict (``extra``: LEAD1's parameters
    over the env's defaults)."""
    from lead1.envs.registration import make
    from lead1.model.world_model import WorldModel
    from lead1.runs.trial import make_agent, run_trial

    env_id = f"MiniGrid-{env_name}-v0"
    if agent_key == "lead1":                   # the env's defaults, under extra
        name, params, defaults_of = "lead1", dict(extra or {}), env_id
    else:
        name, params = AGENTS[agent_key]
        params, defaults_of = dict(params), None
    updates: list = []
    WorldModel.update = _timed(WorldModel.update, updates)   # this process only
    agent = make_agent(name, None, seed, params, env_id=defaults_of)
    if getattr(agent, "drives_env", False):
        epochs = agent.train_steps             # its budget is the limit
    env = make(env_id)
    env_steps: list = []
    env_cpu: list = []
    env.step = _timed(env.step, env_steps, env_cpu)   # the made env's, wrappers included
    ends: list = []                            # (seconds since start, reached, steps)
    streak = [0]
    t0, c0 = time.perf_counter(), time.process_time()

    rows: list = []

    def on_epoch(row):
        rows.append(row)
        steps = row["train_steps"] if "train_steps" in row else None
        ends.append((time.perf_counter() - t0, row["reached"], row["actions"], steps))
        streak[0] = streak[0] + 1 if row["reached"] else 0
        if stop_at_streak and streak[0] >= STREAK:
            raise _Streak

    try:
        run_trial(None, name, 0, seed, epochs, agent=agent, env=env, env_id=env_id,
                  on_epoch=on_epoch)
    except _Streak:
        pass
    finally:
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        plans = list(getattr(agent, "plan_seconds", []))
        plans_cpu = list(getattr(agent, "plan_cpu_seconds", []))
        config = dataclasses.asdict(agent.config) if agent_key == "lead1" else None
        agent.close()
    steps = sum(e[2] for e in ends)
    last = rows[-50:]
    opt = [r["optimal"] for r in last if r.get("optimal")]
    ratio = (statistics.mean(r["actions"] for r in last) / statistics.mean(opt)
             if opt and len(opt) == len(last) else None)
    to_streak = None
    run, total = 0, 0
    for secs, reached, actions, trained in ends:
        total = trained if trained is not None else total + actions
        run = run + 1 if reached else 0
        if run >= STREAK:
            to_streak = {"seconds": secs, "steps": total}
            break
    view = getattr(agent, "shape", None)
    return {"env": env_name, "agent": agent_key, "seed": seed, "episodes": len(ends),
            "view": f"{view[0]}x{view[1]}" if view else "-",
            "steps": steps, "wall": wall, "cpu": cpu, "ratio_last50": ratio,
            "config": config,
            "ms_step": 1000 * wall / max(1, len(env_steps)),
            "cpu_ms_step": 1000 * cpu / max(1, len(env_steps)),
            "env_steps": len(env_steps),
            "plan_median": 1000 * statistics.median(plans) if plans else None,
            "plan_p95": 1000 * _pct(plans, 95) if plans else None, "plans": len(plans),
            "plan_cpu_median": 1000 * statistics.median(plans_cpu) if plans_cpu else None,
            "plan_cpu_p95": 1000 * _pct(plans_cpu, 95) if plans_cpu else None,
            "update_ms": 1000 * statistics.mean(updates) if updates else None,
            "env_us": 1e6 * statistics.mean(env_steps) if env_steps else None,
            "env_cpu_us": 1e6 * statistics.mean(env_cpu) if env_cpu else None,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "success_last50": statistics.mean(e[1] for e in ends[-50:]) if ends else 0,
            "to_streak": to_streak}


def _child(env_name, agent_key, seed, epochs, stop, extra=None) -> dict:
    cmd = [sys.executable, __file__, "--one", env_name, agent_key, str(seed), str(epochs),
           "stop" if stop else "run", json.dumps(extra or {})]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{env_name} {agent_key}: {r.stderr.strip()}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _f(x, fmt="{:.1f}"):
    return "-" if x is None else fmt.format(x)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", default=",".join(ENVS))
    ap.add_argument("--epochs", type=int, default=60, help="LEAD1's episodes (default 60)")
    ap.add_argument("--seed", type=int, default=7000)
    ap.add_argument("--ppo", default="", metavar="AGENTS",
                    help="also table 2: wall-clock to 20 in a row against these PPO "
                         "agents (bench_minigrid's keys, e.g. ppo-nonorm,ppo)")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                    help="a LEAD1 parameter over the MiniGrid defaults (repeatable)")
    ap.add_argument("--one", nargs=6, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        env_name, agent_key, seed, epochs, stop, extra = args.one
        print(json.dumps(one(env_name, agent_key, int(seed), int(epochs), stop == "stop",
                             json.loads(extra))))
        return 0
    extra = {}
    for kv in args.param:
        key, sep, value = kv.partition("=")
        if not sep:
            raise SystemExit(f"--param {kv}: expected KEY=VALUE")
        extra[key] = value
    given = " ".join(f"{k}={v}" for k, v in extra.items())
    print(f"LEAD1 with the MiniGrid defaults{' and ' + given if given else ''}, "
          f"{args.epochs} episodes, seed {args.seed}, one fresh process per env\n")
    print("| env | view | episodes | env steps | success, last 50 | steps to 20 in a row | "
          "ratio, last 50 | ms per agent step (CPU) | ms per plan, median / p95 (CPU) | plans | "
          "ms per update | MiniGrid env.step us (CPU) | agent step / env.step (CPU) | "
          "CPU s | peak MB |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    lead1_rows = {}
    for e in args.envs.split(","):
        r = _child(e, "lead1", args.seed, args.epochs, False, extra)
        lead1_rows[e] = r
        streak = r["to_streak"]
        print(f"| {e} | {r['view']} | {r['episodes']} | {r['env_steps']:,} | "
              f"{r['success_last50']:.0%} | {_f(streak and streak['steps'], '{:,}')} | "
              f"{_f(r['ratio_last50'], '{:.2f}')} | "
              f"{r['ms_step']:.1f} ({r['cpu_ms_step']:.1f}) | {_f(r['plan_median'])} / "
              f"{_f(r['plan_p95'])} ({_f(r['plan_cpu_median'])} / {_f(r['plan_cpu_p95'])}) | "
              f"{r['plans']:,} | {_f(r['update_ms'])} | "
              f"{r['env_us']:.0f} ({r['env_cpu_us']:.0f}) | "
              f"{r['ms_step'] * 1000 / r['env_us']:,.0f}x "
              f"({r['cpu_ms_step'] * 1000 / r['env_cpu_us']:,.0f}x) | {r['cpu']:.1f} | "
              f"{r['peak_mb']:.0f} |", flush=True)
    if lead1_rows:
        config = next(iter(lead1_rows.values()))["config"]
        keys = ("search", "explore", "plan_unknown", "try_unknown", "node_cap",
                "plan_heuristic")
        print("\nLEAD1's parameters: " + " ".join(f"{k}={config[k]}" for k in keys)
              + " (node_cap -1: auto)")
    if not args.ppo:
        return 0
    print(f"\nWall-clock to {STREAK} successes in a row (seed {args.seed}, one process each, "
          "the same machine, one after the other)\n")
    print("| env | agent | observes | steps to 20 in a row | seconds to 20 in a row | "
          "LEAD1's seconds / this |")
    print("|---|---|---|---:|---:|---:|")
    for e in args.envs.split(","):
        mine = lead1_rows[e]["to_streak"]
        print(f"| {e} | lead1 | agent-centred view of the whole grid | "
              f"{_f(mine and mine['steps'], '{:,}')} | {_f(mine and mine['seconds'])} | 1 |",
              flush=True)
        for a in args.ppo.split(","):
            r = _child(e, a, args.seed, 0, True)
            s = r["to_streak"]
            share = (f"1/{s['seconds'] / mine['seconds']:.1f}" if s and mine else "-")
            got = (f"{s['steps']:,}", f"{s['seconds']:.1f}") if s else (
                f"not in {r['steps']:,}", f"> {r['wall']:.1f}")
            print(f"| {e} | {a} | MiniGrid's 7x7 partial view and the mission | {got[0]} | "
                  f"{got[1]} | {share} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
