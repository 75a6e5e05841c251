"""Shared fixtures. Prolog-backed tests get the bridge through the ``prolog`` fixture."""
from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def swipl_exe() -> str:
    """The swipl janus was built against: the venv's link first (see scripts/setup)."""
    venv = Path(sys.prefix) / "bin" / "swipl"
    if venv.exists():
        return str(venv)
    exe = shutil.which("swipl")
    if exe is None:
        pytest.fail("no swipl found: run `bash scripts/setup` first")
    return exe


def plain_next(model_file: Path, queries) -> list[list[str | None]]:
    """next/4 of ``model_file`` answered in a plain swipl (nothing of the project loaded),
    for every cell of the percept, grid and attributes: one list per (percept, action),
    None where the model has no prediction."""
    prog = (":- initialization(main, main).\nmain :- consult(%r),\n"
            "    shape(H, W), attributes(As), length(As, K), N is H*W + K,\n"
            "    forall(q(P, A), (numlist(1, N, Cs),\n"
            "        maplist([C, L]>>(next(C, A, P, L0) -> L = L0 ; L = null), Cs, Ls),\n"
            "        atomic_list_concat(Ls, ' ', S), writeln(S))).\n") % str(model_file)
    for p, a in queries:
        prog += "q([%s], %s).\n" % (", ".join(p), a)
    with tempfile.TemporaryDirectory() as d:
        script = Path(d) / "query.pl"
        script.write_text(prog)
        proc = subprocess.run([swipl_exe(), str(script)], capture_output=True, text=True,
                              timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr, proc.stderr
    return [[None if x == "null" else x for x in line.split()] for line in proc.stdout.splitlines()]


@pytest.fixture(scope="session")
def prolog():
    """The initialised bridge module :mod:`lead1.model.bridge`."""
    import lead1.model.bridge as bridge

    bridge.janus()
    return bridge


@pytest.fixture
def root() -> Path:
    return ROOT
