"""LEAD1: an agent that learns explicit action definitions and plans with them.

Reimplementation of Kapočiūtė-Dzikienė & Raškinis (ITC 2012). The world-model learner,
rule emission and goal induction are SWI-Prolog modules (``prolog/``); this package runs
worlds, agents, baselines and experiments around them.
"""

__version__ = "0.1.0"
