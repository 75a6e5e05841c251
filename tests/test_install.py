"""A non-editable install carries the Prolog sources and the task files (package data)."""
from __future__ import annotations

import os
import subprocess
import sys

from conftest import ROOT


def test_wheel_install_runs_lead1_without_the_checkout(tmp_path):
    wheels, target = tmp_path / "wheels", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True, timeout=300)
    (wheel,) = wheels.glob("lead1-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(target), str(wheel)], check=True, capture_output=True, timeout=300)
    code = ("import lead1.model.bridge, lead1.envs.tasks, sys\n"
            "print(lead1.model.bridge.prolog_dir())\nprint(lead1.envs.tasks.tasks_dir())\n"
            "from lead1.cli import main\n"
            "main(['run', '1', '--agent', 'lead1', '--epochs', '5', '--seed', '1'])\n")
    env = dict(os.environ, PYTHONPATH=str(target))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    prolog_dir, tasks_dir = proc.stdout.splitlines()[:2]
    assert prolog_dir == str(target / "lead1" / "prolog_src")
    assert tasks_dir == str(target / "lead1" / "tasks_data")
    assert "task01" in proc.stdout
