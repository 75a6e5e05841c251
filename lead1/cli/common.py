"""What every ``lead1`` command shares: the group that turns a
:class:`lead1.errors.Lead1Error` into one line, signals into a clean stop, and the
helpers for tables and the task argument."""
from __future__ import annotations

import sys

import click

from lead1.errors import Lead1Error, printable


class Lead1Group(click.Group):
    """A click group whose commands report Lead1Error as one line, never a traceback."""

    def main(self, *args, **kwargs):
        """click's main, then standard output flushed here: a stdout that cannot be
        written (``lead1 tasks > /dev/full``, a closed pipe; ``--help`` and
        ``--version`` too, which click prints before any command runs) is one line on
        stderr and exit status 1, not a traceback at the interpreter's exit."""
        try:
            rv = super().main(*args, **kwargs)
        except SystemExit as e:
            _flush_stdout()
            raise e
        except OSError as e:
            if not _from_stdout(e):
                raise
            _stdout_failed(e)
        _flush_stdout()
        return rv

    def invoke(self, ctx):
        import signal
        import threading

        # after a kill -9, multiprocessing's resource tracker (started with the first
        # worker pool, with these -W options) frees the pool's semaphores, as it should,
        # and would warn about "leaked semaphore objects" besides: a cosmetic line
        sys.warnoptions.append("ignore:resource_tracker:UserWarning")
        if threading.current_thread() is threading.main_thread():
            # a plain kill (SIGTERM) unwinds like Ctrl-C: every output's temporary file
            # is removed and a pre-existing output stays as it was
            signal.signal(signal.SIGTERM, _terminated)
        try:
            return super().invoke(ctx)
        except Lead1Error as e:
            # printable: a label or path from a file could hold a terminal's escapes
            click.echo(f"lead1: error: {printable(e)}", err=True)
            sys.exit(1)
        except _Terminated:
            click.echo("lead1: terminated", err=True)
            sys.exit(143)
        except KeyboardInterrupt:
            click.echo("lead1: interrupted", err=True)
            sys.exit(130)
        except OSError as e:
            if _from_stdout(e):         # a write to stdout failed (a full disk, a pipe)
                _stdout_failed(e)
            raise
        except Exception as e:
            # a signal while C code runs (SWI-Prolog starting) comes back wrapped
            # (as a SystemError that has lost the signal's exception, at times)
            if _SIGNALLED or _caused_by(e, _Terminated):
                click.echo("lead1: terminated", err=True)
                sys.exit(143)
            if _caused_by(e, KeyboardInterrupt):
                click.echo("lead1: interrupted", err=True)
                sys.exit(130)
            raise


def _from_stdout(e: OSError) -> bool:
    """True if ``e`` was raised writing standard output: a frame of its traceback
    holds sys.stdout (click.echo's ``file``, rich's ``Console.file``)."""
    out = sys.stdout
    targets = [out, getattr(out, "buffer", None)]
    tb = e.__traceback__
    while tb is not None:
        for v in tb.tb_frame.f_locals.values():
            if any(v is t for t in targets if t is not None) or \
                    any(getattr(v, "file", None) is t for t in targets if t is not None):
                return True
        tb = tb.tb_next
    return False


def _stdout_failed(e: OSError):
    """Say in one line that stdout cannot be written, and exit 1. Standard output is
    pointed at /dev/null first: the interpreter flushes it again as it exits."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
    reason = e.strerror or str(e)
    click.echo(f"lead1: error: cannot write to standard output: {reason}", err=True)
    sys.exit(1)


def _flush_stdout() -> None:
    try:
        sys.stdout.flush()
    except (OSError, ValueError) as e:
        _stdout_failed(e if isinstance(e, OSError) else OSError(str(e)))


def _caused_by(e: BaseException, kind: type) -> bool:
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, kind):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


class _Terminated(BaseException):
    """SIGTERM arrived (raised by the handler, like KeyboardInterrupt for SIGINT)."""


_SIGNALLED = False


def _terminated(signum, frame):
    global _SIGNALLED
    _SIGNALLED = True
    raise _Terminated()


def print_table(table, width: int) -> None:
    """Print a rich table on stdout; at a fixed width when stdout is not a terminal."""
    from rich.console import Console

    console = Console()
    if not console.is_terminal:
        console = Console(width=width)
    console.print(table)



def task_argument(f):
    return click.argument("task", metavar="TASK")(f)
