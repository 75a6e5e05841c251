"""Hostile runs of ``reproduce``, ``sweep`` and ``plot``, as first reported (issue 24,
defects 5, 8 and 14): every case runs the CLI as its own process, as a user would.

- 5: a results directory says what made it (``DIR/.lead1.json``): a sweep into a reproduce
  directory, a reproduce into a sweep's, or a second sweep file on one ``--out`` is one
  error line and changes nothing; ``plot --out D`` respects D's lock.
- 8: plans of a billion trials are generated as they run: memory stays small and SIGTERM
  stops the command at once; a sweep of too many settings is refused in one line.
- 14: Ray never waits minutes on a cluster that is not there: a stale
  ``ray_current_cluster`` file, ``--address auto`` naming a dead head, a bad
  ``RAY_ADDRESS``.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest


def lead1(*args, env=None, timeout=120) -> subprocess.CompletedProcess:
    """``lead1 ARGS`` as its own process."""
    return subprocess.run([sys.executable, "-m", "lead1.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=env)


def snapshot(directory: Path) -> dict:
    """Every file under ``directory``: its bytes and mode (but the lock's, which names the
    last command that held it)."""
    return {p.relative_to(directory): (p.read_bytes(), stat.S_IMODE(p.stat().st_mode))
            for p in sorted(directory.rglob("*")) if p.is_file() and p.name != ".lead1.lock"}


def one_error_line(r: subprocess.CompletedProcess, match: str) -> str:
    """The command failed with exactly one ``lead1: error:`` line on stderr, saying
    ``match``."""
    assert r.returncode == 1, (r.returncode, r.stderr)
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("lead1: error: "), r.stderr
    assert match in lines[0], lines[0]
    return lines[0]


SWEEP = "tasks = [1]\ntrials = 2\nepochs = 2\n[agents.qlearning]\nepsilon = [0.1, 0.3]\n"
REPRODUCE = ["--tasks", "1", "--agents", "adp", "--trials", "2", "--epochs", "2",
             "--jobs", "1"]


# --- 5. a results directory says what made it ------------------------------------------

def test_a_sweep_into_a_reproduce_directory_is_refused_and_the_count_stays(tmp_path):
    d = tmp_path / "D"
    r = lead1("reproduce", *REPRODUCE, "--out", d)
    assert r.returncode == 0, r.stderr
    (tmp_path / "s.toml").write_text(SWEEP)
    before = snapshot(d)
    one_error_line(lead1("sweep", tmp_path / "s.toml", "--out", d, "--jobs", "1"),
                   f"--out {d} holds the results of lead1 reproduce")
    assert snapshot(d) == before
    r = lead1("reproduce", *REPRODUCE, "--out", d)
    assert r.returncode == 0, r.stderr
    assert "0 trials run, 2 already finished, of 2" in r.stdout


def test_a_reproduce_into_a_sweep_directory_is_refused(tmp_path):
    d = tmp_path / "D"
    (tmp_path / "s.toml").write_text(SWEEP)
    r = lead1("sweep", tmp_path / "s.toml", "--out", d, "--jobs", "1")
    assert r.returncode == 0, r.stderr
    before = snapshot(d)
    one_error_line(lead1("reproduce", *REPRODUCE, "--out", d),
                   f"--out {d} holds the results of lead1 sweep {tmp_path / 's.toml'}")
    assert snapshot(d) == before


def test_two_sweep_files_on_one_out_do_not_pool_their_trials(tmp_path):
    d = tmp_path / "D"
    (tmp_path / "a.toml").write_text(SWEEP)
    (tmp_path / "b.toml").write_text(SWEEP.replace("trials = 2", "seeds = [7, 8]"))
    r = lead1("sweep", tmp_path / "a.toml", "--out", d, "--jobs", "1")
    assert r.returncode == 0, r.stderr
    before = snapshot(d)
    line = one_error_line(lead1("sweep", tmp_path / "b.toml", "--out", d, "--jobs", "1"),
                          f"--out {d} holds the results of lead1 sweep {tmp_path / 'a.toml'}")
    assert f"a sweep of {tmp_path / 'b.toml'} would pool its trials with them" in line
    assert snapshot(d) == before
    summary = [x for x in (d / "summary.md").read_text().splitlines() if x.startswith("| task0")]
    assert [x.split("|")[4].strip() for x in summary] == ["2", "2"]   # 2 trials a setting
    # the same sweep file resumes there
    r = lead1("sweep", tmp_path / "a.toml", "--out", d, "--jobs", "1")
    assert r.returncode == 0, r.stderr
    assert "0 trials run, 4 already finished, of 4" in r.stdout


def test_a_directory_made_before_manifests_is_told_by_its_rows(tmp_path):
    d = tmp_path / "D"
    r = lead1("reproduce", *REPRODUCE, "--out", d)
    assert r.returncode == 0, r.stderr
    (d / ".lead1.json").unlink()        # as a reproduce before this change left it
    (tmp_path / "s.toml").write_text(SWEEP)
    one_error_line(lead1("sweep", tmp_path / "s.toml", "--out", d, "--jobs", "1"),
                   f"--out {d} holds the results of lead1 reproduce")
    r = lead1("reproduce", *REPRODUCE, "--out", d)
    assert r.returncode == 0, r.stderr
    assert json.loads((d / ".lead1.json").read_text()) == {"made_by": "lead1 reproduce"}


def test_a_broken_manifest_is_one_line(tmp_path):
    d = tmp_path / "D"
    d.mkdir()
    (d / ".lead1.json").write_text("[1, 2")
    one_error_line(lead1("reproduce", *REPRODUCE, "--out", d),
                   f"{d / '.lead1.json'}: not a lead1 results directory's manifest")
    assert not (d / "results.jsonl").exists()


def test_plot_respects_the_lock_of_its_directory(tmp_path):
    d = tmp_path / "D"
    r = lead1("reproduce", *REPRODUCE, "--out", d)
    assert r.returncode == 0, r.stderr
    hold = ("import sys, time\nfrom lead1.outputs import dir_lock\n"
            "with dir_lock(sys.argv[1], 'lead1 reproduce'):\n"
            "    print('held', flush=True)\n    time.sleep(60)\n")
    holder = subprocess.Popen([sys.executable, "-c", hold, str(d)], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        before = snapshot(d)
        one_error_line(lead1("plot", d / "results.jsonl", "--out", d),
                       f"{d} is in use by pid {holder.pid} (lead1 reproduce, since")
        assert snapshot(d) == before
    finally:
        holder.kill()
        holder.wait()
    r = lead1("plot", d / "results.jsonl", "--out", d)
    assert r.returncode == 0, r.stderr


# --- 8. plans of a billion trials -------------------------------------------------------

def _peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmHWM")


def _run_then_terminate(args, results: Path, epochs: int) -> tuple[float, str]:
    """Start ``lead1 ARGS``, wait until it has written 3 more trials, SIGTERM it: (its peak
    memory in MB while it ran, its stderr). It must stop within 30 s, with exit 143."""
    def lines():
        return len(results.read_bytes().splitlines()) if results.exists() else 0

    start = lines()
    proc = subprocess.Popen([sys.executable, "-m", "lead1.cli", *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            if lines() >= start + 3 * epochs:
                break
            time.sleep(0.1)
        else:
            raise AssertionError("no 3 trials written in 90 s: the plan was listed first?")
        peak = _peak_rss_mb(proc.pid)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        assert time.monotonic() - t0 < 30
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == "lead1: terminated", err
    rows = [json.loads(x) for x in results.read_text().splitlines()]
    assert len(rows) % epochs == 0          # whole trials only
    return peak, err


def test_a_sweep_of_a_billion_trials_runs_in_small_memory_and_stops_on_sigterm(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text("tasks = [1]\ntrials = 1000000000\nepochs = 2\n[agents.qlearning]\n")
    peak, _ = _run_then_terminate(["sweep", spec, "--out", tmp_path / "D", "--jobs", "1"],
                                  tmp_path / "D" / "results.jsonl", 2)
    assert peak < 500, f"{peak:.0f} MB"


def test_a_reproduce_of_a_billion_trials_runs_in_small_memory_and_stops_on_sigterm(
        tmp_path):
    d = tmp_path / "D"
    peak, _ = _run_then_terminate(["reproduce", "--trials", "1000000000", "--tasks", "1",
                                   "--agents", "adp", "--epochs", "2", "--jobs", "2",
                                   "--out", d], d / "results.jsonl", 2)
    assert peak < 500, f"{peak:.0f} MB"
    # and the run resumes after the kill: the trials written are kept
    kept = len((d / "results.jsonl").read_text().splitlines()) // 2
    peak, _ = _run_then_terminate(["reproduce", "--trials", "1000000000", "--tasks", "1",
                                   "--agents", "adp", "--epochs", "2", "--jobs", "1",
                                   "--out", d], d / "results.jsonl", 2)
    rows = [json.loads(x) for x in (d / "results.jsonl").read_text().splitlines()]
    assert len({r["trial"] for r in rows}) == len(rows) // 2 > kept


def test_a_sweep_of_too_many_settings_is_one_line(tmp_path):
    eps = ", ".join(f"{i / 1000:g}" for i in range(1, 401))
    disc = ", ".join(f"{i / 1000:g}" for i in range(500, 900))
    spec = tmp_path / "s.toml"
    spec.write_text(f"tasks = [1]\n[agents.adp]\nepsilon = [{eps}]\ndiscount = [{disc}]\n")
    one_error_line(lead1("sweep", spec, "--out", tmp_path / "D"),
                   f"{spec}: field 'agents.adp': 160000 settings (the product of the swept "
                   f"values) are more than 100000")
    assert not (tmp_path / "D").exists()


# --- 14. Ray: no minutes of waiting on a cluster that is not there -----------------------

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def stale_ray(tmp_path):
    """A Ray temporary directory (``RAY_TMPDIR``, short: Ray's sockets live under it) whose
    ``ray/ray_current_cluster`` names a head that is gone, as a crashed ``ray start`` of
    another process leaves it; the environment that points Ray there."""
    pytest.importorskip("ray", reason="the ray extra is not installed: pip install -e '.[ray]'")
    root = Path(tempfile.mkdtemp(prefix="lr", dir="/tmp"))
    (root / "ray").mkdir()
    address = f"127.0.0.1:{_free_port()}"
    (root / "ray" / "ray_current_cluster").write_text(address + "\n")
    env = dict(os.environ, RAY_TMPDIR=str(root), RAY_USAGE_STATS_ENABLED="0")
    env.pop("RAY_ADDRESS", None)
    try:
        yield root, address, env
    finally:
        shutil.rmtree(root, ignore_errors=True)


RAY_RUN = ["reproduce", "--tasks", "1", "--agents", "adp", "--trials", "2", "--epochs", "2",
           "--executor", "ray"]


def test_ray_without_an_address_ignores_a_stale_cluster_file(stale_ray, tmp_path):
    root, _, env = stale_ray
    before = (root / "ray" / "ray_current_cluster").read_bytes()
    t0 = time.monotonic()
    r = lead1(*RAY_RUN, "--out", tmp_path / "D", env=env, timeout=240)
    assert r.returncode == 0, r.stderr
    assert time.monotonic() - t0 < 180
    assert "2 trials run, 0 already finished, of 2" in r.stdout
    assert "Failed to connect" not in r.stderr and "Traceback" not in r.stderr
    # the instance lived in a directory of its own, removed after the run
    assert sorted(p.name for p in root.iterdir()) == ["ray"]
    assert (root / "ray" / "ray_current_cluster").read_bytes() == before


def test_ray_auto_naming_a_dead_head_is_one_line_at_once(stale_ray, tmp_path):
    root, address, env = stale_ray
    t0 = time.monotonic()
    r = lead1(*RAY_RUN, "--address", "auto", "--out", tmp_path / "D", env=env, timeout=120)
    assert time.monotonic() - t0 < 60
    one_error_line(r, f"--executor ray: cannot connect to {address} (the cluster "
                      f"{root / 'ray' / 'ray_current_cluster'} names)")
    assert not (tmp_path / "D").exists()


def test_ray_auto_without_a_cluster_is_one_line(stale_ray, tmp_path):
    root, _, env = stale_ray
    (root / "ray" / "ray_current_cluster").unlink()
    one_error_line(lead1(*RAY_RUN, "--address", "auto", "--out", tmp_path / "D", env=env),
                   "--executor ray: cannot connect to auto: no cluster was started on this "
                   "machine by `ray start`")


def test_a_bad_ray_address_variable_is_one_line_at_once(stale_ray, tmp_path):
    _, _, env = stale_ray
    bad = f"127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    r = lead1(*RAY_RUN, "--out", tmp_path / "D", env=dict(env, RAY_ADDRESS=bad), timeout=120)
    assert time.monotonic() - t0 < 60
    one_error_line(r, f"--executor ray: cannot connect to {bad} (RAY_ADDRESS)")
    assert not (tmp_path / "D").exists()
