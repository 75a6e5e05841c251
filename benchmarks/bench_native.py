"""LEAD1 on MiniGrid's own partial view (``--view native``) beside the full view.

    .venv/bin/python benchmarks/bench_native.py [--envs DoorKey-5x5,FourRooms]
        [--views native,full] [--trials 1] [--epochs 100] [--seed 8300] [--minutes 20]
        [--map-size S] [--out DIR]

Protocol: per env (``MiniGrid-<name>-v0``) and view, ``--trials`` trials, trial k seeded
``--seed + k`` (from 8300 on: seeds the project never used before), ``--epochs`` episodes
each (MiniGrid draws a new layout per episode), at most ``--minutes`` of wall time a
trial, checked when an episode ends (a trial stopped there reports the episodes it
finished, marked). ``--map-size``: the side of the native agent's map (default 0:
2 max(W, H) - 1, the full view's side). Both views run
LEAD1 with the same parameters: the defaults of MiniGrid's own observation (what ``lead1
run --env ID --view native`` runs with no ``--param``:
:data:`lead1.envs.defaults.LEAD1_NATIVE`; the full view's own defaults add six more),
each ``--param KEY=VALUE`` over them (``--param`` with the four flags
``search=relative explore=local plan_unknown=keep try_unknown=0.2`` and ``p_rnd=0.05
plan_heuristic=none goal_probe=false local_mission=false`` is what the table of
2026-12-18 ran). What each
agent observes: ``native``, MiniGrid's observation only (the 7 x 7 image, the direction;
LEAD1 places it in a map it builds itself, lead1/agents/egomap.py); ``full``, the whole
world agent-centred, read from the env's state (lead1/envs/minigrid.py). The optimal
length of the ratio is the same true-state BFS for both.

Per env and view: environment steps until 20 consecutive successes, success rate and
mean-steps ratio over the last 50 episodes, episodes ending in failure (lava, the wrong
object), seconds, peak resident memory so far. Prints one Markdown table; a line per
trial on stderr; ``--out DIR`` writes each trial's rows to ``DIR/ENV.VIEW.SEED.jsonl``.
"""
from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lead1.runs.results import steps_to_streak  # noqa: E402
from lead1.runs.trial import agent_rng, make_agent, run_trial  # noqa: E402

ENVS = ("Empty-5x5", "Empty-Random-6x6", "LavaGapS5", "LavaGapS7", "DoorKey-5x5",
        "DoorKey-8x8", "SimpleCrossingS9N1", "DistShift1", "MultiRoom-N2-S4", "FourRooms",
        "KeyCorridorS3R1", "MemoryS7")


class _Stop(Exception):
    """The trial's wall-time limit."""




def trial(env_id, view, seed, epochs, minutes, params, out, map_size=0):
    from lead1.envs.defaults import with_env_defaults
    from lead1.envs.registration import make

    env = make(env_id)
    if view == "native":
        from lead1.agents.egomap import EgoMapAgent
        from lead1.envs.minigrid_native import native_env

        env = native_env(env, env_id, map_size)
        agent = EgoMapAgent(None, agent_rng(seed), **with_env_defaults(env_id, "lead1", params,
                                                                         view="native"))
    else:
        # the same parameters as the native view's (its defaults, not the full view's
        # own six), so that the two columns differ in what the agent observes only
        agent = make_agent("lead1", None, seed,
                           with_env_defaults(env_id, "lead1", params, view="native"))
    rows, fails = [], []
    t0 = time.perf_counter()

    def on_epoch(row):
        rows.append(row)
        if time.perf_counter() - t0 > 60 * minutes:
            raise _Stop

    stopped = False
    try:
        run_trial(None, "lead1", 0, seed, epochs, agent=agent, env=env, env_id=env_id,
                  on_epoch=on_epoch, view=view,
                  on_step=lambda s: (s["terminated"] and s["reward"] < 0
                                     and fails.append(s["epoch"])))
    except _Stop:
        stopped = True
    finally:
        stats = agent.stats()
        agent.close()
    secs = time.perf_counter() - t0
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        name = env_id.removeprefix("MiniGrid-").removesuffix("-v0")
        with open(out / f"{name}.{view}.{seed}.jsonl", "w") as f:
            for r in rows:
                f.write(json.dumps(r) + "\n")
    return rows, fails, secs, stopped, stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", default=",".join(ENVS))
    ap.add_argument("--views", default="native,full")
    ap.add_argument("--trials", type=int, default=1)
    ap.add_argument("--epochs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=8300)
    ap.add_argument("--minutes", type=float, default=20.0)
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--map-size", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    params = dict(kv.split("=", 1) for kv in a.param)
    print("| env | view | trials | steps to 20 in a row | success (last 50) | ratio | "
          "failures | s/trial | peak MB |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in a.envs.split(","):
        env_id = f"MiniGrid-{name}-v0"
        for view in a.views.split(","):
            streaks, succ, ratios, nfail, secs, notes = [], [], [], [], [], []
            for k in range(a.trials):
                seed = a.seed + k
                rows, fails, s, stopped, stats = trial(env_id, view, seed, a.epochs,
                                                       a.minutes, params, a.out,
                                                       a.map_size)
                last = rows[-50:]
                ok = sum(r["reached"] for r in last)
                act = sum(r["actions"] for r in last)
                opt = sum(r["optimal"] or 0 for r in last)
                streaks.append(steps_to_streak(rows))
                succ.append(ok / max(1, len(last)))
                ratios.append(act / opt if opt else float("nan"))
                nfail.append(len(fails))
                secs.append(s)
                if stopped:
                    notes.append(f"seed {seed}: stopped at {len(rows)} episodes")
                print(f"{name} {view} seed {seed}: {len(rows)} episodes, streak "
                      f"{streaks[-1]}, success {succ[-1]:.0%}, ratio {ratios[-1]:.2f}, "
                      f"fails {len(fails)}, {s:.0f} s, map {stats.get('map')}, "
                      f"contradictions {stats.get('map_contradictions', 0)}",
                      file=sys.stderr, flush=True)
            got = sorted(x for x in streaks if x is not None)
            med = f"{got[len(got) // 2]:,}" if got else "never"
            if len(got) < len(streaks):
                med += f" ({len(got)}/{len(streaks)} reached)"
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            note = f" ({'; '.join(notes)})" if notes else ""
            print(f"| {name} | {view} | {a.trials} | {med} | "
                  f"{sum(succ) / len(succ):.0%} | {sum(ratios) / len(ratios):.2f} | "
                  f"{sum(nfail)} | {sum(secs) / len(secs):.0f}{note} | {peak:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
