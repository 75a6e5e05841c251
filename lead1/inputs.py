"""Every file a command reads comes through here: one bounded reader.

The rules, written once (the twin of :mod:`lead1.outputs`):

- An input is a regular file (a symbolic link to one is followed). A directory, a FIFO,
  a device (``/dev/zero``, ``/dev/stdin``), a socket is refused in one line before it is
  opened: reading ``/dev/zero`` would take the machine's memory, and opening a FIFO
  without a writer waits forever.
- An input is at most :data:`MAX_BYTES` bytes (less for the small kinds in
  :data:`LIMITS`): checked on the open file, and never more than the bound plus one
  byte is read, whatever the file grows to meanwhile.
- Text is UTF-8 without a byte-order mark; a bad byte names its line.
- A missing file, a path too long, no permission: one :class:`~lead1.errors.InputError`
  naming the path and the kind of file, never a traceback.

Readers: :func:`check_input` (the checks alone, for files another reader opens, such
as Prolog reading a model file), :func:`read_bytes`, :func:`read_text`,
:func:`read_toml`.
"""
from __future__ import annotations

import os
import re
import stat
from pathlib import Path

from lead1.errors import InputError, where

#: the most bytes of an input file (transitions, results, model, experience files)
MAX_BYTES = 256 * 2**20

#: smaller bounds for the kinds of file a person writes by hand
LIMITS = {"task": 2**20, "sweep": 2**20}


def limit(what: str) -> int:
    """The most bytes a ``what`` file ("task", "transitions", ...) may have."""
    return LIMITS.get(what, MAX_BYTES)


def _a(what: str) -> str:
    """``a task file``, ``an experience file``."""
    return f"{'an' if what[:1] in 'aeiou' else 'a'} {what}"


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _size_text(n: int) -> str:
    return f"{n / 2**20:.0f} MiB" if n >= 2**20 else f"{n} bytes"


def _refuse_stat(path, st: os.stat_result, what: str) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{path}: is {_kind(st.st_mode)}, not a regular file: "
                         f"{_a(what)} file must be a regular file")
    if st.st_size > limit(what):
        raise InputError(f"{path}: {_size_text(st.st_size)}: {_a(what)} file is at most "
                         f"{_size_text(limit(what))}")


def _os_error(path, e: OSError, what: str) -> InputError:
    if isinstance(e, FileNotFoundError):
        return InputError(f"{path}: no such {what} file")
    return InputError(f"{path}: cannot read {what} file ({e.strerror or e})")


def check_input(path, what: str) -> Path:
    """``path`` as a Path if it names a regular ``what`` file within the bound; else one
    InputError (missing, a directory, FIFO or device, too big, unreadable)."""
    p = Path(path)
    try:
        st = p.stat()
    except OSError as e:
        raise _os_error(p, e, what) from None
    except ValueError:                      # a NUL byte in the path
        raise InputError(f"{str(p)!r}: not a file name (it holds a NUL byte)") from None
    _refuse_stat(p, st, what)
    if not os.access(p, os.R_OK):
        raise InputError(f"{p}: cannot read {what} file (permission denied)")
    return p


def read_bytes(path, what: str) -> bytes:
    """The bytes of the ``what`` file ``path``, bounded (see the module's rules)."""
    p = check_input(path, what)
    bound = limit(what)
    try:
        # O_NONBLOCK: if the path became a FIFO since the check, open does not wait
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise _os_error(p, e, what) from None
    try:
        _refuse_stat(p, os.fstat(fd), what)   # what was opened, not what was checked
        chunks, n = [], 0
        while n <= bound:
            b = os.read(fd, min(1 << 20, bound + 1 - n))
            if not b:
                break
            chunks.append(b)
            n += len(b)
    except OSError as e:
        raise _os_error(p, e, what) from None
    finally:
        os.close(fd)
    if n > bound:
        raise InputError(f"{p}: more than {_size_text(bound)}: {_a(what)} file is at most "
                         f"{_size_text(bound)}")
    return b"".join(chunks)


def decode(data: bytes, path, what: str) -> str:
    """``data`` (the bytes of the ``what`` file ``path``) as UTF-8 text without a BOM."""
    if data.startswith(b"\xef\xbb\xbf"):
        raise InputError(f"{where(path, 1)}: the file starts with a byte-order mark (BOM): "
                         f"{_a(what)} file is UTF-8 without one; save it without the BOM")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise InputError(f"{path}:{line}: not UTF-8 text (byte {data[e.start]:#04x}); "
                         f"{_a(what)} file is UTF-8") from None


def read_text(path, what: str) -> str:
    """The UTF-8 text of the ``what`` file ``path`` (e.g. "task"), or one InputError."""
    return decode(read_bytes(path, what), path, what)


_AT_LINE = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def parse_toml(text: str, path, what: str) -> dict:
    """The TOML ``text`` of the ``what`` file ``path`` as a dict, or one InputError
    naming the line (a value nested too deeply included)."""
    import tomllib

    if text.startswith("\ufeff"):
        raise InputError(f"{where(path, 1)}: the file starts with a byte-order mark (BOM): "
                         f"a TOML file is UTF-8 without one; save it without the BOM")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = str(e)
        m = _AT_LINE.search(msg)
        line = None
        if m:
            line = int(m.group(1))
            msg = f"{msg[:m.start()]} (column {m.group(2)})"
        raise InputError(f"{where(path, line)}: bad TOML: {msg}") from None
    except RecursionError:
        raise InputError(f"{where(path)}: bad TOML: values nested too deeply") from None


def read_toml(path, what: str) -> dict:
    """The ``what`` file ``path`` (task, sweep) read bounded and parsed as TOML."""
    return parse_toml(read_text(path, what), path, what)
