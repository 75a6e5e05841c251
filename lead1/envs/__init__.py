"""Worlds and environments: the adapter contract, the project's grid worlds and tasks as
Gymnasium envs, Farama's MiniGrid, rendering and recording (as Minigrid keeps ``core/``
and ``envs/``)."""
