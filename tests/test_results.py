"""Results files (lead1.runs.results): the schema, the strict reader, resuming, the verdict."""
from __future__ import annotations

import json

import pytest

from lead1.runs import results
from lead1.errors import InputError
from lead1.runs.trial import run_trial
from lead1.runs.results import (
    FIELDS, ResultsWriter, make_row, parse_results, read_results, resume, row_line,
    summarize, summarize_trials, write_results,
)
from lead1.envs.tasks import load_task


def row(trial=0, epoch=0, actions=3, optimal=2, reached=True, task="t", agent="a", **kw):
    return make_row(task, agent, trial, trial, epoch, actions, optimal, reached, **kw)


def test_a_row_is_its_fields_in_file_order():
    line = row_line(make_row("task01", "adp", 0, 0, 0, 7, 2, True))
    assert line == ('{"task": "task01", "agent": "adp", "trial": 0, "seed": 0, "epoch": 0, '
                    '"actions": 7, "optimal": 2, "reached": true}\n')
    # env only where given, after the others; optimal may be null
    line = row_line(make_row("t", "lead1", 1, 5, 2, 9, None, False, env="CartPole-v1"))
    assert list(json.loads(line)) == [*FIELDS, "env"]
    assert json.loads(line)["optimal"] is None and line.endswith('"env": "CartPole-v1"}\n')


def test_writer_flushes_whole_lines_and_reader_round_trips(tmp_path):
    rows = run_trial(load_task(1), "adp", trial=0, seed=0, epochs=3)
    rows.append(make_row("x", "y", 0, 0, 0, 4, None, False, env="MiniGrid-Empty-5x5-v0"))
    path = tmp_path / "r.jsonl"
    with ResultsWriter(path) as w:
        w.write(rows[0])
        assert not path.exists()                     # "w": whole, at close
        for r in rows[1:]:
            w(r)
    assert read_results(path) == rows
    with ResultsWriter(path, mode="a") as w:
        w.write(rows[0])
        text = path.read_text()                      # "a": each line visible at once
        assert text.endswith("\n") and json.loads(text.splitlines()[-1]) == rows[0]
        w.write(*rows[1:])
    assert read_results(path) == rows + rows


def test_a_failed_run_leaves_the_earlier_results_file(tmp_path):
    path = tmp_path / "r.jsonl"
    path.write_text("earlier\n")
    with pytest.raises(RuntimeError):
        with ResultsWriter(path) as w:
            w.write(make_row("x", "y", 0, 0, 0, 4, None, False))
            raise RuntimeError("the run failed")
    assert path.read_text() == "earlier\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r.jsonl"]


GOOD = ('{"task": "t", "agent": "adp", "trial": 0, "seed": 0, "epoch": 0, "actions": 3, '
        '"optimal": 2, "reached": true}')


@pytest.mark.parametrize("line,match", [
    ("{not json", r"r.jsonl:2: not a JSON line"),
    ("[1, 2]", r"r.jsonl:2: expected a JSON object"),
    ('{"task": "t"}', r"r.jsonl:2: field 'agent': missing"),
    (GOOD.replace('"epoch": 0', '"epoch": -1'), r"r.jsonl:2: field 'epoch': expected an "
                                                r"integer >= 0, got -1"),
    (GOOD.replace('"reached": true', '"reached": 1'), r"r.jsonl:2: field 'reached': "
                                                      r"expected true or false"),
    (GOOD.replace('"optimal": 2', '"optimal": 2.5'), r"r.jsonl:2: field 'optimal': "
                                                     r"expected an integer >= 0 or null"),
    (GOOD.replace('"trial": 0', '"trial": true'), r"r.jsonl:2: field 'trial'"),
    (GOOD.replace('"task": "t"', '"task": 3'), r"r.jsonl:2: field 'task': expected a string"),
    (GOOD[:-1] + ', "colour": "red"}', r"r.jsonl:2: field 'colour': not a results field"),
    (GOOD[:-1] + ', "env": ""}', r"r.jsonl:2: field 'env': expected an environment id"),
])
def test_strict_reader_names_file_line_and_field(tmp_path, line, match):
    path = tmp_path / "r.jsonl"
    path.write_text(GOOD + "\n" + line + "\n")
    with pytest.raises(InputError, match=match):
        read_results(path)
    with pytest.raises(InputError, match=match):   # the one reader of every command
        parse_results(path)


def test_strict_reader_refuses_a_cut_last_line_that_parse_leaves_out(tmp_path):
    path = tmp_path / "r.jsonl"
    path.write_text(GOOD + "\n" + GOOD[:30])
    with pytest.raises(InputError, match=r"r.jsonl:2: not a JSON line"):
        read_results(path)
    parsed = parse_results(path)
    assert parsed.cut and len(parsed.rows) == 1
    # a whole row without its final newline is a row (a file written by hand)
    path.write_text(GOOD + "\n" + GOOD)
    assert len(read_results(path)) == 2


def test_reader_missing_file_and_bad_bytes(tmp_path):
    with pytest.raises(InputError, match="none.jsonl: no such results file"):
        read_results(tmp_path / "none.jsonl")
    path = tmp_path / "r.jsonl"
    path.write_bytes(GOOD.encode() + b"\n\xff\xfe\n")
    with pytest.raises(InputError, match=r"r.jsonl:2: not UTF-8 text"):
        read_results(path)


def _trial(trial, epochs, **kw):
    return [row(trial=trial, epoch=e, **kw) for e in range(epochs)]


def test_resume_cuts_an_unfinished_tail_in_place(tmp_path):
    path = tmp_path / "r.jsonl"
    whole = "".join(row_line(r) for r in _trial(0, 3) + _trial(1, 3))
    path.write_text(whole + "".join(row_line(r) for r in _trial(2, 2)) + GOOD[:20])
    inode = path.stat().st_ino
    got = resume(path, {("t", "a", k, k): 3 for k in range(3)})
    assert got.finished == {("t", "a", 0, 0), ("t", "a", 1, 1)}
    assert (got.dropped_rows, got.cut_line) == (2, True)
    assert path.read_text() == whole and path.stat().st_ino == inode   # cut, not rewritten


def test_resume_keeps_finished_rows_byte_for_byte(tmp_path):
    path = tmp_path / "r.jsonl"
    # an unfinished trial (epoch 1 missing) between two finished ones; the finished lines
    # are written with other spacing than ours: they must come back as they were
    short = [row(trial=1, epoch=0), row(trial=1, epoch=2)]
    first = [json.dumps(r, separators=(",", ":")) + "\n" for r in _trial(0, 2)]
    last = [row_line(r) for r in _trial(2, 2)]
    path.write_text("".join(first) + "".join(row_line(r) for r in short) + "".join(last))
    got = resume(path, {("t", "a", k, k): 2 for k in range(3)})
    assert got.finished == {("t", "a", 0, 0), ("t", "a", 2, 2)} and got.dropped_rows == 2
    assert path.read_text() == "".join(first + last)
    assert not list(tmp_path.glob(".*"))                   # no temporary file left behind


def test_resume_of_a_finished_file_changes_nothing_and_longer_trials_are_an_error(tmp_path):
    path = tmp_path / "r.jsonl"
    write_results(path, _trial(0, 4))
    before = path.read_bytes()
    got = resume(path, {("t", "a", 0, 0): 4, ("t", "a", 1, 1): 4})
    assert got.finished == {("t", "a", 0, 0)} and (got.dropped_rows, got.cut_line) == (0, False)
    assert path.read_bytes() == before
    with pytest.raises(InputError, match=r"trial 0 \(seed 0\) has 4 epochs there but this "
                                         r"run asks for 3"):
        resume(path, {("t", "a", 0, 0): 3})
    assert resume(tmp_path / "none.jsonl", {}).finished == set()


def test_verdict_pools_the_last_epochs_of_every_trial():
    # trial 0: 10 epochs at 100 actions, then 50 at the optimum 2; trial 1: 60 epochs at 4
    rows = ([row(0, e, 100) for e in range(10)] + [row(0, e, 2) for e in range(10, 60)]
            + [row(1, e, 4) for e in range(60)])
    s = summarize(rows)[("t", "a")]
    assert (s.trials, s.epochs) == (2, 100)
    assert s.ratio == pytest.approx(300 / 200) and s.solved           # exactly 1.5: solved
    assert s.actions_pooled == 3.0 and s.optimal_mean == 2.0
    assert summarize(rows, last=55)[("t", "a")].solved is False       # 5 epochs at 100 in
    t0, t1 = summarize_trials(rows)
    assert (t0.trial, t0.epochs, t0.reached, t0.actions_mean, t0.ratio) == (0, 60, 60, 2, 1.0)
    assert (t1.trial, t1.actions_mean, t1.ratio) == (1, 4.0, 2.0)
    assert results.verdict(1.5) and not results.verdict(1.51) and results.verdict(None) is None


def test_without_optimal_lengths_the_summary_has_success_and_no_verdict():
    rows = [row(0, e, actions=10 + e, optimal=None, reached=e % 4 != 0,
                env="MiniGrid-Empty-5x5-v0") for e in range(8)]
    s = summarize(rows)[("t", "a")]
    assert s.ratio is None and s.optimal_mean is None and s.solved is None
    assert s.success == 6 / 8 and s.actions_pooled == sum(range(10, 18)) / 8
    (t,) = summarize_trials(rows)
    assert (t.ratio, t.optimal_mean, t.success, t.reached) == (None, None, 0.75, 6)
    # one epoch without its optimal length is enough to leave the ratio undefined
    mixed = _trial(1, 3) + [row(1, 3, optimal=None)]
    assert summarize(mixed)[("t", "a")].solved is None
