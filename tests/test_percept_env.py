"""PerceptEnv's direct path (a bare GridEnv stepped in percepts and names, no observation
arrays) against the generic one (the same env under Gymnasium's wrappers, observations
decoded by the adapter): the same epochs, step for step."""
from __future__ import annotations

import numpy as np
import pytest

from lead1.envs.adapter import PerceptEnv
from lead1.envs.grid_env import GridEnv
from lead1.envs.registration import make, task_id


@pytest.mark.parametrize("n", [1, 5, 8, 9, 10])
def test_direct_path_equals_the_wrapped_env(n):
    direct = PerceptEnv(GridEnv(n))
    wrapped = PerceptEnv(make(task_id(n)))
    assert direct._direct is not None and wrapped._direct is None
    actions = direct.vocabulary.actions
    rng = np.random.default_rng(n)
    for e in range(5):
        seed = 7 if e == 0 else None
        p1, start1, _ = direct.reset(seed=seed)
        p2, start2, _ = wrapped.reset(seed=seed)
        assert (p1, start1) == (p2, start2)
        done = False
        while not done:
            a = actions[int(rng.integers(len(actions)))]
            s1, s2 = direct.step(a), wrapped.step(a)
            assert s1[:4] == s2[:4] and s1[4]["reached"] == s2[4]["reached"]
            assert s1[4]["position"] == s2[4]["position"]
            done = s1[2] or s1[3]
