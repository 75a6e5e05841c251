"""Big stores cross the bridge in slices and are read into shared tuples: the same
transitions, models and files as in one piece (what the CLI's memory figures rest on)."""
from __future__ import annotations

import numpy as np

from lead1.envs.walks import random_walks
from lead1.model import world_model
from lead1.model.transitions import Transition, read_transitions, write_transitions
from lead1.model.vocabulary import PAPER_ACTIONS, PAPER_LABELS, Vocabulary
from lead1.model.world_model import WorldModel


def _walk(n=300):
    return [(tuple(p), a, tuple(q)) for p, a, q in
            random_walks(np.random.default_rng(3), 5, n, 2)]


def _model(name):
    return WorldModel(name, Vocabulary((5, 5), PAPER_ACTIONS, PAPER_LABELS, (), True))


def test_sliced_store_equals_the_whole(monkeypatch, tmp_path):
    triples = _walk()
    whole = _model("big_whole")
    added_whole = whole.add_many(triples)
    # 7 transitions a call (7 * 2 * 25 values), so the store crosses in many slices
    monkeypatch.setattr(world_model, "CHUNK_CELLS", 350)
    sliced = _model("big_sliced")
    assert sliced._chunk() == 7
    assert sliced.add_many(triples) == added_whole < len(triples)
    assert list(sliced.iter_experience()) == whole.experience() == sliced.experience()
    whole.learn()
    sliced.learn()
    assert sliced.trees() == whole.trees()
    sliced.save_files(tmp_path / "s.pl")
    monkeypatch.setattr(world_model, "CHUNK_CELLS", 10**9)
    whole.save_files(tmp_path / "w.pl")
    assert (tmp_path / "s.experience.jsonl").read_bytes() == \
        (tmp_path / "w.experience.jsonl").read_bytes()
    whole.clear()
    sliced.clear()


def test_read_transitions_shares_percept_tuples(tmp_path):
    triples = _walk(50)
    f = tmp_path / "t.jsonl"
    write_transitions(f, [Transition((5, 5), p, a, q) for p, a, q in triples])
    ts = read_transitions(f)
    assert [(t.percept, t.action, t.next) for t in ts] == triples
    # a step's next percept is the following step's percept: one tuple for both
    follows = [k for k in range(1, len(ts)) if ts[k].percept == ts[k - 1].next]
    assert follows and all(ts[k].percept is ts[k - 1].next for k in follows)
