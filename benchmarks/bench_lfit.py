"""LEAD1 beside PyLFIT (PRIDE, GULA) on the Boolean networks of PyLFIT's benchmark.

    .venv/bin/pip install -e '.[lfit]'                      # pylfit 0.5.1
    .venv/bin/python benchmarks/bench_lfit.py --networks DIR --out runs/lfit.jsonl

DIR holds the networks' files (``NAME.bnet`` / ``NAME.net``, any depth below DIR):
PyLFIT's ``tests/benchmarks/boolean_networks/`` (repository Tony-sama/pylfit, commit
c5887eb973058d3a1424d89d27df7f69b291ce3b). ``--only NAME ...`` picks networks, ``--quick``
the small ones only.

Protocol: PyLFIT's ``tests/evaluations/mlj2020/mlj2020_bn_benchmarks.py``, accuracy
experiment, mode ``all_from_init_states`` with train size 0.8 (read at that commit; no
code taken): the network's synchronous transitions from every one of its 2^n states
(``lead1.networks.bnet``; for networks of more than ``--sample`` states, 100,000 by
default, that many distinct states drawn with the seed), the initial states shuffled
(seeded), the transitions of the first 80% to train on and of the other 20% to test;
accuracy = pylfit's ``accuracy_score_from_predictions``: 1 - the mean absolute error of
the predicted probability of every value of every variable over the held-out initial
states. PRIDE and GULA are fitted as the protocol fits them (a WDMVLP,
``compile(algorithm=...)``, ``fit``) and their predicted probabilities scored as pylfit's
``accuracy_score`` scores them; LEAD1 predicts one value per variable (probability 1 for
it, 0 for the other; 0.5 for both where a tree gives no prediction), scored the same
way (:func:`protocol_accuracy`: pylfit's formula in linear time, checked equal to
pylfit's own function wherever the test set is small enough for it). The mlj2020 script
averages ``run_tests`` runs (10 in its paper's runs); ``--runs`` sets ours (1 by
default, the seeds of run r being ``seed + r``).

Every learner runs in this one process on the same split: LEAD1 in the paper's order
at the paper's MaxDepth 3, and at ``--max-depth auto`` in the paper's and the
``shallowest`` order, the latter also with 5 s a cell (a cell out of time keeps a tree:
the configuration that finishes remy_tumorigenesis); PRIDE; GULA. Per learner: the CPU seconds (and wall seconds) of
the learning call alone, in this process: LEAD1's ``WorldModel.learn()`` (its index of
the stored instances built and every cell's tree searched, in the embedded Prolog),
pylfit's ``fit()``; on both sides the data are made ready before the clocks start (the
transitions stored in LEAD1's model by ``add_many``, reported apart as
``store_cpu_seconds``; pylfit's dataset built, its WDMVLP made and compiled). Then the
peak resident memory of the process during the learning call (Linux's VmHWM, reset
before it through /proc/self/clear_refs; the process's size, LEAD1's and pylfit's own
data included), the held-out accuracy, and ``exact``: whether the functions learned
from the training states equal the true ones on all 2^n states (LEAD1: its trees, read
as functions by ``lead1.networks.functions``, compared with the network's on every
assignment of the variables either mentions; pylfit: its model's most probable value on
every state, for networks of at most ``--exact-max`` variables, else not checked);
``exact_all``, for LEAD1 up to ``--exact-max`` variables: the same, learned from the
transitions of all 2^n states (not timed). ``--via-cli DIR`` runs LEAD1 as a user does
instead: ``lead1 bnet``, ``lead1 learn`` and ``lead1 predict`` in fresh processes on the
same split (timed: the ``lead1 learn`` process, its start and file reading included).
A fit of under a CPU second (milliseconds on the 7-variable networks, within a shared
machine's noise) is repeated from scratch, up to ``--repeat`` times (9), on both sides,
and timed by the median; the first fit's model is the one scored. pylfit's fits are
bounded by ``--lfit-timeout`` CPU seconds (the mlj2020 script bounds them by a SIGALRM
of wall seconds; CPU seconds, ITIMER_PROF, give pylfit the same work on a loaded
machine); GULA is run up to ``--gula-max`` variables. pylfit's rules depend on the order
of Python sets of strings, which the hash seed sets: the script runs itself with
PYTHONHASHSEED set to ``--seed`` so that a run repeats their figures. Both clocks are
recorded: wall seconds and the process's CPU seconds (LEAD1's Prolog runs in this
process, so both count it); on a shared machine the CPU seconds are the comparable
figure.

Output: one JSON row per (network, run, learner) in ``--out`` (whole; LEAD1's rows also
hold ``nodes``, the nodes its search expanded in the learn), then a markdown table on
stdout.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from lead1.model.vocabulary import Vocabulary
from lead1.model.world_model import WorldModel
from lead1.networks.bnet import LABELS, STEP, all_states, read_network, sample_states, state_labels
from lead1.networks.functions import functions_equal, network_functions

PYLFIT_COMMIT = "c5887eb973058d3a1424d89d27df7f69b291ce3b"
SMALL = ["xiao_wnt5a", "randomnet_n7k3", "n7s3", "arellano_rootstem", "faure_cellcycle",
         "n12c5", "saadatpour_guardcell", "fission_yeast", "budding_yeast"]
LARGE = ["randomnet_n15k3", "dinwoodie_life", "irons_yeast", "dahlhaus_neuroplastoma",
         "remy_tumorigenesis", "klamt_tcr", "grieco_mapk"]
#: (label, search order, max depth, seconds per tree or None): the last, `auto` with a time
#: limit per cell, is the one that finishes on every network (remy_tumorigenesis' deep
#: cells run out of it and keep a greedy tree; docs/networks.md)
LEAD1_CONFIGS = [("LEAD1 paper d3", "paper", 3, None),
                 ("LEAD1 paper auto", "paper", "auto", None),
                 ("LEAD1 shallowest auto", "shallowest", "auto", None),
                 ("LEAD1 shallowest auto 5s", "shallowest", "auto", 5.0)]


class Timeout(Exception):
    """pylfit's fit ran past --lfit-timeout."""


def _alarm(signum, frame):
    raise Timeout()


def reset_peak() -> None:
    """Reset the process's peak resident memory (VmHWM) to its current size."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


def peak_mb() -> float:
    text = Path("/proc/self/status").read_text()
    return int(re.search(r"VmHWM:\s+(\d+)", text).group(1)) / 1024


def find_networks(root: Path) -> dict[str, Path]:
    return {p.stem: p for p in sorted(root.rglob("*")) if p.suffix in (".bnet", ".net")}


def split(states: np.ndarray, seed: int):
    """The protocol's split: initial states shuffled, the first 80% to train on."""
    order = np.random.default_rng(seed).permutation(len(states))
    cut = max(1, int(0.8 * len(states)))
    return states[order[:cut]], states[order[cut:]]


def protocol_accuracy(p0: np.ndarray, p1: np.ndarray, truth: np.ndarray) -> float:
    """pylfit's accuracy_score_from_predictions for deterministic transitions, in
    linear time (pylfit's groups the transitions by initial state in quadratic time,
    hours at 20,000 test states): 1 - the mean over the initial states of the mean
    absolute error of the predicted probabilities ``p0``/``p1`` (one row a state, one
    column a variable) of the values 0 and 1 against the true next values ``truth``.
    Checked equal to pylfit's on the networks with at most CHECK_METRIC test states."""
    t = truth.astype(float)
    # pylfit's mean runs over every (variable, value): two per variable
    err = np.abs((1 - t) - p0) + np.abs(t - p1)
    return float(1.0 - err.mean() / 2)


#: networks with at most this many test states are also scored by pylfit's own function
CHECK_METRIC = 300


def pylfit_accuracy(predictions: dict, test_p, test_q, names) -> float:
    from pylfit.postprocessing import accuracy_score_from_predictions

    return float(accuracy_score_from_predictions(predictions, lfit_dataset(test_p, test_q, names)))


def scored(predictions: dict, test_p, test_q, names) -> float:
    """The protocol's accuracy of ``predictions`` ({state: {var_t: {value: p}}})."""
    p0 = np.array([[predictions[tuple(s)][n + "_t"]["0"] for n in names] for s in test_p])
    p1 = np.array([[predictions[tuple(s)][n + "_t"]["1"] for n in names] for s in test_p])
    acc = protocol_accuracy(p0, p1, np.array(test_q) == "1")
    if len(test_p) <= CHECK_METRIC:
        ref = pylfit_accuracy(predictions, test_p, test_q, names)
        assert abs(acc - ref) < 1e-9, (acc, ref)
    return acc


def lfit_dataset(p, q, names):
    from pylfit.datasets import DiscreteStateTransitionsDataset

    features = [(n + "_t_1", list(LABELS)) for n in names]
    targets = [(n + "_t", list(LABELS)) for n in names]
    data = [(np.array(a), np.array(b)) for a, b in zip(p, q)]
    return DiscreteStateTransitionsDataset(data, features, targets)


#: fits of fewer CPU seconds are repeated (up to --repeat times) and timed by the median:
#: a single fit of milliseconds is within the noise of a shared machine
REPEAT_BELOW = 1.0


def again(cpus: list, repeat: int) -> bool:
    """Whether to fit once more: fewer than ``repeat`` fits so far, each of them short."""
    return len(cpus) < repeat and max(cpus) < REPEAT_BELOW


def median(xs: list) -> float:
    return float(np.median(xs))


def lead1_exact(model, net) -> bool | None:
    """Whether ``model``'s trees, read as functions, equal the network's on all 2^n
    states (None: a tree with a region of no prediction, or no tree: not the true one)."""
    fs = network_functions(model)
    verdicts = [False if f["function"] is None else functions_equal(f["function"], g, net.size)
                for f, g in zip(fs, net.functions)]
    return None if None in verdicts else all(verdicts)


def run_lead1(label, search, depth, net, train_p, train_q, test_p, test_q, exact_max,
              repeat=1, time_limit=None):
    """One LEAD1 row. Timed: the learning call, ``WorldModel.learn()`` (one bridge call:
    the index of the stored instances is built and every cell's tree searched), in this
    process; the model made and its transitions stored (``add_many``, passing them to
    Prolog) before the clocks start, as pylfit's dataset and model are made before its
    ``fit`` is timed; that storing is reported apart (``store_cpu_seconds``). A fit of
    less than REPEAT_BELOW CPU seconds is repeated (``again``) and timed by the median."""
    names = net.names
    vocab = Vocabulary((0, 0), (STEP,), LABELS, names)
    cpus, walls = [], []
    while True:
        # a fresh model each time: nothing (memo, index) kept from the last fit
        model = WorldModel("bench_lfit", vocab, max_depth=depth, search=search,
                           time_limit=time_limit)
        s0 = time.process_time()
        model.add_many((p, STEP, q) for p, q in zip(train_p, train_q))
        store_cpu = time.process_time() - s0
        reset_peak()
        c0, t0 = time.process_time(), time.perf_counter()
        model.learn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        peak = peak_mb()
        if not again(cpus, repeat):
            break
    seconds, cpu = median(walls), median(cpus)
    stats = model.stats()
    predictions = {}
    for p in test_p:
        pred = model.predict(p, STEP)
        predictions[tuple(p)] = {
            n + "_t": ({"0": 0.5, "1": 0.5} if v is None else
                       {"0": float(v == "0"), "1": float(v == "1")})
            for n, v in zip(names, pred)}
    acc = scored(predictions, test_p, test_q, names)
    exact = lead1_exact(model, net)
    depth_of = max(f["depth"] for f in network_functions(model))
    model.clear()
    row = {"learner": label, "seconds": seconds, "cpu_seconds": cpu, "cpu_runs": cpus,
           "store_cpu_seconds": store_cpu, "peak_mb": peak, "accuracy": acc,
           "exact": exact, "without_tree": len(stats["without_tree"]),
           "nodes": stats["learner"].get("nodes"),
           "max_tree_depth": depth_of, "exact_all": None}
    if net.size <= exact_max:
        # the target's "recovered exactly from all 2^n transitions": learned from every
        # state's transition (not timed), read as functions
        states = all_states(net.size)
        model = WorldModel("bench_lfit", vocab, max_depth=depth, search=search,
                           time_limit=time_limit)
        model.add_many((p, STEP, q) for p, q in
                       zip(state_labels(states), state_labels(net.step(states))))
        model.learn()
        row["exact_all"] = lead1_exact(model, net)
        model.clear()
    return row


def lead1_cli(*args):
    """Run ``lead1 ARGS`` (the venv's, the checkout's code) in a fresh process; its
    resource usage alone (``os.wait4``: CPU seconds, peak resident size)."""
    import tempfile

    cmd = [sys.executable, "-m", "lead1.cli", *map(str, args)]
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            err.seek(0)
            sys.exit(f"bench_lfit: {' '.join(cmd)}: {err.read().decode().strip()}")
    return usage


def run_lead1_cli(label, search, depth, net, path, states, seed, workdir: Path,
                  time_limit=None):
    """One LEAD1 row through the command line, as a user runs it: ``lead1 bnet`` writes
    the network's transitions (checked equal to this script's), split as the protocol
    splits (the same states as pylfit's rows), ``lead1 learn`` the training file,
    ``lead1 predict`` the held-out one. Timed: the ``lead1 learn`` process (CPU seconds
    of the child: Python's start, reading, storing, learning, writing the model)."""
    from lead1.model.world_model import load_model_file

    workdir.mkdir(parents=True, exist_ok=True)
    every = workdir / "all.jsonl"
    if len(states) == 1 << net.size:
        lead1_cli("bnet", path, "--out", every)
    else:
        lead1_cli("bnet", path, "--out", every, "--states", len(states), "--seed", seed)
    lines = every.read_text().splitlines()
    rows = [json.loads(line) for line in lines]
    assert [r["percept"] for r in rows] == state_labels(states)
    assert [r["next"] for r in rows] == state_labels(net.step(states))
    order = np.random.default_rng(seed).permutation(len(states))
    cut = max(1, int(0.8 * len(states)))
    train, test = workdir / "train.jsonl", workdir / "test.jsonl"
    train.write_text("".join(lines[i] + "\n" for i in order[:cut]))
    test.write_text("".join(lines[i] + "\n" for i in order[cut:]))
    model_file, pred_file = workdir / "model.pl", workdir / "pred.jsonl"
    t0 = time.perf_counter()
    limit = () if time_limit is None else ("--time-limit", time_limit)
    usage = lead1_cli("learn", train, "--out", model_file, "--search", search,
                      "--max-depth", depth, *limit)
    seconds = time.perf_counter() - t0
    cpu, peak = usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024
    lead1_cli("predict", model_file, test, "--out", pred_file)
    preds = [json.loads(line)["next"] for line in pred_file.read_text().splitlines()]
    test_rows = [rows[i] for i in order[cut:]]
    test_p = [r["percept"] for r in test_rows]
    test_q = [r["next"] for r in test_rows]
    names = net.names
    predictions = {tuple(p): {n + "_t": ({"0": 0.5, "1": 0.5} if v is None else
                                         {"0": float(v == "0"), "1": float(v == "1")})
                              for n, v in zip(names, pred)}
                   for p, pred in zip(test_p, preds)}
    acc = scored(predictions, test_p, test_q, names)
    model = load_model_file(model_file, "bench_lfit_cli")
    exact = lead1_exact(model, net)
    return {"learner": label + " (CLI)", "seconds": seconds, "cpu_seconds": cpu,
            "peak_mb": peak, "accuracy": acc, "exact": exact, "exact_all": None}


def run_lfit(algorithm, net, train_p, train_q, test_p, test_q, timeout, exact_max, repeat=1):
    from pylfit.models import WDMVLP

    names = net.names
    train = lfit_dataset(train_p, train_q, names)
    row = {"learner": algorithm.upper(), "timeout": timeout, "exact_all": None}
    models = []
    # timed: the learning call, fit(); the dataset and the model made before, as
    # LEAD1's transitions are stored before its learn() is timed
    cpus, walls = [], []
    while True:
        model = WDMVLP(features=train.features, targets=train.targets)
        model.compile(algorithm=algorithm)
        reset_peak()
        # the bound is CPU seconds of this process (ITIMER_PROF), not wall seconds: on a
        # loaded machine a wall clock would stop pylfit after a small share of a core
        signal.signal(signal.SIGPROF, _alarm)
        signal.setitimer(signal.ITIMER_PROF, timeout)
        c0, t0 = time.process_time(), time.perf_counter()
        try:
            model.fit(dataset=train)
            signal.setitimer(signal.ITIMER_PROF, 0)
        except Timeout:
            row.update(seconds=None, cpu_seconds=time.process_time() - c0,
                       peak_mb=peak_mb(), accuracy=None, exact=None,
                       status=f"stopped at {timeout} CPU s")
            return row
        finally:
            signal.setitimer(signal.ITIMER_PROF, 0)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        peak = peak_mb()
        models.append(model)
        if not again(cpus, repeat):
            break
    row.update(seconds=median(walls), cpu_seconds=median(cpus), cpu_runs=cpus,
               peak_mb=peak, status="ok")

    def accuracy(m):
        pred = m.predict([list(x) for x in test_p])
        return scored({s: {v: {x: pv[x][0] for x in LABELS} for v, pv in item.items()}
                       for s, item in pred.items()}, test_p, test_q, names)
    # the first fit's model is scored, as one fit of the protocol (the repeated fits'
    # accuracies kept beside it: pylfit's rules depend on the order of Python sets,
    # fixed within a process by the hash seed, see main)
    model = models[0]
    row["accuracy"] = accuracy(model)
    row["accuracy_runs"] = [accuracy(m) for m in models]
    row["exact"] = None
    if net.size <= exact_max:
        states = all_states(net.size)
        truth = state_labels(net.step(states))
        pred = model.predict(state_labels(states))
        ok = True
        for s, t in zip(state_labels(states), truth):
            item = pred[tuple(s)]
            for n, v in zip(names, t):
                pv = item[n + "_t"]
                other = "1" if v == "0" else "0"
                if not pv[v][0] > pv[other][0]:
                    ok = False
                    break
            if not ok:
                break
        row["exact"] = ok
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--networks", required=True, type=Path,
                    help="directory with the networks' .bnet/.net files (PyLFIT's "
                         "tests/benchmarks/boolean_networks/)")
    ap.add_argument("--only", nargs="*", default=None, help="network names (default: all 16)")
    ap.add_argument("--quick", action="store_true", help="the nine small networks only")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sample", type=int, default=100_000,
                    help="states drawn for networks with more (default 100000)")
    ap.add_argument("--lfit-timeout", type=float, default=600,
                    help="CPU seconds per pylfit fit (default 600)")
    ap.add_argument("--gula-max", type=int, default=13, help="most variables GULA is run on")
    ap.add_argument("--exact-max", type=int, default=13,
                    help="most variables pylfit's model is checked on all 2^n states")
    ap.add_argument("--no-lfit", action="store_true", help="LEAD1 only")
    ap.add_argument("--lead1", nargs="*", default=[c[0] for c in LEAD1_CONFIGS],
                    metavar="CONFIG", help="LEAD1's configurations (default: all four)")
    ap.add_argument("--repeat", type=int, default=9,
                    help=f"fits of under {REPEAT_BELOW:g} CPU s are repeated this often "
                         "(each from scratch) and timed by the median (default 9)")
    ap.add_argument("--via-cli", type=Path, default=None, metavar="DIR",
                    help="LEAD1 through `lead1 bnet`, `learn` and `predict` in fresh "
                         "processes (their files in DIR), not in this process")
    ap.add_argument("--out", type=Path, default=None, help="results file (JSON lines)")
    args = ap.parse_args(argv)
    if argv is None and os.environ.get("PYTHONHASHSEED") != str(args.seed):
        # pylfit's rules depend on the order of Python sets of strings, which the hash
        # seed sets: fixed, so that a run repeats PRIDE's and GULA's figures
        os.environ["PYTHONHASHSEED"] = str(args.seed)
        os.execv(sys.executable, [sys.executable, *sys.argv])

    found = find_networks(args.networks)
    names = args.only or (SMALL if args.quick else SMALL + LARGE)
    missing = [n for n in names if n not in found]
    if missing:
        sys.exit(f"bench_lfit: not in {args.networks}: {', '.join(missing)}")
    # start Prolog (and load the learner) before any clock runs
    WorldModel("bench_lfit", Vocabulary((0, 0), (STEP,), LABELS, ("x",))).clear()
    rows = []
    for name in names:
        net = read_network(found[name])
        n = net.size
        for run in range(args.runs):
            seed = args.seed + run
            if n < 63 and (1 << n) <= args.sample:
                states, how = all_states(n), "all"
            else:
                states, how = sample_states(n, args.sample, seed), f"sample {args.sample}"
            train_s, test_s = split(states, seed)
            train_p, test_p = state_labels(train_s), state_labels(test_s)
            train_q, test_q = state_labels(net.step(train_s)), state_labels(net.step(test_s))
            base = {"network": name, "variables": n, "states": how, "train": len(train_p),
                    "test": len(test_p), "run": run, "seed": seed}
            configs = [c for c in LEAD1_CONFIGS if c[0] in args.lead1]
            if args.via_cli:
                results = [run_lead1_cli(label, search, depth, net, found[name], states, seed,
                                         args.via_cli / name / label.replace(" ", "_"), limit)
                           for label, search, depth, limit in configs]
            else:
                results = [run_lead1(label, search, depth, net, train_p, train_q, test_p,
                                     test_q, args.exact_max, args.repeat, limit)
                           for label, search, depth, limit in configs]
            if not args.no_lfit:
                results.append(run_lfit("pride", net, train_p, train_q, test_p, test_q,
                                        args.lfit_timeout, args.exact_max, args.repeat))
                if n <= args.gula_max:
                    results.append(run_lfit("gula", net, train_p, train_q, test_p, test_q,
                                            args.lfit_timeout, args.exact_max, args.repeat))
            for r in results:
                row = {**base, **r}
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    if args.out:
        from lead1.outputs import write_lines

        write_lines(args.out, (json.dumps(r) for r in rows))
    print(table(rows))


def table(rows) -> str:
    def f(x, fmt):
        return "-" if x is None else format(x, fmt)
    yes = {True: "yes", False: "no", None: "-"}
    out = ["| network | n | states (train/test) | learner | learn CPU s | wall s | peak MB "
           "| held-out acc. | exact (train) | exact (all 2^n) |",
           "|---|---:|---|---|---:|---:|---:|---:|---|---|"]
    for r in rows:
        ok = r.get("status", "ok") == "ok"
        cpu = f(r.get("cpu_seconds"), ".3f") if ok else r["status"]
        acc = "-" if r["accuracy"] is None else f"{100 * r['accuracy']:.2f}%"
        out.append(f"| {r['network']} | {r['variables']} | {r['states']} "
                   f"({r['train']}/{r['test']}) | {r['learner']} | {cpu} | "
                   f"{f(r['seconds'], '.2f')} | {r['peak_mb']:.0f} | {acc} | "
                   f"{yes[r['exact']]} | {yes[r.get('exact_all')]} |")
    return "\n".join(out)


if __name__ == "__main__":
    main()
