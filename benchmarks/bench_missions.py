"""LEAD1 on MiniGrid's and BabyAI's mission envs: learning, and a held-out colour.

    .venv/bin/python benchmarks/bench_missions.py [--envs GoToDoor-5x5,Fetch-5x5-N2]
        [--trials 3] [--epochs 150] [--seed 7600] [--transfer-only] [--learn-only]
        [--hold-out blue] [--train-epochs 100] [--test-episodes 20]

The percept holds the mission as attributes (lead1/envs/missions.py, docs/minigrid.md#missions);
LEAD1 runs with ``search=relative explore=local plan_unknown=keep try_unknown=0.2``
(:data:`PARAMS`). Two tables:

1. Learning: per env, ``--trials`` trials of ``--epochs`` episodes, trial k seeded
   ``--seed + k``: environment steps until 20 consecutive successes (median, and how
   many trials got there), success over the last 50 episodes, the ratio mean actions /
   mean optimal where the env's rows have optimal lengths (else "-"), episodes ending in
   failure (terminated without reward: a wrong ``done``, ``toggle`` or pick-up), seconds
   per trial, peak memory.
2. Transfer to an unseen colour: per env whose missions name a colour, per trial,
   ``--train-epochs`` episodes whose mission colour is not ``--hold-out`` (seeded
   ``--seed + 1000 + k``; lead1.envs.missions.MissionFilter), the model saved (as
   ``lead1 run --model-out`` does); then ``--test-episodes`` episodes i whose mission
   colour is the held-out one (seeded ``--seed + 2000 + 100 k + i``), *each* run by a fresh agent
   from that model file (as ``lead1 run --model-in``), so every one is the agent's first
   episode of that colour. The figure: the share of those episodes reaching the goal
   (target >= 90%).
"""
from __future__ import annotations

import argparse
import json
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import minigrid  # noqa: E402,F401  (registers the BabyAI ids too)

from lead1.runs.results import steps_to_streak  # noqa: E402
from lead1.envs.missions import MissionFilter  # noqa: E402
from lead1.envs.registration import make  # noqa: E402
from lead1.runs.trial import make_agent, run_trial  # noqa: E402

ENVS = ("MiniGrid-GoToDoor-5x5-v0", "MiniGrid-GoToObject-6x6-N2-v0",
        "MiniGrid-Fetch-5x5-N2-v0", "MiniGrid-PutNear-6x6-N2-v0",
        "BabyAI-GoToRedBallNoDists-v0")
#: the envs whose missions name a colour that varies (the transfer table)
COLOURED = ENVS[:4]
PARAMS = {"search": "relative", "explore": "local", "plan_unknown": "keep",
          "try_unknown": 0.2}




def peak_mb() -> float:
    """This process's peak resident memory so far, MB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def learn(env_id: str, seed: int, epochs: int) -> dict:
    fails = []
    t0 = time.perf_counter()
    rows = run_trial(None, "lead1", 0, seed, epochs, params=dict(PARAMS), env_id=env_id,
                     on_step=lambda s: (s["terminated"] and s["reward"] < 0
                                        and fails.append(s["epoch"])))
    last = rows[-50:]
    opt = [r["optimal"] for r in last if r["optimal"]]
    return {"streak": steps_to_streak(rows),
            "success": sum(r["reached"] for r in last) / len(last),
            "ratio": (statistics.mean(r["actions"] for r in last) / statistics.mean(opt)
                      if len(opt) == len(last) else None),
            "fails": len(fails), "secs": time.perf_counter() - t0}


def transfer(env_id: str, seed: int, test_seed: int, hold_out: str, train_epochs: int,
             test_episodes: int) -> dict:
    """Train without the held-out colour, then each test episode from the saved model."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.pl"
        agent = make_agent("lead1", None, seed, dict(PARAMS))
        env = MissionFilter.wrap(make(env_id), lambda m: m["mission_colour"] != hold_out)
        try:
            rows = run_trial(None, "lead1", 0, seed, train_epochs, agent=agent, env=env)
            agent.save(path)
            rule = agent.goaltest.rule()
        finally:
            agent.close()
        reached = []
        for k in range(test_episodes):
            s = test_seed + k
            agent = make_agent("lead1", None, s, dict(PARAMS), model_in=str(path))
            env = MissionFilter.wrap(make(env_id), lambda m: m["mission_colour"] == hold_out)
            try:
                reached += [r["reached"] for r in run_trial(None, "lead1", 0, s, 1,
                                                            agent=agent, env=env)]
            finally:
                agent.close()
    return {"train_success": sum(r["reached"] for r in rows[-50:]) / len(rows[-50:]),
            "test": sum(reached), "of": len(reached), "rule": rule}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", default=",".join(ENVS),
                    help="Gymnasium ids, or MiniGrid names without MiniGrid-/-v0")
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--epochs", type=int, default=150)
    ap.add_argument("--seed", type=int, default=7600)
    ap.add_argument("--hold-out", default="blue")
    ap.add_argument("--train-epochs", type=int, default=100)
    ap.add_argument("--test-episodes", type=int, default=20)
    ap.add_argument("--learn-only", action="store_true")
    ap.add_argument("--transfer-only", action="store_true")
    args = ap.parse_args()
    envs = [e if "-v" in e else f"MiniGrid-{e}-v0" for e in args.envs.split(",")]
    if not args.transfer_only:
        print("| env | trials | steps to 20 in a row (median; trials there) | success, last 50 "
              "| ratio, last 50 | failure episodes | s per trial | peak MB |")
        print("|---|---|---|---|---|---|---|---|")
        for env_id in envs:
            rs = [learn(env_id, args.seed + k, args.epochs) for k in range(args.trials)]
            for k, r in enumerate(rs):
                print(f"  {env_id} seed {args.seed + k}: {json.dumps(r)}", file=sys.stderr)
            streaks = [r["streak"] for r in rs if r["streak"] is not None]
            med = f"{statistics.median(streaks):,.0f}" if streaks else "never"
            ratios = [r["ratio"] for r in rs if r["ratio"] is not None]
            ratio = f"{statistics.mean(ratios):.2f}" if len(ratios) == len(rs) else "-"
            print(f"| {env_id} | {len(rs)} | {med} ({len(streaks)}/{len(rs)}) | "
                  f"{100 * statistics.mean(r['success'] for r in rs):.0f}% | {ratio} | "
                  f"{sum(r['fails'] for r in rs)} | "
                  f"{statistics.mean(r['secs'] for r in rs):.0f} | {peak_mb():.0f} |",
                  flush=True)
    if not args.learn_only:
        print(f"\n| env | held-out colour | trials | training success, last 50 | "
              f"held-out episodes reached, each the first from the saved model |")
        print("|---|---|---|---|---|")
        for env_id in envs:
            if env_id not in COLOURED:
                continue
            rs = []
            for k in range(args.trials):            # each trial's line as soon as it ends
                rs.append(transfer(env_id, args.seed + 1000 + k, args.seed + 2000 + 100 * k,
                                   args.hold_out, args.train_epochs, args.test_episodes))
                print(f"  {env_id} trial {k}: {json.dumps(rs[-1])}", file=sys.stderr,
                      flush=True)
            test, of = sum(r["test"] for r in rs), sum(r["of"] for r in rs)
            print(f"| {env_id} | {args.hold_out} | {len(rs)} | "
                  f"{100 * statistics.mean(r['train_success'] for r in rs):.0f}% | "
                  f"{test}/{of} ({100 * test / of:.0f}%) |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
