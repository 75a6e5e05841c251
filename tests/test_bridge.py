"""The janus bridge: one importer, constant queries, errors as exceptions, a clear set-up error."""
from __future__ import annotations

import ast
import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT
from lead1.errors import PrologError


def test_prolog_error_carries_prolog_message(prolog):
    with pytest.raises(PrologError, match="atom_length"):
        prolog.query_once("atom_length(X, _)", {})


def test_failed_query_raises(prolog):
    with pytest.raises(PrologError, match="failed"):
        prolog.query_once("X == b", {"X": "a"})
    assert prolog.query_bool("X == a", {"X": "a"}) is True
    assert prolog.query_bool("X == b", {"X": "a"}) is False


def test_str_arrives_as_atom(prolog):
    assert prolog.query_bool("atom(X)", {"X": "ground"})


def test_project_modules_loaded(prolog):
    assert prolog.query_bool("current_predicate(plan:plan/5)")


def test_mismatched_home_is_one_clear_sentence_not_a_crash():
    env = dict(os.environ, SWI_HOME_DIR=str(ROOT / "tests"))
    code = ("import lead1.model.bridge as p\n"
            "from lead1.errors import SetupError\n"
            "try:\n    p.janus()\nexcept SetupError as e:\n    print('SETUP', e)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.strip()
    assert out.startswith(f"SETUP janus-swi cannot start SWI-Prolog from the home {ROOT / 'tests'}")
    assert ">= 9.1.12" in out and "unset SWI_HOME_DIR" in out and "scripts/setup" in out
    assert out.count("\n") == 0


def test_only_the_bridge_imports_janus():
    importers = [p.relative_to(ROOT) for p in (ROOT / "lead1").rglob("*.py")
                 if re.search(r"^\s*(import|from)\s+janus_swi", p.read_text(), re.M)]
    assert [str(p) for p in importers] == ["lead1/model/bridge.py"]


_QUERY_CALLS = {"query_once", "query_bool", "_q"}


def _query_problems(source: str, name: str) -> list[str]:
    """Where ``source`` builds a Prolog query from parts: an f-string, ``%`` or ``+``
    (anything but a constant string) as the query argument of query_once, query_bool or a
    wrapper ``_q``, or a module-level ``_Q...`` / ``_...`` query constant built so."""
    tree = ast.parse(source)
    problems = []

    def built(node) -> bool:
        return isinstance(node, (ast.JoinedStr, ast.BinOp)) or (
            isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("format", "join"))

    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if fname in _QUERY_CALLS and node.args and built(node.args[0]):
                problems.append(f"{name}:{node.lineno}: {fname}() of a built string")
    for node in tree.body:
        if isinstance(node, ast.Assign) and built(node.value):
            for t in node.targets:
                if isinstance(t, ast.Name) and re.fullmatch(r"_[A-Z][A-Z0-9_]*", t.id):
                    problems.append(f"{name}:{node.lineno}: constant {t.id} is built")
    return problems


def test_no_built_queries():
    problems = [msg for p in sorted((ROOT / "lead1").rglob("*.py"))
                for msg in _query_problems(p.read_text(), str(p.relative_to(ROOT)))]
    assert problems == []


def test_the_query_scan_catches_wrappers_and_built_constants():
    bad = ('_Q_A = "x(" + "Y)"\n'
           '_Q_B = f"p({1})"\n'
           'def f(self, v):\n'
           '    self._q(f"lead1_api:p({v})")\n'
           '    query_once("a" + v)\n'
           '    prolog.query_bool("q(~w)".format(v))\n')
    assert len(_query_problems(bad, "bad.py")) == 5
    good = ('_Q_A = "lead1_api:p(M, X)"\n'
            'def f(self):\n'
            '    self._q(_Q_A, X=1)\n'
            '    prolog.query_once(_Q_A, {"M": "m"})\n')
    assert _query_problems(good, "good.py") == []


def test_python_calls_only_the_api():
    """lead1/model/world_model.py, goal_test.py and planner.py query only lead1_api:..., with no
    Prolog control constructs in their query strings."""
    for name in ("model/world_model.py", "model/goal_test.py", "model/planner.py"):
        tree = ast.parse((ROOT / "lead1" / name).read_text())
        queries = [n.value.value for n in tree.body
                   if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)
                   and isinstance(n.value.value, str)
                   and any(isinstance(t, ast.Name) and t.id.startswith("_") for t in n.targets)]
        assert queries, name
        for q in queries:
            assert re.fullmatch(r"lead1_api:[a-z_]+\([A-Za-z, ]*\)", q), (name, q)
            for construct in ("->", "catch", "forall", "current_predicate", ";"):
                assert construct not in q, (name, q)


def test_the_bridge_consults_the_api_only():
    src = (ROOT / "lead1" / "model" / "bridge.py").read_text()
    assert 'API = "lead1_api.pl"' in src
    assert "MODULES" not in src


def test_help_does_not_start_prolog():
    """``lead1 --help`` imports neither Prolog nor the modules that only commands need (the
    world model, the output files' writer): its start-up is click's and the commands'."""
    heavy = ('janus_swi', 'matplotlib', 'lead1.model.world_model', 'lead1.outputs')
    code = ("import sys\nfrom lead1.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            f"print('HEAVY', sorted(m for m in {heavy!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "Usage" in proc.stdout
    assert proc.stdout.strip().splitlines()[-1] == "HEAVY []"


def test_python_and_prolog_have_one_list_of_search_orders(prolog):
    """The learner's search orders: the Python list that click, the agent's parameters
    and WorldModel check is the list Prolog's check takes."""
    from lead1.agents.lead1 import Lead1Config
    from lead1.cli.learning import learn_cmd
    from lead1.cli.run import run
    from lead1.model.world_model import SEARCHES

    assert tuple(prolog.query_once("lead1_api:search_orders(Os)", {})["Os"]) == SEARCHES
    choices = {p.name: p.type.choices for cmd in (learn_cmd, run) for p in cmd.params
               if p.name == "search"}
    assert choices and all(tuple(c) == SEARCHES for c in choices.values())
    import dataclasses
    field = {f.name: f for f in dataclasses.fields(Lead1Config)}["search"]
    assert tuple(field.metadata["choices"]) == SEARCHES


def test_learner_options_cross_as_one_dict(prolog):
    """WorldModel sends one dict (budgets left out when unlimited); Prolog's option/2,3
    read it as the learner's options."""
    from lead1.model.world_model import WorldModel

    m = WorldModel("opts_dict", (3, 3), max_depth=2, search="shallowest", node_budget=50)
    assert m.options() == {"max_depth": 2, "search": "shallowest", "node_budget": 50}
    got = prolog.query_once("tree:model_option(M, max_depth, D), tree:model_option(M, search, S),"
                            " tree:model_option(M, node_budget, B),"
                            " tree:model_option(M, time_limit, T)", {"M": "opts_dict"})
    assert (got["D"], got["S"], got["B"], got["T"]) == (2, "shallowest", 50, "inf")


def _stack_limit_in_fresh_process(value):
    env = dict(os.environ)
    env.pop("LEAD1_STACK_LIMIT", None)
    if value is not None:
        env["LEAD1_STACK_LIMIT"] = value
    code = ("import lead1.model.bridge as b\n"
            "from lead1.errors import SetupError\n"
            "try:\n    j = b.janus()\nexcept SetupError as e:\n    print('SETUP', e)\n"
            "else:\n    print(j.query_once('current_prolog_flag(stack_limit, X)')['X'])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_the_prolog_stacks_may_grow_past_swi_prologs_default():
    # a big view's index fills most of SWI-Prolog's default 1 GB (BabyAI-OpenDoor)
    from lead1.model.bridge import STACK_LIMIT_MAX
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    expected = max(1 << 30, min(STACK_LIMIT_MAX, memory // 4))
    assert int(_stack_limit_in_fresh_process(None)) == expected
    assert int(_stack_limit_in_fresh_process("3G")) == 3 << 30
    assert int(_stack_limit_in_fresh_process("1536M")) == 1536 << 20


def test_a_bad_stack_limit_is_one_setup_line():
    out = _stack_limit_in_fresh_process("lots")
    assert out.startswith("SETUP LEAD1_STACK_LIMIT") and "'lots'" in out
