"""The janus bridge: one importer, constant queries, errors as exceptions, a clear set-up error."""
from __future__ import annotations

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
    code = ("import lead1.prolog as p\n"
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
    assert [str(p) for p in importers] == ["lead1/prolog.py"]


def test_no_fstring_queries():
    pattern = re.compile(r"query(_once|_bool)?\(\s*f[\"']")
    offenders = [str(p) for p in (ROOT / "lead1").rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def test_help_does_not_start_prolog():
    code = ("import sys\nfrom lead1.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print('HEAVY', sorted(m for m in ('janus_swi', 'matplotlib') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "Usage" in proc.stdout
    assert proc.stdout.strip().splitlines()[-1] == "HEAVY []"
