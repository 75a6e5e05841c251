"""Learner scale: build seconds and peak memory of one full build, each in a fresh process.

    .venv/bin/python benchmarks/bench_scale.py                       # the default configurations
    .venv/bin/python benchmarks/bench_scale.py --configs torus:9:3000 fourrooms:37:300

    .venv/bin/python benchmarks/bench_scale.py --transfer              # across view sizes

A configuration is KIND:SIDE:STEPS: `torus` is lead1.envs.walks' random walks in 4 random SIDE x
SIDE torus layouts; `fourrooms` is MiniGrid-FourRooms-v0 (19x19, so SIDE 37: the
agent-centred rotated view of lead1.envs.minigrid_view, 1,369 cells and the attribute
`carrying`), a uniformly random policy from seed 0 (needs `pip install minigrid`).
Accuracy: for torus, every transition of 5 unseen layouts; for fourrooms, 300 random-policy
steps from each of the unseen seeds 100 and 101. Peak memory is the process's maximum
resident set (Python, the embedded Prolog and the data), read after the build.

`--transfer`: a `relative` model of 11x11 MiniGrid views (300 random-policy steps from
each of the seeds 0..4 of MiniGrid-Empty-Random-6x6-v0 and of MiniGrid-LavaGapS6-v0: labels
outside, wall, empty, goal, lava) resized to 17x17 views (WorldModel.resize) and tested on
200 steps from each of the seeds 100..104 of MiniGrid-SimpleCrossingS9N1-v0 and
MiniGrid-LavaCrossingS9N1-v0 (9x9 worlds, the same labels).
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

DEFAULT = ["torus:9:3000", "torus:15:600", "fourrooms:37:300", "fourrooms:37:3000"]


def data(kind, side, steps):
    import numpy as np
    if kind == "torus":
        from lead1.envs.walks import every_transition, random_walks
        train = [[list(p), a, list(q)] for p, a, q in
                 random_walks(np.random.default_rng(side * 100 + steps), side, steps, 4)]
        queries, truth = every_transition(np.random.default_rng(1000 + side), side, 5)
        return train, queries, truth
    import minigrid  # noqa: F401  (registers the MiniGrid ids)
    from minigrid_vocab import record
    train = [[list(t.percept), t.action, list(t.next)] for t in record("MiniGrid-FourRooms-v0", [0], steps)]
    test = record("MiniGrid-FourRooms-v0", [100, 101], 300)
    return train, [[list(t.percept), t.action] for t in test], [list(t.next) for t in test]


def one(config, order):
    """Build once in this process; print one JSON line."""
    from lead1.model import bridge
    kind, side, steps = config.split(":")
    train, queries, truth = data(kind, int(side), int(steps))
    bridge.janus()
    m = {"M": "bench_scale"}
    bridge.query_once("experience:clear_experience(M), tree:clear_model(M)", m)
    # the view's vocabulary (shape, wrapping, attributes), which search `relative` reads
    if kind == "torus":
        from lead1.model.vocabulary import PAPER_ACTIONS, PAPER_LABELS
        actions, labels, attrs, wraps = list(PAPER_ACTIONS), list(PAPER_LABELS), [], True
    else:
        from lead1.envs.minigrid_view import ACTIONS, ATTRIBUTES
        actions, attrs, wraps = list(ACTIONS), list(ATTRIBUTES), False
        seen = [p + q for p, _, q in train] + [q[0] for q in queries] + truth
        labels = sorted({v for row in seen for v in row})
    bridge.query_once("lead1_api:new_model(M, H, W, A, L, X, R, _{})",
                      {**m, "H": int(side), "W": int(side), "A": actions, "L": labels,
                       "X": attrs, "R": bool(wraps)})
    for i in range(0, len(train), 100):     # in chunks: one bridge term per chunk
        bridge.query_once("experience:add_transitions(M, T, _)", {**m, "T": train[i:i + 100]})
    t0, c0 = time.perf_counter(), time.process_time()
    bridge.query_once("tree:learn_model(M, [search(S)])", {**m, "S": order})
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    st = bridge.query_once("tree:model_stats(M, D)", m)["D"]
    pred = bridge.query_once("tree:predict_percepts(M, Q, N)", {**m, "Q": queries})["N"]
    cells = sum(len(t) for t in truth)
    right = sum(a == b for p, t in zip(pred, truth) for a, b in zip(p, t))
    unknown = sum(a == "unknown" for p in pred for a in p)
    exact = sum(p == t for p, t in zip(pred, truth)) / len(truth)
    print(json.dumps({"config": config, "order": order, "cells": len(train[0][0]),
                      "distinct": st["instances"], "wall": wall, "cpu": cpu,
                      "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "acc": right / cells, "unknown": unknown / cells, "exact": exact}))


TRAIN = ("MiniGrid-Empty-Random-6x6-v0", "MiniGrid-LavaGapS6-v0")
TEST = ("MiniGrid-SimpleCrossingS9N1-v0", "MiniGrid-LavaCrossingS9N1-v0")


def transfer():
    """The --transfer table: 11x11 MiniGrid model, 17x17 MiniGrid test worlds."""
    import minigrid  # noqa: F401
    from minigrid_vocab import record
    from lead1.envs.minigrid_view import ACTIONS, ATTRIBUTES
    from lead1.model.world_model import WorldModel
    from lead1.model.vocabulary import Vocabulary

    train = [t for w in TRAIN for t in record(w, range(5), 300)]
    tests = {w: record(w, range(100, 105), 200) for w in TEST}
    labels = sorted({v for t in train + [t for ts in tests.values() for t in ts]
                     for v in t.percept + t.next})
    m = WorldModel("bench_transfer", Vocabulary((11, 11), ACTIONS, tuple(labels), ATTRIBUTES,
                                                False), search="relative")
    m.add_many((t.percept, t.action, t.next) for t in train)
    c0 = time.process_time()
    m.learn()
    cpu = time.process_time() - c0
    m.resize((17, 17))
    print(f"model: 11x11 views, {len(train)} steps of {', '.join(TRAIN)}; learned in {cpu:.2f} s CPU")
    print("| test world (17x17 view) | steps | next-cell acc | unknown | exact |")
    print("|---|---:|---:|---:|---:|")
    for w, ts in tests.items():
        cells = right = unknown = exact = 0
        for t in ts:
            p = m.predict(t.percept, t.action)
            cells += len(p)
            right += sum(a == b for a, b in zip(p, t.next))
            unknown += sum(a is None for a in p)
            exact += tuple(p) == tuple(t.next)
        print(f"| {w} | {len(ts)} | {right / cells:.4f} | {unknown / cells:.4f} | {exact / len(ts):.3f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", nargs="+", default=DEFAULT)
    ap.add_argument("--orders", nargs="+", default=["shallowest"])
    ap.add_argument("--one", nargs=2, metavar=("CONFIG", "ORDER"), help=argparse.SUPPRESS)
    ap.add_argument("--transfer", action="store_true", help="the cross-size table instead")
    args = ap.parse_args()
    if args.transfer:
        transfer()
        return
    if args.one:
        one(*args.one)
        return
    print("| view | data | cells | distinct | order | build wall s | cpu s | peak MB | next-cell acc | unknown | exact |")
    print("|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|")
    for config in args.configs:
        for order in args.orders:
            r = subprocess.run([sys.executable, __file__, "--one", config, order],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print(f"| {config} | {order} | failed: {r.stderr.strip().splitlines()[-1]} |")
                continue
            d = json.loads(r.stdout.strip().splitlines()[-1])
            kind, side, steps = config.split(":")
            print(f"| {side}x{side} {kind} | {steps} steps | {d['cells']} | {d['distinct']} | {order} "
                  f"| {d['wall']:.2f} | {d['cpu']:.2f} | {d['peak_mb']:.0f} | {d['acc']:.5f} "
                  f"| {d['unknown']:.5f} | {d['exact']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
