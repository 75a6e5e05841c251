"""Learning time against the size of the vocabulary: `lead1 learn` on a 1x2 world of many labels.

    .venv/bin/python benchmarks/bench_vocabulary.py                      # 2,000 .. 16,000 labels
    .venv/bin/python benchmarks/bench_vocabulary.py --labels 2000 8000 --orders paper

The world of issue 24's report: a 1x2 view, one action, and N distinct labels, each
transition showing new ones (line i: percept [v(2i), v(2i+1)], next [v(2i+1), v(2i+2)];
N/2 transitions). Each `lead1 learn` runs in a fresh process (`python -m lead1.cli`, the
package on this interpreter's path, so `PYTHONPATH` picks the code measured); its CPU
seconds (user + system) and peak memory (maximum resident set) are the process's, from
os.wait4: reading the file, the build and writing the model included.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def write_transitions(path: Path, labels: int) -> None:
    with path.open("w") as f:
        for i in range(labels // 2):
            lab = [f"v{(2 * i + k) % labels}" for k in range(3)]
            f.write(json.dumps({"shape": [1, 2], "percept": lab[:2], "action": "go",
                                "next": lab[1:]}) + "\n")


def learn(transitions: Path, order: str, out: Path) -> tuple[float, float, float]:
    """One `lead1 learn` in a fresh process: (CPU s, wall s, peak MB)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "lead1.cli", "learn", str(transitions),
                             "--search", order, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"lead1 learn failed: {err.strip()}")
    return usage.ru_utime + usage.ru_stime, wall, usage.ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--labels", type=int, nargs="+", default=[2000, 4000, 8000, 16000])
    ap.add_argument("--orders", nargs="+", default=["paper", "shallowest"])
    args = ap.parse_args()
    print("| labels | transitions | order | CPU s | wall s | peak MB |")
    print("|---:|---:|---|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.labels:
            t = Path(tmp) / f"t{n}.jsonl"
            write_transitions(t, n)
            for order in args.orders:
                cpu, wall, mb = learn(t, order, Path(tmp) / f"m{n}{order}.pl")
                print(f"| {n:,} | {n // 2:,} | `{order}` | {cpu:.2f} | {wall:.2f} | {mb:.0f} |",
                      flush=True)


if __name__ == "__main__":
    main()
