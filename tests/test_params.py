"""Agent parameters (lead1.agents.params): one parser, one conversion and check for all."""
from __future__ import annotations

import dataclasses
import re

import pytest
from click.testing import CliRunner

from lead1.agents.adp import ADPParams
from lead1.agents.lead1 import Lead1Config
from lead1.agents.params import make_params, merge_option, parse_assignments
from lead1.agents.qlearning import QLearningParams
from lead1.cli import main
from lead1.errors import InputError


def test_every_agent_declares_each_parameter_with_its_range():
    for cls in (Lead1Config, QLearningParams, ADPParams):
        for f in dataclasses.fields(cls):
            assert f.metadata, f"{cls.__name__}.{f.name} is not made with param()"
            # the defaults pass their own checks
            assert getattr(make_params(cls, {f.name: f.default}, "x"), f.name) == f.default


def test_assignments_stay_text_and_bad_ones_are_refused():
    assert parse_assignments(["a=1", " b = x y ", "c="]) == {"a": "1", "b": "x y", "c": ""}
    for items, match in ((["a"], "expected key=value"), (["=3"], "expected key=value"),
                         (["a=1", "a=2"], "--param a: given twice")):
        with pytest.raises(InputError, match=match):
            parse_assignments(items)


def test_text_and_values_convert_by_the_fields_type():
    c = make_params(Lead1Config, {"p_rnd": "0.1", "max_depth": "2", "search": "shallowest",
                                  "time_limit": "1"}, "lead1 agent")
    assert (c.p_rnd, c.max_depth, c.search, c.time_limit) == (0.1, 2, "shallowest", 1.0)
    assert isinstance(c.time_limit, float) and isinstance(c.max_depth, int)
    p = make_params(ADPParams, {"n_e": 3, "discount": 0.5}, "adp")
    assert (p.n_e, p.discount) == (3, 0.5)


@pytest.mark.parametrize("cls,key,value,match", [
    (Lead1Config, "max_depth", "2.9", "must be an integer, got '2.9'"),
    (Lead1Config, "max_depth", 2.9, "must be an integer, got 2.9"),
    (Lead1Config, "plan_depth", True, "must be an integer, got True"),
    (Lead1Config, "plan_depth", "True", "must be an integer"),
    (Lead1Config, "node_cap", "1e30", "must be an integer, got '1e30'"),
    (Lead1Config, "node_cap", 1e30, "must be an integer"),
    (Lead1Config, "node_budget", str(10 ** 30), "must be a 64-bit integer"),
    (Lead1Config, "time_limit", "inf", "must be a finite number, got 'inf'"),
    (Lead1Config, "time_limit", float("nan"), "must be a finite number"),
    (Lead1Config, "time_limit", "-1", "must be >= 0 (0: no limit), got -1"),
    (Lead1Config, "max_depth", "11", "must be an integer in 0..10, got 11"),
    (Lead1Config, "search", "widest", "must be one of paper, shallowest"),
    (Lead1Config, "search", 3, "must be a string"),
    (ADPParams, "n_e", "1.5", "must be an integer, got '1.5'"),
    (ADPParams, "discount", "1", "must be in (0, 1), got 1"),
    (QLearningParams, "epsilon", True, "must be a finite number, got True"),
    (QLearningParams, "learning_rate", "0", "must be in (0, 1], got 0"),
])
def test_values_that_would_change_silently_are_refused(cls, key, value, match):
    with pytest.raises(InputError, match=rf"^agent: parameter '{key}' {re.escape(match)}"):
        make_params(cls, {key: value}, "agent")


def test_search_given_twice_must_agree():
    assert merge_option({"p_rnd": "0"}, "search", "paper", "--search") == {
        "p_rnd": "0", "search": "paper"}
    assert merge_option({"search": "paper"}, "search", "paper", "--search")["search"] == "paper"
    assert merge_option({"search": "paper"}, "search", None, "--search") == {"search": "paper"}
    with pytest.raises(InputError, match="--search shallowest and --param search=paper "
                                         "contradict each other"):
        merge_option({"search": "paper"}, "search", "shallowest", "--search")


@pytest.mark.parametrize("extra,match", [
    (["--agent", "lead1", "--param", "max_depth=2.9"],
     "lead1 agent: parameter 'max_depth' must be an integer, got '2.9'"),
    (["--agent", "lead1", "--param", "plan_depth=True"],
     "lead1 agent: parameter 'plan_depth' must be an integer, got 'True'"),
    (["--agent", "lead1", "--param", "node_cap=1e30"],
     "lead1 agent: parameter 'node_cap' must be an integer, got '1e30'"),
    (["--agent", "lead1", "--param", "time_limit=inf"],
     "lead1 agent: parameter 'time_limit' must be a finite number, got 'inf'"),
    (["--agent", "lead1", "--search", "shallowest", "--param", "search=paper"],
     "--search shallowest and --param search=paper contradict each other: give one"),
    (["--agent", "adp", "--param", "n_e=1.5"],
     "adp: parameter 'n_e' must be an integer, got '1.5'"),
])
def test_cli_refuses_with_one_line_naming_the_parameter(tmp_path, extra, match):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "1", "--epochs", "2", "--out", str(out), *extra])
    assert res.exit_code == 1
    assert res.output == f"lead1: error: {match}\n"
    assert not out.exists()


def test_a_refused_parameter_leaves_the_trace_file_alone(tmp_path):
    trace = tmp_path / "t.jsonl"
    trace.write_text("earlier\n")
    res = CliRunner().invoke(main, ["run", "1", "--epochs", "2", "--param", "p_rnd=2",
                                    "--trace", str(trace)])
    assert res.exit_code == 1 and "parameter 'p_rnd' must be in [0, 1]" in res.output
    assert trace.read_text() == "earlier\n"
