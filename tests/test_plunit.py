"""Run every plunit unit in ``prolog/`` as one pytest case, in a plain ``swipl`` process.

A failing plunit test fails its pytest case; a unit whose file does not load fails too.
Plain swipl (not janus) also proves the modules load with nothing but SWI-Prolog.
"""
from __future__ import annotations

import re
import subprocess

import pytest

from conftest import ROOT, swipl_exe

PROLOG = ROOT / "prolog"
_UNIT = re.compile(r"^:-\s*begin_tests\(\s*([a-z][A-Za-z0-9_]*)", re.M)


def _units():
    for plt in sorted(PROLOG.rglob("*.plt")):
        for unit in _UNIT.findall(plt.read_text(encoding="utf-8")):
            yield pytest.param(plt, unit, id=f"{plt.stem}:{unit}")


GOAL = """
    catch(load_files(File, [if(not_loaded)]), E, (print_message(error, E), halt(3))),
    ( run_tests(Unit, [summary(S)]) -> true ; S = none ),
    format("~nSUMMARY ~q~n", [S]),
    ( S = plunit{failed:0, blocked:_, fixme:_, passed:P, timeout:0, total:_}, P > 0
    -> halt(0) ; halt(1) )
"""


@pytest.mark.parametrize("plt,unit", list(_units()))
def test_plunit_unit(plt, unit):
    goal = GOAL.replace("File", repr(str(plt))).replace("Unit", unit)
    proc = subprocess.run([swipl_exe(), "-q", "-g", goal, "-t", "halt(2)"],
                          capture_output=True, text=True, timeout=600, cwd=PROLOG)
    assert proc.returncode == 0, f"plunit unit {unit} in {plt.name}:\n{proc.stdout}\n{proc.stderr}"


def test_there_are_plunit_units():
    assert list(_units()), "no plunit units found under prolog/"
