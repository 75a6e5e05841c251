"""Every file a command writes goes through here, so that nothing a user has is lost.

The rules, written once:

- An output never names one of the command's inputs or another of its outputs
  (:func:`check_paths`, called before any work, says which two collide).
- An output is written whole or not at all: into a temporary file beside the target,
  renamed over it only when everything was written (:func:`write_whole`,
  :func:`whole_path`). A failure leaves a pre-existing file as it was.
- A special file (a device such as ``/dev/null``, a FIFO) is written in place: renaming
  over it would replace the device by a regular file. A symbolic link is followed: its
  target is written (whole), the link stays.
- A write error is one line naming the path and the operating system's reason
  (:class:`~lead1.errors.OutputError`), never a traceback; :func:`check_writable`
  finds the common ones (missing directory, no permission) before long work starts.
- A results directory is held by one command at a time (:func:`dir_lock`).
- A path built from file content stays inside its output directory (:func:`inside`).
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import os
import re
import stat
import tempfile
from pathlib import Path
from typing import IO, Iterator, Mapping

from lead1.errors import InputError, OutputError

PathLike = str | os.PathLike


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


def _key(path: PathLike) -> tuple:
    """What identifies a file: its device and inode when it exists, else its real path."""
    p = Path(path)
    try:
        st = p.stat()
        return ("inode", st.st_dev, st.st_ino)
    except (OSError, ValueError):
        return ("path", os.path.realpath(p))


def is_special(path: PathLike) -> bool:
    """True for an existing file that is neither regular nor a directory (a device, a
    FIFO, a socket): such a file is written in place."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):       # ValueError: a NUL byte in the name
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _named(name: str, path) -> str:
    """``--out r.jsonl``: the user's name of a file and its path, the path said once."""
    s = str(path)
    return name if name.endswith(s) else f"{name} {s}"


def _other(name: str, kind: str) -> str:
    """How a message names the other file of a collision: ``the input --model-in``,
    ``the experience file of --model-in (an input)``."""
    if name.startswith("the "):
        return f"{name} (an {kind})"
    return f"the {kind} {name}"


def check_paths(inputs: Mapping[str, PathLike | None],
                outputs: Mapping[str, PathLike | None]) -> None:
    """Refuse an output that is one of the inputs or another output.

    ``inputs`` and ``outputs`` map what the user calls each file (``"--out"``,
    ``"MODEL_FILE"``) to its path, or None when not given. Every file a command reads
    is among the inputs: its arguments, the task file a TASK names, the experience
    file beside a model, the task files a sweep names. Special files (``/dev/null``)
    may be named by several outputs. Raises InputError naming both.
    """
    seen: dict[tuple, str] = {}
    for name, path in inputs.items():
        if path is not None:
            seen.setdefault(_key(path), name)
    for name, path in outputs.items():
        if path is None:
            continue
        if is_special(path):
            continue
        k = _key(path)
        other = seen.get(k)
        if other is not None:
            kind = "input" if other in inputs else "output"
            option = name[:-len(str(path))].strip() if name.endswith(str(path)) else name
            raise InputError(f"{_named(name, path)} is also {_other(other, kind)}: "
                             f"choose another file for {option or name}")
        seen[k] = name


def check_directory(path: PathLike, what: str) -> None:
    """Fail now, in one line, if the output directory ``path`` cannot be made or
    written: a file or a device in its place, no permission in it or in the nearest
    existing directory above it (where it would be made)."""
    p = Path(path)
    try:
        if p.exists():
            if not p.is_dir():
                kind = "a device or FIFO" if is_special(p) else "a file"
                raise OutputError(f"{p}: cannot write {what}: it is {kind}, not a directory")
            if not os.access(p, os.W_OK | os.X_OK):
                raise OutputError(f"{p}: cannot write {what}: permission denied")
            return
        up = p.absolute().parent
        while not up.exists():
            up = up.parent
    except OSError as e:                   # a name too long, a loop of links
        raise OutputError(f"{p}: cannot write {what}: {_reason(e)}") from None
    if not up.is_dir():
        raise OutputError(f"{p}: cannot write {what}: {up} is not a directory")
    if _read_only(up):
        raise OutputError(f"{p}: cannot write {what}: read-only file system")
    if not os.access(up, os.W_OK | os.X_OK):
        raise OutputError(f"{p}: cannot write {what}: permission denied in {up}")


def check_run_directory(inputs: Mapping[str, PathLike | None], directory: PathLike,
                        names, option: str = "--out") -> None:
    """Before a command that writes the files ``names`` into ``directory`` (reproduce,
    sweep, plot) does any work: none of them may be one of ``inputs`` (the task files,
    the sweep file, a results file read), nor ``directory`` itself an input."""
    d = Path(directory)
    for name, path in inputs.items():
        if path is not None and _key(path) == _key(d):
            raise InputError(f"{option} {d} is also {_other(name, 'input')}: "
                             f"choose another directory for {option}")
    check_paths(inputs, {f"{option} {d / n}": d / n for n in names})


def check_writable(path: PathLike, what: str = "output") -> None:
    """Fail now, in one line, if ``path`` obviously cannot be written (no directory, no
    permission, a directory in the way, a name too long), rather than after the work
    that makes it."""
    try:
        _check_writable(Path(path), what)
    except OSError as e:                   # ENAMETOOLONG, ELOOP: from any step above
        raise OutputError(f"{_short(path)}: cannot write {what}: {_reason(e)}") from None
    except ValueError:                     # a NUL byte in the name
        raise OutputError(f"{_short(path)!r}: cannot write {what}: a file name holds "
                          f"no NUL byte") from None


def _short(path: PathLike) -> str:
    """A path as a message shows it: at most 200 characters (a path of 5,000 is cut)."""
    s = str(path)
    return s if len(s) <= 200 else f"{s[:100]}...{s[-60:]} ({len(s)} characters)"


def _check_writable(p: Path, what: str) -> None:
    if is_special(p):       # /dev/stdout: the device or pipe itself, not a link's name
        if not os.access(p, os.W_OK):
            raise OutputError(f"{p}: cannot write {what}: permission denied")
        return
    if p.is_symlink():
        p = Path(os.path.realpath(p))   # what whole_path will write
    if is_special(p):
        if not os.access(p, os.W_OK):
            raise OutputError(f"{p}: cannot write {what}: permission denied")
        return
    if p.is_dir():
        raise OutputError(f"{p}: cannot write {what}: it is a directory")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{p}: cannot write {what}: no such directory {parent}")
    if _read_only(parent):
        raise OutputError(f"{p}: cannot write {what}: read-only file system")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{p}: cannot write {what}: permission denied in {parent}")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputError(f"{p}: cannot write {what}: permission denied")
    try:    # what the checks above cannot tell (e.g. /proc, a quota): try it
        fd, probe = tempfile.mkstemp(prefix=_temp_prefix(p.name), suffix=".tmp", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise OutputError(f"{p}: cannot write {what}: {_reason(e)}") from None


def check_files(inputs: Mapping[str, PathLike | None],
                outputs: Mapping[str, PathLike | None],
                directories: Mapping[str, PathLike | None] | None = None) -> None:
    """:func:`check_paths`, then :func:`check_writable` for every output given: what a
    command calls before its work, so that a bad output costs nothing.

    ``directories``: output directories (``--record DIR``), each checked with
    :func:`check_directory` and as an output path (a directory named like a file the
    command reads or writes is refused); an output inside one that does not exist yet
    is checked only by its path (the directory is made when it is written).
    """
    directories = {k: v for k, v in (directories or {}).items() if v is not None}
    check_paths(inputs, {**directories, **outputs})
    for name, path in directories.items():
        check_directory(path, name)
    for name, path in outputs.items():
        if path is None:
            continue
        if any(Path(path).parent == Path(d) for d in directories.values()) \
                and not os.path.isdir(Path(path).parent):
            continue
        check_writable(path, name)


# A temporary file is named after its target and the process writing it,
# ``.NAME.lead1-PID.XXXXXXXX.tmp``, so that one left by a process killed with SIGKILL
# (no handler runs) is known as such and removed by the next write of NAME there.
_TEMP = re.compile(r"^\.(?P<name>.+)\.lead1-(?P<pid>\d+)\.[^./]+\.tmp$")


def _temp_prefix(name: str) -> str:
    return f".{name}.lead1-{os.getpid()}."


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:         # EPERM: it exists, another user's
        return True
    return True


def remove_stale_temps(directory: PathLike, name: str | None = None) -> list[Path]:
    """Remove the temporary files in ``directory`` (of the output ``name``, or of any)
    that a lead1 process now gone left behind (killed by SIGKILL mid-write); the ones
    removed. A file of a running process is left alone."""
    removed = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for e in entries:
        m = _TEMP.match(e.name)
        if m is None or (name is not None and m["name"] != name) or _alive(int(m["pid"])):
            continue
        try:
            os.unlink(e.path)
            removed.append(Path(e.path))
        except OSError:
            pass
    return removed


def _read_only(directory: Path) -> bool:
    try:
        return bool(os.statvfs(directory).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def whole_path(path: PathLike, what: str = "output") -> Iterator[Path]:
    """Yield a path to write ``path``'s new content to; on success it becomes ``path``.

    For writers that want a file name (matplotlib, Prolog). A special file is yielded
    as itself (written in place). On an exception the temporary file is removed and
    ``path`` is left as it was; an OSError becomes one OutputError line.
    """
    target = Path(path)
    if not is_special(target) and target.is_symlink():
        # the link's target is the output: a rename would replace the link itself
        target = Path(os.path.realpath(target))
    if is_special(target):      # (through a link too: /dev/stdout into a pipe)
        try:
            yield target
        except OSError as e:
            raise OutputError(f"{target}: cannot write {what}: {_reason(e)}") from None
        return
    directory = target.parent if str(target.parent) else Path(".")
    remove_stale_temps(directory, target.name)
    try:
        fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(target.name), suffix=".tmp",
                                   dir=directory)
        os.close(fd)
        # mkstemp's 0600 would outlive the rename: give the file the usual mode
        mode = (target.stat().st_mode & 0o777) if target.exists() else (0o666 & ~_umask())
        os.chmod(tmp, mode)
    except OSError as e:
        raise OutputError(f"{target}: cannot write {what}: {_reason(e)}") from None
    try:
        yield Path(tmp)
        os.replace(tmp, target)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"{target}: cannot write {what}: {_reason(e)}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def write_whole(path: PathLike, what: str = "output", binary: bool = False) -> Iterator[IO]:
    """Open ``path`` for writing, whole or not at all (see :func:`whole_path`).

    The file object is flushed and closed before the rename; a write error (a full disk,
    ``/dev/full``) is one OutputError naming the path.
    """
    with whole_path(path, what) as tmp:
        try:
            mode = "wb" if binary else "w"
            kwargs = {} if binary else {"encoding": "utf-8"}
            with open(tmp, mode, **kwargs) as fh:
                yield fh
        except OSError as e:
            raise OutputError(f"{path}: cannot write {what}: {_reason(e)}") from None


def write_text(path: PathLike, text: str, what: str = "output") -> None:
    """Write ``text`` to ``path`` whole or not at all."""
    with write_whole(path, what) as fh:
        fh.write(text)


def write_lines(path: PathLike, lines, what: str = "output") -> None:
    """Write ``lines`` (each without its newline) to ``path`` whole or not at all."""
    with write_whole(path, what) as fh:
        for line in lines:
            fh.write(line + "\n")


def inside(directory: PathLike, name: str) -> Path:
    """``directory / name``, refusing a name (from file content) that would leave it."""
    base = Path(directory).resolve()
    target = (base / name).resolve()
    if name in ("", ".", "..") or os.sep in name or (os.altsep and os.altsep in name) \
            or target.parent != base:
        raise InputError(f"{name!r} cannot name a file in {directory}: "
                         f"it would be written outside it")
    return Path(directory) / name


LOCK_NAME = ".lead1.lock"


@contextlib.contextmanager
def dir_lock(directory: PathLike, command: str) -> Iterator[None]:
    """Hold an exclusive lock on ``directory`` while the block runs.

    The lock is ``DIR/.lead1.lock`` held with ``flock``: the kernel releases it when the
    process ends, even by ``kill -9``, so a stale lock never blocks a resume. A second
    command on the same directory is refused with one line naming the holder.
    """
    import fcntl

    d = Path(directory)
    try:
        d.mkdir(parents=True, exist_ok=True)
        fh = open(d / LOCK_NAME, "a+", encoding="utf-8")
    except OSError as e:
        raise OutputError(f"{d}: cannot use as output directory: {_reason(e)}") from None
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutputError(f"{d}: cannot lock: {_reason(e)}") from None
            fh.seek(0)
            holder = _holder(fh.read())
            raise OutputError(f"{d} is in use by {holder}: wait for it to finish, "
                              f"or choose another directory") from None
        fh.seek(0)
        fh.truncate()
        fh.write(json.dumps({"pid": os.getpid(), "command": command,
                             "since": _dt.datetime.now().isoformat(timespec="seconds")}) + "\n")
        fh.flush()
        yield
    finally:
        fh.close()  # closing releases the flock


def _holder(text: str) -> str:
    try:
        info = json.loads(text)
        return f"pid {info['pid']} ({info['command']}, since {info['since']})"
    except (ValueError, KeyError, TypeError):
        return "another lead1 process"
