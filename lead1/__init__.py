"""LEAD1: an agent that learns explicit action definitions and plans with them.

Reimplementation of Kapočiūtė-Dzikienė & Raškinis (ITC 2012). The world-model learner,
rule emission and goal induction are SWI-Prolog modules (``prolog/``); this package runs
worlds, agents, baselines and experiments around them.

Importing it registers the tasks as Gymnasium environments (``lead1/Task01-v0`` ...,
``lead1/Grid-v0``; :mod:`lead1.envs.registration`) without importing Gymnasium: the ids
are registered when Gymnasium is imported, before or after ``lead1``.
"""

__version__ = "0.1.0"

from lead1.envs.registration import register_on_import as _register_on_import  # noqa: E402

_register_on_import()
