"""Knowing what the model does not know: wrong, unknown and exact rates over many data seeds.

    .venv/bin/python benchmarks/bench_knowing.py                  # 20 seeds, 5x5, 600 and 1500
    .venv/bin/python benchmarks/bench_knowing.py --seeds 5 --n 600 --orders shallowest

Protocol: for each data seed s, a random walk of N transitions over 4 random
5x5 torus layouts (lead1.envs.walks, generator seed s); the test is every (position, action) of
5 unseen layouts drawn next from the same generator (`--protocol split`: from a generator
of seed 1000 + s, as bench_learner.py does). Per predicted cell: `wrong` (a label that is
not the true one), `unknown` (the model abstains). `exact`: percepts with every cell right.
Targets: at 600, wrong <= 0.1% of cells on every seed with <= 2% unknown; at 1500, every
percept exact on every seed (shallowest; `paper` and `shallowest_plain` keep the paper's
`other` semantics). The order `shallowest:noabstain` is shallowest with abstain(false),
the frame rule alone.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from lead1.model import bridge
from lead1.envs.walks import every_transition, random_walks

MODEL = "bench_knowing"


def rates(pred, truth):
    wrong = unknown = cells = exact = 0
    for p, t in zip(pred, truth):
        ok = True
        for a, b in zip(p, t):
            cells += 1
            if a == "unknown":
                unknown += 1
                ok = False
            elif a != b:
                wrong += 1
                ok = False
        exact += ok
    return wrong / cells, unknown / cells, exact / len(truth)


def run(seed, n, size, orders, protocol):
    rng = np.random.default_rng(seed)
    train = [[list(p), a, list(q)] for p, a, q in random_walks(rng, size, n, 4)]
    if protocol == "split":
        rng = np.random.default_rng(1000 + seed)
    queries, truth = every_transition(rng, size, 5)
    bridge.query_once("experience:clear_experience(M), tree:clear_model(M)", {"M": MODEL})
    bridge.query_once("experience:add_transitions(M, T, _)", {"M": MODEL, "T": train})
    out = {}
    for order in orders:
        bridge.query_once("tree:clear_memo(M)", {"M": MODEL})
        t0 = time.perf_counter()
        search, _, no = order.partition(":")
        bridge.query_once("tree:learn_model(M, [search(S), abstain(B)])",
                          {"M": MODEL, "S": search, "B": "false" if no == "noabstain" else "true"})
        secs = time.perf_counter() - t0
        pred = bridge.query_once("tree:predict_percepts(M, Q, N)",
                                 {"M": MODEL, "Q": queries})["N"]
        out[order] = (*rates(pred, truth), secs)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--n", type=int, nargs="+", default=[600, 1500])
    ap.add_argument("--size", type=int, default=5)
    ap.add_argument("--orders", nargs="+", default=["paper", "shallowest"])
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--protocol", choices=("one", "split"), default="one",
                    help="one generator for training then test layouts (default), or the "
                         "test layouts from seed 1000 + s (bench_learner's)")
    args = ap.parse_args()
    console = Console(width=150)
    bridge.janus()
    for n in args.n:
        t = Table(title=f"{args.size}x{args.size}/{n}, 4 layouts; every transition of 5 unseen layouts; "
                        f"seeds {args.first_seed}..{args.first_seed + args.seeds - 1}, protocol {args.protocol}")
        for col in ("order", "seeds", "worst wrong %", "mean wrong %", "worst unknown %",
                    "mean unknown %", "worst exact %", "mean exact %", "mean build s"):
            t.add_column(col, justify="right")
        res = {o: [] for o in args.orders}
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for o, r in run(seed, n, args.size, args.orders, args.protocol).items():
                res[o].append(r)
        for o, rs in res.items():
            w, u, e, s = (np.array(x) for x in zip(*rs))
            t.add_row(o, str(len(rs)), f"{100 * w.max():.3f}", f"{100 * w.mean():.3f}",
                      f"{100 * u.max():.2f}", f"{100 * u.mean():.2f}",
                      f"{100 * e.min():.1f}", f"{100 * e.mean():.1f}", f"{s.mean():.3f}")
        console.print(t)
    bridge.query_once("experience:clear_experience(M), tree:clear_model(M)", {"M": MODEL})


if __name__ == "__main__":
    main()
