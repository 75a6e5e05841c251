"""Random-walk experience in random layouts: the data world models are learned and tested on.

Used by tests, benchmarks and the README's examples; all randomness from the generator given.
"""
from __future__ import annotations

import numpy as np

from lead1.envs.world import ACTIONS, World, random_layout

Triple = tuple[tuple[str, ...], str, tuple[str, ...]]


def random_walks(rng: np.random.Generator, size, n: int, n_layouts: int,
                 obstacle_fraction: float = 0.3) -> list[Triple]:
    """``n`` random-walk transitions (percept, action, next) spread over ``n_layouts``
    random torus layouts of ``size`` (an int for square, or (H, W)), egocentric view."""
    out: list[Triple] = []
    for k in range(n_layouts):
        world = World(random_layout(rng, size, obstacle_fraction))
        cells = world.passable_cells()
        pos = cells[int(rng.integers(len(cells)))]
        for _ in range(n // n_layouts + (1 if k < n % n_layouts else 0)):
            action = ACTIONS[int(rng.integers(len(ACTIONS)))]
            nxt = world.step(pos, action)
            out.append((world.percept(pos), action, world.percept(nxt)))
            pos = nxt
    return out


def every_transition(rng: np.random.Generator, size, n_layouts: int,
                     obstacle_fraction: float = 0.3):
    """Every (position, action) of ``n_layouts`` fresh random layouts: the queries
    ``[percept, action]`` and the true next percepts, for measuring transfer."""
    queries, truth = [], []
    for _ in range(n_layouts):
        world = World(random_layout(rng, size, obstacle_fraction))
        for pos in world.passable_cells():
            for action in ACTIONS:
                queries.append([list(world.percept(pos)), action])
                truth.append(list(world.percept(world.step(pos, action))))
    return queries, truth
