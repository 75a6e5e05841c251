"""Shared fixtures. Prolog-backed tests get the bridge through the ``prolog`` fixture."""
from __future__ import annotations

import shutil
import sys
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


@pytest.fixture(scope="session")
def prolog():
    """The initialised bridge module :mod:`lead1.prolog`."""
    import lead1.prolog as bridge

    bridge.janus()
    return bridge


@pytest.fixture
def root() -> Path:
    return ROOT
