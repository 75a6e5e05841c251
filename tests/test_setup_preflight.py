"""scripts/setup names a missing Python.h in one line, before it builds or installs anything.

The Python without headers is this interpreter seen through a ``sitecustomize`` that moves its
include directory somewhere empty and its base executable out of any Debian package, so
set-up can neither find the headers nor name a package to install: no network, no apt.
"""
from __future__ import annotations

import os
import subprocess
import sys

from conftest import ROOT

SITECUSTOMIZE = '''
import sys, sysconfig
_get_paths = sysconfig.get_paths
def get_paths(*args, **kwargs):
    paths = dict(_get_paths(*args, **kwargs))
    paths["include"] = paths["platinclude"] = "/nonexistent/include/python3"
    return paths
sysconfig.get_paths = get_paths
sys._base_executable = "/nonexistent/bin/python3"
'''


def test_setup_stops_with_one_line_naming_the_missing_python_h(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SITECUSTOMIZE)
    python = tmp_path / "python3"
    python.write_text(f'#!/bin/sh\nPYTHONPATH={site} exec {sys.executable} "$@"\n')
    python.chmod(0o755)
    venv = tmp_path / "venv"
    env = dict(os.environ, PYTHON=str(python), LEAD1_VENV=str(venv),
               LEAD1_CACHE=str(tmp_path / "cache"))
    proc = subprocess.run(["bash", str(ROOT / "scripts" / "setup"), "--no-demo"], env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "FAILED" in lines[0]
    assert "/nonexistent/include/python3/Python.h" in lines[0]
    assert "what to do: " in lines[0] and "python3-dev" in lines[0]
    assert not venv.exists()  # stopped before building anything
