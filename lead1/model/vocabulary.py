"""What a world model's percepts and actions are made of: its vocabulary.

A percept is a tuple of label names: first the ``H x W`` grid cells of the view, row by
row, then one value per named *attribute* (e.g. what the agent carries), in the order of
``attributes``. The decision trees test and predict attributes exactly like cells; in
Prolog and in model files they are the cells ``H*W + 1 ...``. Actions are names, in the
environment's order (an agent's random choices index into that order, so it is part of
the vocabulary, not sorted).

The paper's worlds are one vocabulary among others: eight labels and the four moves,
no attributes, a view that wraps around its edges on a torus::

    Vocabulary((5, 5), PAPER_ACTIONS, PAPER_LABELS, wraps=True)

``labels`` lists the labels a model knows (those its data showed, or the environment
declares); a model file records them, and input that shows a label outside a model's
declared labels is refused where it is checked against that model.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

#: The paper's four moves, in the order every paper-world agent uses.
PAPER_ACTIONS: tuple[str, ...] = ("up", "down", "left", "right")
#: The paper's labels: six world labels, ``wall`` (beyond a bounded world's edge) and
#: ``agent`` (the agent's cell in an allocentric view).
PAPER_LABELS: tuple[str, ...] = ("ground", "sand", "flower", "tree", "rock", "water",
                                 "wall", "agent")


@dataclass(frozen=True)
class Vocabulary:
    """The shape, actions, labels and attributes of a model's percepts.

    ``shape``: (rows, columns) of the view's grid; (0, 0) for none, a percept of
    attributes only (a Boolean network: docs/networks.md). ``actions``: action names, in the
    environment's order. ``labels``: the labels known (any order; kept as given).
    ``attributes``: names of the percept's values after the grid. ``wraps``: whether
    the view wraps around its edges (a torus seen egocentrically), which decides how
    offsets between cells are worded.
    """

    shape: tuple[int, int]
    actions: tuple[str, ...] = PAPER_ACTIONS
    labels: tuple[str, ...] = PAPER_LABELS
    attributes: tuple[str, ...] = ()
    wraps: bool = False

    def __post_init__(self):
        h, w = self.shape
        # (0, 0): no grid, a percept of attributes only (a Boolean network's variables)
        if not (isinstance(h, int) and isinstance(w, int)
                and ((h > 0 and w > 0) or (h == 0 and w == 0))):
            raise ValueError(f"shape: expected (H, W) of positive integers, or (0, 0), "
                             f"got {self.shape!r}")
        object.__setattr__(self, "shape", (h, w))
        for name in ("actions", "labels", "attributes"):
            values = tuple(getattr(self, name))
            if not all(isinstance(v, str) and v for v in values):
                raise ValueError(f"{name}: expected non-empty strings, got {values!r}")
            if len(set(values)) != len(values):
                raise ValueError(f"{name}: duplicates in {values!r}")
            object.__setattr__(self, name, values)
        if not self.actions:
            raise ValueError("actions: at least one action is needed")

    @property
    def grid_cells(self) -> int:
        """H * W: the grid part of a percept."""
        return self.shape[0] * self.shape[1]

    @property
    def size(self) -> int:
        """Values in a percept: the grid cells, then the attributes."""
        return self.grid_cells + len(self.attributes)

    def with_labels(self, labels: Sequence[str]) -> "Vocabulary":
        """This vocabulary with ``labels`` added (new ones appended, order kept)."""
        known = list(self.labels)
        known.extend(lab for lab in dict.fromkeys(labels) if lab not in self.labels)
        return Vocabulary(self.shape, self.actions, tuple(known), self.attributes, self.wraps)


def paper_vocabulary(shape: tuple[int, int], wraps: bool = True) -> Vocabulary:
    """The vocabulary of the paper's worlds for a view of ``shape``."""
    return Vocabulary(tuple(shape), PAPER_ACTIONS, PAPER_LABELS, (), wraps)
