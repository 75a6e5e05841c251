"""Registration on use: ``import lead1`` leaves Gymnasium unimported (so ``lead1 --help``
starts fast), and the ids are there whichever of the two is imported first."""
from __future__ import annotations

import subprocess
import sys

import pytest

ORDERS = {
    "lead1 first": "import lead1\nimport gymnasium as gym\n",
    "gymnasium first": "import gymnasium as gym\nimport lead1\n",
    "minigrid first": "import minigrid\nimport gymnasium as gym\nimport lead1\n",
    # a library probing for an optional package finds the spec first, imports it later
    "probed first": "import lead1, importlib.util\n"
                    "assert importlib.util.find_spec('gymnasium') is not None\n"
                    "import gymnasium as gym\n",
}


def _python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_import_lead1_does_not_import_gymnasium():
    out = _python("import sys, lead1, lead1.cli\n"
                  "print(sorted(m for m in sys.modules if m.split('.')[0] in "
                  "('gymnasium', 'numpy', 'janus_swi')))")
    assert out.strip() == "[]"


@pytest.mark.parametrize("order", ORDERS)
def test_ids_registered_in_either_order(order):
    out = _python(ORDERS[order] + "from lead1.envs.tasks import load_task\n"
                  "env = gym.make('lead1/Task01-v0')\n"
                  "print(env.spec.max_episode_steps == load_task(1).step_cap, "
                  "'lead1/Grid-v0' in gym.registry)")
    assert out.split() == ["True", "True"]
