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
            if _SIGNALLED:              # the signal landed in Prolog, which reported it
                click.echo("lead1: terminated", err=True)   # as an error of its own
                sys.exit(143)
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


def short_int(n: int, digits: int = 20) -> str:
    """``n`` in full if it has at most ``digits`` digits, else its first and last digits
    and how many there are (``"10000000...0000 (100 digits)"``, the dots one ellipsis
    character): a huge seed keeps a table's row whole instead of cut at the column's edge."""
    s = str(n)
    if len(s) <= digits:
        return s
    sign = "-" if s.startswith("-") else ""
    d = s.lstrip("-")
    return f"{sign}{d[:8]}\u2026{d[-4:]} ({len(d)} digits)"


def compact_count(n: int) -> str:
    """A count for a progress bar: in full up to 12 digits, else as ``1.23e30`` (a
    huge total must not push the bar's other columns out of the line)."""
    s = str(n)
    if len(s) <= 12:
        return s
    return f"{s[0]}.{s[1:3]}e{len(s) - 1}"


def print_table(table, width: int) -> None:
    """Print a rich table on stdout; at a fixed width when stdout is not a terminal."""
    from rich.console import Console

    console = Console()
    if not console.is_terminal:
        console = Console(width=width)
    console.print(table)



#: redraws of the bars a second: rich's 10 took 2.5% of a core from the workers of a
#: reproduce on a terminal (0.18 s of drawing a wall second), for counts that change a
#: few times a second
REFRESH_PER_SECOND = 2


class Bars:
    """The one progress display of ``lead1 run``, ``reproduce`` and ``sweep``: rows of
    done / total on stderr, started at the first :meth:`start` (so a bad option, found
    before, leaves no bar), stopped by :meth:`stop` or leaving the ``with`` block.

    ``rows``: (name, description, unit, time left shown) a row; the description is rich
    markup (escape what comes from files). ``terminal_only``: draw nothing unless stderr
    is a terminal (``lead1 run``, whose error line must not follow a blank one); otherwise
    a log gets the final state of the bars when they stop.
    """

    def __init__(self, rows, terminal_only: bool = False):
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)
        from rich.table import Column
        from rich.text import Text

        class Counts(MofNCompleteColumn):
            """done/total, huge values shortened (compact_count)."""

            def render(self, task):
                total = "?" if task.total is None else compact_count(int(task.total))
                done = compact_count(int(task.completed))
                return Text(f"{done:>{len(total)}}/{total}", style="progress.download")

        class TimeLeft(TimeRemainingColumn):
            """Time left, from the rate so far: on the rows that ask for it only; beyond
            99 days, "> 99 days" (a huge number of hours would take the line)."""

            def render(self, task):
                if not task.fields["left"]:
                    return Text("")
                left = task.time_remaining
                if left is not None and left > 99 * 86400:
                    return Text("> 99 days", style="progress.remaining")
                return super().render(task)

        err = Console(stderr=True)
        hide = terminal_only and not err.is_terminal
        self.rows = list(rows)
        self.progress = Progress(
            # the counts never cut ("924/1000000…"): the bar gives way to them, and a
            # huge total is shortened (1.00e30), so it cannot take the line either
            TextColumn("{task.description}"),
            BarColumn(table_column=Column(ratio=1, max_width=40)),
            Counts(table_column=Column(no_wrap=True)),
            TextColumn("{task.fields[unit]}"), TimeElapsedColumn(),
            TextColumn("{task.fields[left]}"), TimeLeft(), console=err, transient=hide,
            disable=hide, refresh_per_second=REFRESH_PER_SECOND)
        self.ids: dict[str, int] = {}

    def start(self, **totals: int) -> None:
        """Show the bars (once), each row's total given by its name."""
        if self.ids:
            return
        self.progress.start()
        for name, description, unit, left in self.rows:
            self.ids[name] = self.progress.add_task(description, total=totals[name],
                                                    unit=unit, left="left" if left else "")

    def set(self, name: str, completed: int) -> None:
        self.progress.update(self.ids[name], completed=completed)

    def advance(self, name: str, n: int = 1) -> None:
        self.progress.advance(self.ids[name], n)

    def stop(self) -> None:
        if self.ids:
            self.progress.stop()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()

    @classmethod
    def for_trials(cls, executor) -> "Bars":
        """The two rows of a run of many trials (reproduce, sweep): trials, then epochs
        with the time left; :meth:`show` is its ``on_progress``."""
        from rich.markup import escape

        return cls([("trials", f"[bold]trials ({escape(executor.describe())})", "", False),
                    ("epochs", "[bold]epochs", "", True)])

    def show(self, state) -> None:
        """``on_progress`` of :func:`lead1.runs.loop.run_plan`: a RunState shown."""
        self.start(trials=state.trials_total, epochs=state.epochs_total)
        self.set("trials", state.trials_done)
        self.set("epochs", state.epochs_done)


def task_argument(f):
    return click.argument("task", metavar="TASK")(f)
