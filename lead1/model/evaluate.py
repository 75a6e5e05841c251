"""A world model's predictions of recorded transitions, and how right they are: what
``lead1 predict`` prints and the benchmarks report."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence


@dataclass(frozen=True)
class Score:
    """How a model's predictions compare with the recorded next percepts."""

    transitions: int        # transitions with a recorded next percept
    cells: int              # cells predicted, over those
    right: int              # cells predicted right
    exact: int              # transitions whose every cell was right
    known: int              # cells with a prediction (right or wrong)

    @property
    def unknown(self) -> int:
        return self.cells - self.known

    def text(self) -> str:
        """``lead1 predict``'s summary line."""
        return (f"{self.right / self.cells:.1%} of next cells right ({self.right}/{self.cells}), "
                f"{self.exact}/{self.transitions} percepts exact "
                f"({self.exact / self.transitions:.1%}), {self.unknown} cells without a prediction")


def predict_transitions(model, transitions: Sequence) -> tuple[list[list], Score | None]:
    """The model's next percept for every transition (None for a cell it cannot
    predict), and their :class:`Score` against the recorded next percepts (None when no
    transition records one)."""
    predictions, cells, right, exact, known, scored = [], 0, 0, 0, 0, 0
    for t in transitions:
        pred = model.predict(t.percept, t.action)
        predictions.append(pred)
        if t.next is not None:
            scored += 1
            ok = sum(p == n for p, n in zip(pred, t.next))
            cells += len(pred)
            right += ok
            known += sum(p is not None for p in pred)
            exact += ok == len(pred)
    return predictions, (Score(scored, cells, right, exact, known) if scored else None)
