"""World-model learner benchmark: build time, search work, transfer, incremental updates.

    .venv/bin/python benchmarks/bench_learner.py            # everything (a few minutes)
    .venv/bin/python benchmarks/bench_learner.py --quick    # 5x5 and 7x7 at 600 only
    .venv/bin/python benchmarks/bench_learner.py --builds 7x3000 9x3000   # builds beside CART

Protocol: random walks in 4 random layouts of the size (torus, egocentric view,
obstacle fraction 0.3, six labels), 600 or 3000 transitions; accuracy on every
(position, action) of 5 unseen layouts of the same size: next-cell accuracy (an
`unknown` counts as wrong) and the rate of exactly predicted percepts. Every full build
starts cold (a fresh model, no memo). Times are wall seconds of the one learn_model/2
call, and the process's CPU seconds for it (the embedded Prolog runs in this process):
a build from the stored experience, the learner's index of it included, the storing
not. For scikit-learn the same two clocks time the fit calls alone (the one-hot matrix
is built before). The peak MB column is the process's peak resident memory so far.

Tables:
  1. full builds, sizes 5/7/9 x 600/3000 transitions x orders paper / shallowest, and
     scikit-learn's DecisionTreeClassifier (one tree per cell, one-hot features of the
     percept and the action, fitted on the distinct triples; its fit time in the wall
     column) on the same data, if scikit-learn is installed (the `bench` extra);
  2. incremental updates at 7x7/3000: after the build, 300 transitions of a new layout
     are fed to update_model/5 one by one (what the agent does); median time of those
     that rebuilt trees (surprises), trees rebuilt per surprise, median over all;
  3. the `shallowest` research: plain shallowest (shallowest_plain) against shallowest
     with the frame rule, 5x5/600, five data seeds;
  4. a time limit honoured: the slowest paper build again with time_limit per tree.

Targets (2-core machine): full `paper` builds under 0.19 s (5x5/600), 7.5 s (7x7/3000) and
10 s (9x9/600); an update at 7x7/3000 under 50 ms median; `shallowest` >= 99% next-cell
accuracy at 5x5/600 and every percept exact at 1500.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from lead1.model import bridge
from lead1.envs.walks import every_transition, random_walks
from lead1.envs.world import ACTIONS, LABELS

MODEL = "bench_learner"


def walk(rng, size, n_layouts, n):
    """n random-walk transitions over n_layouts random layouts, as [percept, action, next]."""
    return [[list(p), a, list(q)] for p, a, q in random_walks(rng, size, n, n_layouts)]


def score(pred, truth):
    cells = sum(a == b for p, t in zip(pred, truth) for a, b in zip(p, t))
    total = sum(len(t) for t in truth)
    return cells / total, sum(p == t for p, t in zip(pred, truth)) / len(truth)


def fresh(triples):
    bridge.query_once("experience:clear_experience(M), tree:clear_model(M)", {"M": MODEL})
    bridge.query_once("experience:add_transitions(M, T, _)", {"M": MODEL, "T": triples})


def build(search, extra=None):
    """One cold full build; (wall, cpu, stats)."""
    bridge.query_once("tree:clear_memo(M)", {"M": MODEL})
    opts = {"M": MODEL, "S": search, "TL": (extra or {}).get("time_limit", "inf")}
    c0, t0 = time.process_time(), time.perf_counter()
    bridge.query_once("tree:learn_model(M, [search(S), time_limit(TL)])", opts)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    stats = bridge.query_once("tree:model_stats(M, D)", {"M": MODEL})["D"]
    return wall, cpu, stats


def predict(queries):
    return bridge.query_once("tree:predict_percepts(M, Q, N)", {"M": MODEL, "Q": queries})["N"]


def sklearn_run(train, queries, truth):
    """One DecisionTreeClassifier per cell on one-hot percept + action; (fit wall s, fit
    cpu s, acc, exact). The one-hot matrix is built before the clock starts (as the
    stored experience is, for LEAD1)."""
    try:
        from sklearn.tree import DecisionTreeClassifier
    except ImportError:
        return None
    vocab = {lab: i for i, lab in enumerate(LABELS)}
    act = {a: i for i, a in enumerate(ACTIONS)}
    n = len(train[0][0])

    def features(rows):
        x = np.zeros((len(rows), n * len(vocab) + len(act)), dtype=np.uint8)
        for r, (p, a) in enumerate(rows):
            for c, lab in enumerate(p):
                x[r, c * len(vocab) + vocab[lab]] = 1
            x[r, n * len(vocab) + act[a]] = 1
        return x

    # distinct triples, as LEAD1 stores them
    seen = {}
    for p, a, q in train:
        seen.setdefault((tuple(p), a), q)
    xs = features([[list(p), a] for p, a in seen])
    ys = np.array(list(seen.values()))
    xq = features(queries)
    c0, t0 = time.process_time(), time.perf_counter()
    trees = [DecisionTreeClassifier(random_state=0).fit(xs, ys[:, c]) for c in range(n)]
    fit, fit_cpu = time.perf_counter() - t0, time.process_time() - c0
    pred = np.stack([t.predict(xq) for t in trees], axis=1).tolist()
    acc, exact = score(pred, truth)
    return fit, fit_cpu, acc, exact


def peak_mb() -> float:
    """This process's peak resident memory so far, in MB (resource.getrusage; Linux
    reports kilobytes). Rows run in order in one process: a row's figure is the peak of
    everything up to and including it."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

def table_builds(console, configs):
    t = Table(title="Full builds (cold); accuracy on every transition of 5 unseen layouts")
    for col in ("size", "trans.", "distinct", "learner", "wall s", "cpu s", "nodes",
                "cache hits", "no tree", "next-cell acc", "exact percepts", "peak MB"):
        t.add_column(col, justify="right")
    slowest = None
    for size, n in configs:
        train = walk(np.random.default_rng(size * 100 + n), size, 4, n)
        queries, truth = every_transition(np.random.default_rng(1000 + size), size, 5)
        fresh(train)
        distinct = bridge.query_once("experience:transition_count(M, N)", {"M": MODEL})["N"]
        head = [f"{size}x{size}", str(n), str(distinct)]
        for search in ("paper", "shallowest"):
            wall, cpu, st = build(search)
            acc, exact = score(predict(queries), truth)
            notree = len(st["failed"]) + len(st["exhausted"])
            t.add_row(*head, search, f"{wall:.3f}", f"{cpu:.3f}", str(st["nodes"]),
                      str(st["cache_hits"]), str(notree), f"{acc:.4f}", f"{exact:.3f}",
                      f"{peak_mb():.0f}")
            if search == "paper" and (slowest is None or wall > slowest[2]):
                slowest = (size, n, wall, train)
        sk = sklearn_run(train, queries, truth)
        if sk is None:
            t.add_row(*head, "sklearn DT", "not installed", *["-"] * 6, f"{peak_mb():.0f}")
        else:
            t.add_row(*head, "sklearn DT", f"{sk[0]:.3f}", f"{sk[1]:.3f}", "-", "-", "0",
                      f"{sk[2]:.4f}", f"{sk[3]:.3f}", f"{peak_mb():.0f}", end_section=True)
    console.print(t)
    return slowest


def table_updates(console, size, n):
    t = Table(title=f"Incremental updates at {size}x{size}/{n}: 300 transitions of a new layout")
    for col in ("order", "updates", "surprises", "trees / surprise", "median surprise ms",
                "max ms", "median all ms", "acc after (new layout)", "peak MB"):
        t.add_column(col, justify="right")
    train = walk(np.random.default_rng(size * 100 + n), size, 4, n)
    new = walk(np.random.default_rng(99), size, 1, 300)
    queries, truth = every_transition(np.random.default_rng(1000 + size), size, 5)
    for search in ("paper", "shallowest"):
        fresh(train)
        build(search)
        times, surprise, rebuilt = [], [], []
        for p, a, q in new:
            t0 = time.perf_counter()
            r = bridge.query_once("tree:update_model(M, P, A, N, R)",
                                  {"M": MODEL, "P": p, "A": a, "N": q})["R"]
            ms = 1000 * (time.perf_counter() - t0)
            times.append(ms)
            if r:
                surprise.append(ms)
                rebuilt.append(len(r))
        acc, _ = score(predict(queries), truth)
        t.add_row(search, str(len(times)), str(len(surprise)),
                  f"{statistics.mean(rebuilt):.1f}" if rebuilt else "-",
                  f"{statistics.median(surprise):.1f}" if surprise else "-",
                  f"{max(times):.1f}", f"{statistics.median(times):.2f}", f"{acc:.4f}",
                  f"{peak_mb():.0f}")
    console.print(t)


def table_research(console, seeds):
    t = Table(title="shallowest research: 5x5, 600 transitions, 4 layouts; 5 unseen layouts")
    for col in ("data seed", "shallowest_plain acc", "plain exact", "shallowest acc",
                "shallowest exact", "paper acc", "peak MB"):
        t.add_column(col, justify="right")
    for seed in seeds:
        train = walk(np.random.default_rng(seed), 5, 4, 600)
        queries, truth = every_transition(np.random.default_rng(1000 + seed), 5, 5)
        fresh(train)
        row = [str(seed)]
        res = {}
        for search in ("shallowest_plain", "shallowest", "paper"):
            build(search)
            res[search] = score(predict(queries), truth)
        row += [f"{res['shallowest_plain'][0]:.4f}", f"{res['shallowest_plain'][1]:.3f}",
                f"{res['shallowest'][0]:.4f}", f"{res['shallowest'][1]:.3f}",
                f"{res['paper'][0]:.4f}", f"{peak_mb():.0f}"]
        t.add_row(*row)
    console.print(t)


def table_time_limit(console, slowest, limit):
    size, n, wall0, train = slowest
    fresh(train)
    wall, cpu, st = build("paper", {"time_limit": limit})
    t = Table(title=f"Time limit honoured: {size}x{size}/{n} paper, time_limit({limit}) per tree")
    for col in ("unlimited wall s", "limited wall s", "cells out of time", "trees", "peak MB"):
        t.add_column(col, justify="right")
    t.add_row(f"{wall0:.3f}", f"{wall:.3f}", str(len(st["exhausted"])), str(st["trees"]),
              f"{peak_mb():.0f}")
    console.print(t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5x5 and 7x7 at 600 only")
    ap.add_argument("--builds", nargs="+", metavar="SIZExN",
                    help="only the full-build table, for these configurations (e.g. 7x3000 9x3000)")
    args = ap.parse_args()
    console = Console(width=150)
    bridge.janus()
    if args.builds:
        table_builds(console, [tuple(int(x) for x in b.split("x")) for b in args.builds])
        return
    if args.quick:
        configs = [(5, 600), (7, 600)]
    else:
        configs = [(s, n) for s in (5, 7, 9) for n in (600, 3000)]
    slowest = table_builds(console, configs)
    if args.quick:
        table_updates(console, 5, 600)
        table_research(console, [0, 1])
    else:
        table_updates(console, 7, 3000)
        table_research(console, [0, 1, 2, 3, 4])
        table_time_limit(console, slowest, 0.02)
    bridge.query_once("experience:clear_experience(M), tree:clear_model(M)", {"M": MODEL})


if __name__ == "__main__":
    main()
