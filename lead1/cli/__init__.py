"""The ``lead1`` command line: thin commands that parse, call and print, one module a
family of commands (:mod:`lead1.cli.worlds`, ``learning``, ``rules``, ``run``,
``experiments``, ``networks``), grouped by :func:`main`.

Every command turns a :class:`lead1.errors.Lead1Error` into one message on stderr and exit
status 1 (:class:`lead1.cli.common.Lead1Group`); heavy modules (Prolog, gymnasium,
matplotlib) are imported inside the commands that need them, so ``lead1 --help`` starts
nothing.
"""
from __future__ import annotations

import click

from lead1 import __version__
from lead1.cli import experiments, learning, networks, rules, run, worlds
from lead1.cli.common import Lead1Group


@click.group(cls=Lead1Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="lead1")
def main():
    """LEAD1: learn explicit action definitions in grid worlds and plan with them."""


for _command in (worlds.tasks_cmd, worlds.show_cmd, run.run, experiments.reproduce,
                 experiments.sweep_cmd, experiments.plot, learning.learn_cmd,
                 learning.predict_cmd, rules.rules_group, networks.bnet_cmd):
    main.add_command(_command)

