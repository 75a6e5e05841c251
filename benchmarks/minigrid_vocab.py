"""Open vocabularies on a world the project never saw: MiniGrid, egocentric and rotated.

    .venv/bin/pip install minigrid            # not a default dependency of lead1
    .venv/bin/python benchmarks/minigrid_vocab.py [--out DIR] [--train-seeds 30] [--steps 120]

Protocol: for each world (MiniGrid-LavaGapS5-v0, MiniGrid-Empty-Random-5x5-v0,
MiniGrid-DoorKey-5x5-v0; all 5x5 grids), a uniformly random policy over MiniGrid's six
actions (left, right, forward, pickup, drop, toggle; `done` is left out) runs `--steps`
steps from env.reset(seed=s) for each training seed s (resetting, unseeded, when an
episode ends); each step is a transition of lead1.envs.minigrid_view's percept: the 9x9 view
centred on the agent, rotated so that it faces up, `outside` beyond the grid, then the
attribute `carrying`. The transitions go to a transitions file, and the model is learned
by the CLI, `lead1 learn --search shallowest`. Measured on transitions from unseen seeds
(other layouts and start states): next-cell accuracy and exact percepts as `lead1 predict`
reports them; the model file is then consulted in a plain swipl process, which must answer
next/4 exactly as `lead1 predict` did, cell by cell; `lead1 rules show --action forward`
must speak of forward and never of up or down; `lead1 rules diff` of the LavaGap model
and the Empty model must name lava.

Target: >= 99% next-cell accuracy on the unseen seeds in every world.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from lead1.envs.minigrid_view import ACTIONS, minigrid_percept, minigrid_shape  # noqa: E402
from lead1.model.transitions import Transition, write_transitions  # noqa: E402

WORLDS = {"lavagap": "MiniGrid-LavaGapS5-v0",
          "empty": "MiniGrid-Empty-Random-5x5-v0",
          "doorkey": "MiniGrid-DoorKey-5x5-v0"}


def record(env_id: str, seeds, steps: int) -> list[Transition]:
    """Random-policy transitions of the world ``env_id``, ``steps`` from each seed."""
    import numpy as np

    from lead1.envs.registration import make

    env = make(env_id)          # a MiniGrid id registers MiniGrid's ids first
    out = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        env.reset(seed=seed)
        shape = minigrid_shape(env)
        p = minigrid_percept(env)
        for _ in range(steps):
            a = int(rng.integers(len(ACTIONS)))
            _, _, terminated, truncated, _ = env.step(a)
            n = minigrid_percept(env)
            out.append(Transition(shape, p, ACTIONS[a], n, attributes=("carrying",)))
            if terminated or truncated:
                env.reset()
                n = minigrid_percept(env)
            p = n
    env.close()
    return out


def lead1(work: Path, *args) -> subprocess.CompletedProcess:
    """The CLI, run in ``work`` (file names relative to it)."""
    exe = Path(sys.executable).with_name("lead1")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "lead1.cli"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True,
                          timeout=1800, cwd=work)


def swipl() -> str:
    venv = Path(sys.prefix) / "bin" / "swipl"
    return str(venv) if venv.exists() else (shutil.which("swipl") or "swipl")


def plain_answers(model_file: Path, ts, work: Path) -> list[list]:
    """next/4 of the model file in a plain swipl, every cell of every probe."""
    facts = work / "probe_facts.pl"
    with facts.open("w") as f:
        for t in ts:
            f.write("q([%s], %s).\n" % (", ".join(f"'{x}'" for x in t.percept), t.action))
    goal = (f"consult('{model_file}'), consult('{facts}'), "
            "shape(H, W), attributes(As), length(As, K), N is H*W + K, numlist(1, N, Cs), "
            "forall(q(P, A), ( maplist([C, L]>>(next(C, A, P, L0) -> L = L0 ; L = null), Cs, Ls), "
            "atomic_list_concat(Ls, ' ', S), writeln(S) ))")
    proc = subprocess.run([swipl(), "-q", "-g", goal, "-t", "halt"], capture_output=True,
                          text=True, timeout=600)
    if proc.returncode != 0:
        raise SystemExit(f"plain swipl failed: {proc.stderr}")
    return [[None if x == "null" else x for x in line.split()] for line in proc.stdout.splitlines()]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="keep the files here")
    ap.add_argument("--train-seeds", type=int, default=30)
    ap.add_argument("--test-seeds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=120)
    args = ap.parse_args()
    try:
        import minigrid  # noqa: F401
    except ImportError:
        print("minigrid_vocab: needs the minigrid package (`.venv/bin/pip install minigrid`); "
              "it is not a default dependency of lead1", file=sys.stderr)
        return 2
    work = args.out or Path(tempfile.mkdtemp(prefix="lead1-minigrid-"))
    work.mkdir(parents=True, exist_ok=True)
    train_seeds = range(args.train_seeds)
    test_seeds = range(1000, 1000 + args.test_seeds)
    ok = True
    models = {}
    print(f"| world | train transitions | distinct | learn s | test transitions | "
          f"next-cell accuracy | exact percepts | plain swipl = predict |")
    print("|---|---|---|---|---|---|---|---|")
    for name, env_id in WORLDS.items():
        train, test = work / f"{name}_train.jsonl", work / f"{name}_test.jsonl"
        tr = record(env_id, train_seeds, args.steps)
        te = record(env_id, test_seeds, args.steps)
        write_transitions(train, tr)
        write_transitions(test, te)
        model = work / f"{name}.pl"
        t0 = time.perf_counter()
        r = lead1(work, "learn", train.name, "--out", model.name, "--search", "shallowest")
        secs = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"lead1 learn failed: {r.stderr}")
        distinct = re.search(r"(\d+) distinct instances", r.stderr).group(1)
        r = lead1(work, "predict", model.name, test.name)
        if r.returncode != 0:
            raise SystemExit(f"lead1 predict failed: {r.stderr}")
        preds = [json.loads(line)["next"] for line in r.stdout.splitlines()]
        right = sum(p == n for pr, t in zip(preds, te) for p, n in zip(pr, t.next))
        cells = sum(len(t.next) for t in te)
        exact = sum(pr == list(t.next) for pr, t in zip(preds, te))
        same = plain_answers(model, te, work) == preds
        ok &= same and right / cells >= 0.99
        models[name] = model
        print(f"| {env_id} | {len(tr)} | {distinct} | {secs:.1f} | {len(te)} | "
              f"{right / cells:.2%} ({right}/{cells}) | {exact}/{len(te)} | "
              f"{'yes' if same else 'NO'} |")
    print()
    shown = lead1(work, "rules", "show", models["lavagap"].name, "--action", "forward").stdout
    words = set(re.findall(r"[a-z]+", shown))
    speaks = "forward:" in shown and not words & {"up", "down"}
    ok &= speaks
    print(f"rules show --action forward (LavaGap): speaks of forward only: "
          f"{'yes' if speaks else 'NO'}; its first lines:")
    for line in shown.splitlines()[:6]:
        print("    " + line)
    diff = lead1(work, "rules", "diff", models["lavagap"].name, models["empty"].name).stdout
    # the label, not the file name lavagap.pl
    names = bool(re.search(r"\blava\b", diff.replace(models["lavagap"].name, "")))
    ok &= names
    print(f"rules diff LavaGap vs Empty: names lava: {'yes' if names else 'NO'}; "
          f"the lines naming it:")
    print("    " + diff.splitlines()[0])
    for line in [ln for ln in diff.splitlines()[1:]
                 if re.search(r"\blava\b", ln.replace(models["lavagap"].name, ""))][:6]:
        print("    " + line)
    print(f"\nfiles in {work}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
