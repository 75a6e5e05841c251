"""The ``lead1`` command line: thin commands that parse, call and print.

Every command turns a :class:`lead1.errors.Lead1Error` into one message on stderr and exit
status 1; heavy modules (Prolog, matplotlib) are imported inside the commands that need
them, so ``lead1 --help`` starts nothing.
"""
from __future__ import annotations

import functools
import sys

import click

from lead1 import __version__
from lead1.errors import Lead1Error


class _Lead1Group(click.Group):
    """A click group whose commands report Lead1Error as one line, never a traceback."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except Lead1Error as e:
            click.echo(f"lead1: error: {e}", err=True)
            sys.exit(1)
        except KeyboardInterrupt:
            click.echo("lead1: interrupted", err=True)
            sys.exit(130)


@click.group(cls=_Lead1Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="lead1")
def main():
    """LEAD1: learn explicit action definitions in grid worlds and plan with them."""


def _task_argument(f):
    return click.argument("task", metavar="TASK")(f)


# --- worlds and tasks (issue 3) -------------------------------------------------------

# --- world-model learner (issue 4) ----------------------------------------------------

# --- agents and experiments (issues 5-7) ----------------------------------------------


if __name__ == "__main__":  # pragma: no cover
    main()
