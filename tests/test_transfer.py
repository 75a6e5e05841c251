"""Laws that carry across view sizes: a model's relative law stated for another view."""
from __future__ import annotations

import numpy as np
from click.testing import CliRunner

from lead1.cli import main
from lead1.model.world_model import WorldModel
from lead1.model.transitions import Transition, write_transitions
from lead1.envs.walks import every_transition, random_walks


def _model(name, search, seed=0):
    m = WorldModel(name, (5, 5), search=search)
    m.add_many(random_walks(np.random.default_rng(seed), 5, 600, 4))
    m.learn()
    return m


def test_a_5x5_shallowest_model_predicts_7x7_and_9x9_torus_worlds():
    m = _model("t_transfer", "shallowest")
    for size in (7, 9, 5):
        m.resize((size, size))
        assert m.shape == (size, size)
        queries, truth = every_transition(np.random.default_rng(1000 + size), size, 3)
        cells = right = 0
        for (p, a), t in zip(queries, truth):
            pred = m.predict(p, a)
            cells += len(t)
            right += sum(x == y for x, y in zip(pred, t))
        assert right / cells >= 0.999, size


def _walk_file(path, size, seed, n):
    write_transitions(path, [Transition((size, size), p, a, q) for p, a, q in
                             random_walks(np.random.default_rng(seed), size, n, 4)])


def test_predict_accepts_another_view_size_for_a_relative_model_and_refuses_otherwise(tmp_path):
    runner = CliRunner()
    _walk_file(tmp_path / "t5.jsonl", 5, 0, 600)
    _walk_file(tmp_path / "t9.jsonl", 9, 1, 100)
    for search in ("shallowest", "paper"):
        r = runner.invoke(main, ["learn", str(tmp_path / "t5.jsonl"), "--search", search,
                                 "--out", str(tmp_path / f"{search}.pl")])
        assert r.exit_code == 0, r.output
    r = runner.invoke(main, ["predict", str(tmp_path / "shallowest.pl"), str(tmp_path / "t9.jsonl")])
    assert r.exit_code == 0, r.output
    assert "relative law stated for 9x9 views" in r.output
    assert "100.0% of next cells right" in r.output
    r = runner.invoke(main, ["predict", str(tmp_path / "paper.pl"), str(tmp_path / "t9.jsonl")])
    assert r.exit_code == 1
    assert "is for a 5x5 view and its laws are not relative" in r.output
    assert "Traceback" not in r.output


def test_search_relative_states_one_law_for_most_cells_and_predicts_as_shallowest():
    # a few cells searched, the law they share stated for the rest where it holds
    rel = _model("t_rel", "relative", seed=2)
    sh = _model("t_sh", "shallowest", seed=2)
    assert rel.stats()["learner"]["nodes"] < sh.stats()["learner"]["nodes"] / 2
    assert rel.stats()["trees"] == 25
    queries, truth = every_transition(np.random.default_rng(7), 5, 3)
    for (p, a), t in zip(queries, truth):
        assert rel.predict(p, a) == sh.predict(p, a) == t
    from lead1.model.bridge import query_once
    assert query_once("tree:model_consistent(M, V)", {"M": "t_rel"})["V"] == []
