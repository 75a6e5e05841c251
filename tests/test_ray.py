"""``--executor ray`` on a real local Ray cluster: the same rows as the local pool, and a
lost worker loses nothing.

The cluster is a head on 127.0.0.1 with 2 CPUs (two worker processes run trials at once),
started with ``ray start --head --block`` in its own process group and temporary
directory, and ended (also when a test fails) by killing exactly the processes it started:
its process group, and any process naming its temporary directory. The drivers are
``lead1`` commands in their own processes, as a user runs them.
"""
from __future__ import annotations

import json

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="the ray extra is not installed: pip install -e '.[ray]'")

RAY = Path(sys.prefix) / "bin" / "ray"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalCluster:
    def __init__(self, cpus: int = 2):
        # a short path: Ray's Unix sockets live under it (108 bytes at most)
        self.tmp = Path(tempfile.mkdtemp(prefix="lr", dir="/tmp"))
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        # token authentication off, explicitly: Ray 2.60 turns it on for a new cluster when
        # a token file exists (~/.ray/auth_token, left by an earlier local ray.init), and
        # the head and the drivers must agree
        self.env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", RAY_AUTH_MODE="disabled")
        self.log = open(self.tmp / "head.log", "w+")
        self.proc = subprocess.Popen(
            [str(RAY), "start", "--head", "--block", f"--port={self.port}",
             f"--num-cpus={cpus}", "--node-ip-address=127.0.0.1",
             f"--temp-dir={self.tmp / 'r'}", "--include-dashboard=false",
             "--disable-usage-stats", f"--ray-client-server-port={free_port()}",
             f"--dashboard-agent-listen-port={free_port()}"],
            stdout=self.log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True)
        try:
            self._wait_started()
        except BaseException:
            self.stop()
            raise

    def _wait_started(self, timeout: float = 90) -> None:
        """Until ``ray start`` says the runtime started and its head answers where a
        ``lead1`` driver will probe it (127.0.0.1 and this node's address)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"ray start exited {self.proc.returncode}:\n"
                                   f"{self.head_log()}")
            if "Ray runtime started" in self.head_log() and self.answers():
                return
            time.sleep(0.2)
        raise RuntimeError("ray start did not start in time:\n" + self.head_log())

    def head_log(self) -> str:
        return (self.tmp / "head.log").read_text(errors="replace")

    def answers(self) -> bool:
        """The head's ``ray start`` still runs and its GCS port answers the probe a
        ``lead1`` driver makes first (every host it tries: the address and Ray's reading
        of it)."""
        from lead1.errors import SetupError
        from lead1.runs.executors import _check_reachable

        if self.proc.poll() is not None:
            return False
        try:
            _check_reachable(self.address)
        except SetupError:
            return False
        return True

    def descendants(self) -> list[int]:
        """The pids of every process below the head's ``ray start``."""
        children: dict[int, list[int]] = {}
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(d.name))
        out, todo = [], [self.proc.pid]
        while todo:
            p = todo.pop()
            for c in children.get(p, []):
                out.append(c)
                todo.append(c)
        return out

    def trial_workers(self) -> list[int]:
        """The cluster's worker processes running a LEAD1 trial right now (Ray names a
        busy worker after its task)."""
        pids = []
        for pid in self.descendants():
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
            except OSError:
                continue
            if cmd.startswith(b"ray::_ray_trial"):
                pids.append(pid)
        return pids

    def _own_pids(self) -> list[int]:
        mark = str(self.tmp).encode()
        pids = set(self.descendants())
        for d in Path("/proc").iterdir():
            if d.name.isdigit():
                try:
                    if mark in (d / "cmdline").read_bytes():
                        pids.add(int(d.name))
                except OSError:
                    pass
        pids.discard(os.getpid())
        return sorted(pids)

    def stop(self) -> None:
        """Kill every process this cluster started, by pid; remove its directory."""
        own = self._own_pids()
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        for pid in own:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        self.proc.wait(timeout=30)
        self.log.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


# --- the tests -------------------------------------------------------------------------

#: a small reproduce: 2 tasks x LEAD1 and ADP x 2 trials of 4 epochs (8 trials)
REPRODUCE = ["--tasks", "1,2", "--agents", "lead1,adp", "--trials", "2", "--epochs", "4"]
N_TRIALS, N_EPOCHS = 8, 4


class Clusters:
    """The module's one cluster, started again (on fresh ports) only if it is found dead
    before a test begins: a head that died between tests is this machine's trouble, not
    the test's. A head that dies *during* a test fails that test."""

    def __init__(self):
        self.current: LocalCluster | None = None

    def live(self) -> LocalCluster:
        if self.current is not None and not self.current.answers():
            dead, self.current = self.current, None
            warnings.warn(f"the test cluster at {dead.address} died between tests; "
                          f"starting another. Its log ends:\n{dead.head_log()[-2000:]}")
            dead.stop()
        if self.current is None:
            self.current = LocalCluster(cpus=2)
        return self.current

    def stop(self) -> None:
        if self.current is not None:
            self.current.stop()


@pytest.fixture(scope="module")
def clusters():
    c = Clusters()
    try:
        yield c
    finally:
        c.stop()


@pytest.fixture
def cluster(clusters):
    """A live local cluster for one test; the test fails if its head dies during it."""
    c = clusters.live()
    yield c
    assert c.answers(), f"the cluster's head died during the test:\n{c.head_log()[-4000:]}"


def lead1(*args, env=None, **kw) -> subprocess.Popen:
    """A ``lead1`` command in its own process (stdout and stderr captured)."""
    return subprocess.Popen([sys.executable, "-m", "lead1.cli", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def run_lead1(*args, env=None, timeout=300) -> subprocess.CompletedProcess:
    p = lead1(*args, env=env)
    try:
        out, err = p.communicate(timeout=timeout)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    return subprocess.CompletedProcess(p.args, p.returncode, out, err)


def sorted_bytes(path: Path) -> bytes:
    return b"".join(sorted(path.read_bytes().splitlines(keepends=True)))


def trials_in(path: Path) -> dict[tuple, list[int]]:
    """(task, agent, trial, seed) -> the epochs its rows hold, in file order."""
    out: dict[tuple, list[int]] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            r = json.loads(line)
            out.setdefault((r["task"], r["agent"], r["trial"], r["seed"]), []).append(r["epoch"])
    return out


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    """The small reproduce on the local executor (this machine's pool, 2 jobs)."""
    out = tmp_path_factory.mktemp("local")
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(out), "--jobs", "2")
    assert r.returncode == 0, r.stderr
    return out


def test_ray_reproduce_is_byte_identical_to_local(cluster, local_results, tmp_path):
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                  "--address", cluster.address, env=cluster.env)
    assert r.returncode == 0, r.stderr
    assert f"{N_TRIALS} trials run, 0 already finished" in r.stdout
    assert sorted_bytes(tmp_path / "results.jsonl") == \
        sorted_bytes(local_results / "results.jsonl")
    assert (tmp_path / "table.md").read_bytes() == (local_results / "table.md").read_bytes()
    # resuming on the cluster: nothing left to run, nothing rewritten
    before = (tmp_path / "results.jsonl").read_bytes()
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                  "--address", cluster.address, env=cluster.env)
    assert r.returncode == 0, r.stderr
    assert f"0 trials run, {N_TRIALS} already finished" in r.stdout
    assert (tmp_path / "results.jsonl").read_bytes() == before


def _kill_a_trial_worker(cluster, driver, results: Path, timeout=120) -> int:
    """SIGKILL the first worker process seen running a trial, while the driver runs and
    before every trial is written; its pid."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert driver.poll() is None, f"the driver ended first: {driver.communicate()}"
        for pid in cluster.trial_workers():
            assert len(trials_in(results)) < N_TRIALS
            os.kill(pid, signal.SIGKILL)
            return pid
        time.sleep(0.02)
    raise AssertionError("no worker ran a trial in time")


def _assert_complete(results: Path, local: Path) -> None:
    trials = trials_in(results)
    assert len(trials) == N_TRIALS
    assert all(eps == list(range(N_EPOCHS)) for eps in trials.values())  # no duplicate
    assert sorted_bytes(results) == sorted_bytes(local / "results.jsonl")


def test_a_killed_worker_is_retried_by_ray_and_nothing_is_lost(cluster, local_results,
                                                               tmp_path):
    driver = lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                   "--address", cluster.address, env=cluster.env)
    try:
        killed = _kill_a_trial_worker(cluster, driver, tmp_path / "results.jsonl")
        out, err = driver.communicate(timeout=300)
    finally:
        if driver.poll() is None:
            driver.kill()
    assert driver.returncode == 0, err
    assert not Path(f"/proc/{killed}").exists() or \
        "Z" in Path(f"/proc/{killed}/stat").read_text().rsplit(")", 1)[1].split()[0]
    _assert_complete(tmp_path / "results.jsonl", local_results)


def test_a_trial_lost_without_retries_is_reported_and_the_rerun_finishes_it(
        cluster, local_results, tmp_path):
    results = tmp_path / "results.jsonl"
    driver = lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                   "--address", cluster.address, "--retries", "0", env=cluster.env)
    try:
        _kill_a_trial_worker(cluster, driver, results)
        out, err = driver.communicate(timeout=300)
    finally:
        if driver.poll() is None:
            driver.kill()
    assert driver.returncode == 1
    (line,) = [x for x in err.splitlines() if x.startswith("lead1: error:")]
    assert "lost with their Ray worker" in line and "run the same command again" in line
    assert "Traceback" not in err
    kept = trials_in(results)
    assert 0 < N_TRIALS - len(kept)  # the lost trial is not in the file...
    assert all(eps == list(range(N_EPOCHS)) for eps in kept.values())  # ...and no part of it
    lost = N_TRIALS - len(kept)
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                  "--address", cluster.address, env=cluster.env)
    assert r.returncode == 0, r.stderr
    assert f"{lost} trials run, {N_TRIALS - lost} already finished" in r.stdout
    _assert_complete(results, local_results)


def test_a_killed_driver_loses_only_the_trials_in_flight(cluster, local_results, tmp_path):
    results = tmp_path / "results.jsonl"
    driver = lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                   "--address", cluster.address, env=cluster.env)
    try:
        deadline = time.monotonic() + 120
        while len(trials_in(results)) < 2 and time.monotonic() < deadline:
            assert driver.poll() is None, driver.communicate()
            time.sleep(0.02)
        driver.kill()
        driver.communicate(timeout=30)
    finally:
        if driver.poll() is None:
            driver.kill()
    kept = len(trials_in(results))
    # the re-run finds the cluster through RAY_ADDRESS, as Ray's own tools do
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                  env=dict(cluster.env, RAY_ADDRESS=cluster.address))
    assert r.returncode == 0, r.stderr
    assert f"already finished, of {N_TRIALS}" in r.stdout
    _assert_complete(results, local_results)
    assert kept >= 2


def test_an_unreachable_cluster_is_one_error_line(tmp_path):
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--executor", "ray",
                  "--address", "127.0.0.1:1", timeout=120)
    assert r.returncode == 1
    assert r.stderr.strip().splitlines()[-1].startswith("lead1: error: --executor ray: ")
    assert "Traceback" not in r.stderr


def test_address_is_only_for_ray(tmp_path):
    r = run_lead1("reproduce", *REPRODUCE, "--out", str(tmp_path), "--address", "auto")
    assert r.returncode == 1
    assert r.stderr.strip() == "lead1: error: --address: only for --executor ray"


def test_ray_sweep_gives_the_local_rows(cluster, root, tmp_path):
    spec = root / "tests" / "data" / "sweep_small.toml"
    local, remote = tmp_path / "local", tmp_path / "ray"
    r = run_lead1("sweep", str(spec), "--out", str(local), "--jobs", "2")
    assert r.returncode == 0, r.stderr
    r = run_lead1("sweep", str(spec), "--out", str(remote), "--executor", "ray",
                  "--address", cluster.address, env=cluster.env)
    assert r.returncode == 0, r.stderr
    assert "16 trials run, 0 already finished, of 16" in r.stdout
    assert sorted_bytes(remote / "results.jsonl") == sorted_bytes(local / "results.jsonl")

    def without_seconds(path):
        return [line.rsplit("|", 2)[0] for line in path.read_text().splitlines()]

    assert without_seconds(remote / "summary.md") == without_seconds(local / "summary.md")
