"""Where trials run: this machine's process pool, or a Ray cluster.

An executor takes the trials still to run (:class:`lead1.runs.jobs.Job`s, an iterable with
a length, generated as they are taken: a plan may hold a billion) and yields
``(job, rows, seconds)`` as each one finishes, in whatever order they finish; it calls
``on_epochs(job key, n)`` when it knows that ``n`` more epochs of a trial in flight are
done. It never writes a file: the caller (``lead1 reproduce``, ``lead1 sweep``) is the
one writer of its results directory, and appends each finished trial as it is yielded.
So whatever happens to a worker, the results directory holds whole trials only, and
running the same command again finishes the rest.

- :class:`LocalExecutor`: ``jobs`` spawned worker processes on this machine (``jobs=1``:
  in this process), each with its own SWI-Prolog, started at its first LEAD1 trial.
- :class:`RayExecutor`: each trial is one Ray task. A Ray worker process imports lead1
  and starts its SWI-Prolog at its first LEAD1 trial, then keeps it for the next trials
  it is given, as a pool worker does. Ray reruns a trial whose worker died (up to
  ``max_retries`` times); a trial lost for good (retries spent, node gone) is reported
  after the other trials have finished and been written, so the re-run has only the
  lost ones left to do.
"""
from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
from pathlib import Path
from queue import Empty
from typing import TYPE_CHECKING, Callable, Iterator

from lead1.errors import InputError, Lead1Error, SetupError

if TYPE_CHECKING:  # pragma: no cover
    from lead1.runs.jobs import Job

#: what an executor yields: a finished trial, its rows, its wall seconds in its worker
Finished = tuple["Job", list[dict], float]
OnEpochs = Callable[[tuple, int], None]

TICK = 0.2            # seconds between epoch reports (worker) and progress calls (parent)
EXECUTORS = ("local", "ray")


RAY_RETRIES = 3       # Ray's own default for tasks
#: Ray tasks submitted and not yet finished, at most: enough to keep a big cluster busy
RAY_WINDOW = 1000


def make_executor(name: str, jobs: int = 1, address: str | None = None,
                  retries: int | None = None):
    """The executor ``--executor name`` asks for (``jobs`` for local; ``address`` and
    ``retries`` for ray)."""
    if name == "local":
        for option, value in (("--address", address), ("--retries", retries)):
            if value is not None:
                raise InputError(f"{option}: only for --executor ray")
        return LocalExecutor(jobs)
    if name == "ray":
        return RayExecutor(address, RAY_RETRIES if retries is None else retries)
    raise InputError(f"--executor: unknown executor '{name}': choose from "
                     f"{', '.join(EXECUTORS)}")


# --- this machine ---------------------------------------------------------------------

_EPOCHS_QUEUE = None  # in a worker: where finished epochs are reported to the parent


def _worker_init(epochs_queue, parent: int | None = None) -> None:
    """Workers leave Ctrl-C to the parent, and die with it (Linux) if it is killed."""
    global _EPOCHS_QUEUE
    _EPOCHS_QUEUE = epochs_queue
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if parent is not None and os.getppid() != parent:
        # the parent was killed while this worker was starting (a spawn takes seconds on
        # a loaded machine), before the line above could tie the two: nobody will ever
        # send it a trial, and it holds the parent's stderr open
        os._exit(1)


def _worker(job: Job):
    """Runs in a worker: (job, rows, None, seconds) or (job, None, (error class, message,
    trace, is a Lead1Error), seconds). Finished epochs go to the parent as (job key,
    count), batched."""
    from lead1.runs.jobs import run_job

    pending, last = 0, time.monotonic()

    def progress(n):
        nonlocal pending, last
        pending += n
        now = time.monotonic()
        if now - last >= TICK and _EPOCHS_QUEUE is not None:
            _EPOCHS_QUEUE.put((job.key, pending))
            pending, last = 0, now

    t0 = time.perf_counter()
    try:
        return job, run_job(job, progress), None, time.perf_counter() - t0
    except Exception as e:  # noqa: BLE001 - carried to the parent, re-raised there
        import traceback

        return job, None, (type(e).__name__, str(e), traceback.format_exc(),
                           isinstance(e, Lead1Error)), time.perf_counter() - t0


def _raise_failed(job: Job, err) -> None:
    name, msg, trace, is_lead1 = err
    if is_lead1:
        raise Lead1Error(f"{job.describe()}: {msg}")
    raise RuntimeError(f"{job.describe()} failed in its worker process:\n{trace}")


class LocalExecutor:
    """``jobs`` worker processes on this machine; ``jobs == 1`` runs trials in this one."""

    def __init__(self, jobs: int = 1):
        if jobs < 1:
            raise InputError(f"--jobs must be at least 1, not {jobs}")
        self.jobs = jobs

    def describe(self) -> str:
        return f"{self.jobs} jobs"

    def run(self, todo: list[Job], on_epochs: OnEpochs) -> Iterator[Finished]:
        """Yield (job, rows, seconds) as trials finish, calling ``on_epochs(job key, n)``
        as epochs finish: in this process for ``jobs == 1``, else in a pool of spawned
        workers, terminated on Ctrl-C or on the first failure."""
        from lead1.runs.jobs import run_job

        if not todo:
            return
        if self.jobs == 1:
            for job in todo:
                t0 = time.perf_counter()
                rows = run_job(job, lambda n, key=job.key: on_epochs(key, n))
                yield job, rows, time.perf_counter() - t0
            return
        ctx = multiprocessing.get_context("spawn")
        queue = ctx.Queue()
        pool = ctx.Pool(min(self.jobs, len(todo)), initializer=_worker_init,
                        initargs=(queue, os.getpid()))

        def drain():
            while True:
                try:
                    key, n = queue.get_nowait()
                except Empty:
                    return
                on_epochs(key, n)

        try:
            results = pool.imap_unordered(_worker, todo, chunksize=1)
            while True:
                try:
                    job, rows, err, seconds = results.next(timeout=TICK)
                except multiprocessing.TimeoutError:
                    drain()
                    continue
                except StopIteration:
                    break
                drain()
                if err is not None:
                    _raise_failed(job, err)
                yield job, rows, seconds
            pool.close()
        except BaseException:
            pool.terminate()
            raise
        finally:
            pool.join()
            queue.close()


# --- a Ray cluster --------------------------------------------------------------------

def _ray():
    try:
        import ray
    except ImportError:
        raise SetupError("--executor ray needs Ray: pip install 'lead1[ray]' "
                         "(or bash scripts/setup, then .venv/bin/pip install -e '.[ray]')"
                         ) from None
    return ray


def _ray_trial(job: Job):
    """One trial as a Ray task, in a Ray worker process: what :func:`_worker` returns."""
    return _worker(job)


class LostTrials(Lead1Error):
    """Trials whose Ray worker or node was lost, after the others finished."""


class RayExecutor:
    """Each trial a Ray task on the cluster at ``address``.

    ``address``: None starts a Ray instance on this machine for the run, in a temporary
    directory of its own (or joins the cluster ``RAY_ADDRESS`` names), ``"auto"`` joins
    the cluster started on this machine by ``ray start`` (or ``RAY_ADDRESS``'s),
    ``"HOST:PORT"`` the cluster whose head is there (this machine must be one of its
    nodes' network), ``"ray://HOST:10001"`` a remote cluster through Ray Client. A
    cluster that does not answer is one error line within seconds (:func:`_connect`). Ray reruns the trial of a worker that died up to ``max_retries`` times.
    Progress: finished trials only (epochs are counted when their trial comes back).
    """

    def __init__(self, address: str | None = None, max_retries: int = RAY_RETRIES):
        _ray()  # no Ray installed: say so now, before a directory is touched
        self.address = address
        self.max_retries = max_retries
        # and a cluster that does not answer, likewise (Ray is started or joined later,
        # when there are trials to run)
        self.target, self.named = _resolve_address(address)

    def describe(self) -> str:
        return f"ray {self.address}" if self.address else "ray"

    def run(self, todo: list[Job], on_epochs: OnEpochs) -> Iterator[Finished]:
        """Yield (job, rows, seconds) as the cluster's tasks finish. A trial that fails
        (a Lead1Error in it, an error in its code) stops the run with that error; the
        trials lost with a worker or a node are raised as :class:`LostTrials` once all the
        others are done."""
        if not todo:
            return
        ray = _ray()
        from ray import exceptions as rx

        started = not ray.is_initialized()
        temp_dir = _connect(ray, self.target, self.named) if started else None
        task = ray.remote(num_cpus=1, max_retries=self.max_retries)(_ray_trial)
        jobs = iter(todo)
        pending: dict = {}

        def submit():   # at most RAY_WINDOW tasks on the cluster at once: a plan is lazy
            for job in jobs:
                pending[task.remote(_portable(job))] = job
                if len(pending) >= RAY_WINDOW:
                    return

        lost: list[tuple[Job, str]] = []
        try:
            submit()
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=TICK)
                for ref in ready:
                    job = pending.pop(ref)
                    try:
                        _, rows, err, seconds = ray.get(ref)
                    except rx.RayTaskError as e:  # the task's own code failed
                        raise RuntimeError(f"{job.describe()} failed on a Ray worker:\n"
                                           f"{e}") from None
                    except rx.RayError as e:  # worker or node lost, retries spent
                        lost.append((job, str(e).strip().splitlines()[0]))
                        continue
                    if err is not None:
                        _raise_failed(job, err)
                    yield job, rows, seconds
                submit()
            if lost:
                job, why = lost[0]
                raise LostTrials(
                    f"{len(lost)} trial(s) lost with their Ray worker, e.g. {job.describe()}: "
                    f"{why}; the finished trials are kept: run the same command again to "
                    f"run the lost ones")
        except BaseException:
            for ref in pending:
                try:
                    ray.cancel(ref, force=True)
                except Exception:  # noqa: BLE001 - best effort: the task may have ended
                    pass
            raise
        finally:
            if started:
                ray.shutdown()
            if temp_dir is not None:
                import shutil

                shutil.rmtree(temp_dir, ignore_errors=True)


#: seconds to wait for a TCP connection to a cluster's head before saying it is unreachable
CONNECT_TIMEOUT = 10


def _connect(ray, target: str | None, named: str | None) -> str | None:
    """``ray.init`` for the cluster ``target`` (:func:`_resolve_address`: checked to answer),
    failing in one line where Ray itself would retry for minutes; None: a local instance of
    this run's own. Returns the temporary directory of the local instance it started
    (removed after the run), or None when it joined a cluster."""
    with _keeping_sigterm():
        return _init(ray, target, named)


@contextlib.contextmanager
def _keeping_sigterm():
    """``ray.init`` makes SIGTERM a bare ``sys.exit``: the command's own handler (a clean
    stop, ``lead1: terminated``, exit 143) is put back."""
    handler = signal.getsignal(signal.SIGTERM)
    try:
        yield
    finally:
        if threading.current_thread() is threading.main_thread() and handler is not None:
            signal.signal(signal.SIGTERM, handler)


def _init(ray, target: str | None, named: str | None) -> str | None:
    """:func:`_connect`'s body."""
    if target is None:      # a local instance of our own, apart from any other on the host
        import tempfile

        # a short path: Ray's Unix sockets live under it (108 bytes at most)
        temp_dir = tempfile.mkdtemp(prefix="lead1-ray-",
                                    dir=os.environ.get("RAY_TMPDIR") or "/tmp")
        try:
            ray.init(address="local", _temp_dir=temp_dir, log_to_driver=False,
                     logging_level=logging.WARNING, include_dashboard=False)
        except BaseException as e:
            import shutil

            shutil.rmtree(temp_dir, ignore_errors=True)
            if isinstance(e, (ConnectionError, ValueError, RuntimeError)):
                raise SetupError(f"--executor ray: cannot start a local Ray instance: "
                                 f"{_first_line(e)}") from None
            raise
        return temp_dir
    # one connection attempt, not Ray's twenty of half a minute each: the head answered
    # the probe, so a failure now is not a head still starting
    wait = os.environ.get("RAY_gcs_server_port_wait_time_s")
    os.environ["RAY_gcs_server_port_wait_time_s"] = wait or "1"
    try:
        ray.init(address=target, log_to_driver=False, logging_level=logging.WARNING,
                 include_dashboard=False)
    except (ConnectionError, ValueError, RuntimeError) as e:
        raise SetupError(f"--executor ray: cannot connect to {named}: {_first_line(e)}"
                         ) from None
    finally:
        if wait is None:
            os.environ.pop("RAY_gcs_server_port_wait_time_s", None)
    return None


def _first_line(e: BaseException) -> str:
    return str(e).splitlines()[0] if str(e).strip() else type(e).__name__


def _current_cluster_file() -> Path:
    """Where ``ray start`` records the cluster it started on this machine (Ray's own
    rule: RAY_TMPDIR, else TMPDIR, else /tmp; then ray/ray_current_cluster)."""
    base = os.environ.get("RAY_TMPDIR") or os.environ.get("TMPDIR") or "/tmp"
    return Path(base) / "ray" / "ray_current_cluster"


def _resolve_address(address: str | None) -> tuple[str | None, str | None]:
    """The cluster ``--address address`` names, checked to answer: (what ray.init is
    given, how an error names it); (None, None) for a local instance of this run's own.

    As Ray reads them: no address is ``RAY_ADDRESS`` when set, else a new local
    instance (never the cluster of a ``ray_current_cluster`` file, which another process
    may have left behind); ``auto`` is ``RAY_ADDRESS`` when set, else the cluster ``ray
    start`` recorded on this machine (never "any Ray process found", Ray's fallback)."""
    env = os.environ.get("RAY_ADDRESS", "").strip()
    named = address
    if address is None:
        if not env or env == "local":
            return None, None
        address, named = env, f"{env} (RAY_ADDRESS)"
    if address == "local":
        return None, None
    if address == "auto":
        if env and env != "auto":
            address, named = env, f"{env} (RAY_ADDRESS)"
        else:
            f = _current_cluster_file()
            try:
                with open(f, encoding="utf-8", errors="replace") as fh:
                    address = fh.read(4096).strip()
            except FileNotFoundError:
                raise SetupError(f"--executor ray: cannot connect to auto: no cluster was "
                                 f"started on this machine by `ray start` (no {f})") from None
            except OSError as e:
                raise SetupError(f"--executor ray: cannot connect to auto: cannot read "
                                 f"{f}: {e.strerror or e}") from None
            named = f"{address} (the cluster {f} names)"
    _check_reachable(address, named)
    return address, named


def _check_reachable(address: str, named: str | None = None) -> None:
    """Fail in one line, at once, when nothing listens at ``HOST:PORT`` (or
    ``ray://HOST:PORT``): Ray itself would retry for minutes before saying so. A local
    host is tried where Ray will connect to it (this node's address), too."""
    named = named or address
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise InputError(f"--address {named}: expected auto, HOST:PORT or ray://HOST:PORT")
    import socket

    hosts = [host.strip("[]")]
    if not address.startswith("ray://"):
        try:    # Ray's own reading of the address (a local host becomes this node's IP)
            from ray._private.services import canonicalize_bootstrap_address

            resolved = canonicalize_bootstrap_address(hostport).rpartition(":")[0]
            if resolved.strip("[]") not in hosts:
                hosts.append(resolved.strip("[]"))
        except Exception:  # noqa: BLE001 - a private API: the probe of HOST stands alone
            pass
    for h in hosts:
        try:
            socket.create_connection((h, int(port)), timeout=CONNECT_TIMEOUT).close()
        except OSError as e:
            # which of the two refused: the address given, or Ray's reading of it
            at = "" if h == hosts[0] else f" (as Ray reads it, {h}:{port})"
            raise SetupError(f"--executor ray: cannot connect to {named}{at}: "
                             f"{e.strerror or e}") from None


def _portable(job: Job) -> Job:
    """The job with a task file named by its absolute path, which a Ray worker (another
    working directory, maybe another machine with the same files) can open."""
    import dataclasses

    spec = job.task_spec
    if not spec.isdigit() and (spec.endswith(".toml") or "/" in spec or Path(spec).exists()):
        return dataclasses.replace(job, task_spec=str(Path(spec).resolve()))
    return job
