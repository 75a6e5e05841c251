"""Episodes you can watch: GIFs of chosen epochs (read back: frames = steps + 1, size),
LEAD1's plan and mispredicted cells drawn, and `lead1 show --gif` of a BFS-optimal path."""
from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from lead1.cli import main
from lead1.envs.grid_env import GridEnv
from lead1.envs.record import optimal_path_frames, parse_epochs, with_strips
from lead1.envs.render import PLAN, WRONG
from lead1.envs.tasks import load_task


def _frames(path):
    im = Image.open(path)
    out = []
    for k in range(im.n_frames):
        im.seek(k)
        out.append(np.asarray(im.convert("RGB")))
    return out


def _has(img, colour):
    return bool(np.all(img == np.array(colour, dtype=np.uint8), axis=-1).any())


def test_run_records_the_chosen_epochs(prolog, tmp_path):
    rec, out = tmp_path / "rec", tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "2", "--epochs", "6", "--out", str(out),
                                    "--record", str(rec), "--record-epochs", "0,3,last"])
    assert res.exit_code == 0, res.output
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    files = sorted(rec.iterdir())
    assert [f.name for f in files] == [f"task02-lead1-trial0-epoch{e:03d}.gif"
                                       for e in (0, 3, 5)]
    env = GridEnv(load_task(2), render_mode="rgb_array")
    env.reset(seed=0)
    (first,) = with_strips([env.render()])
    for e, f in zip((0, 3, 5), files):
        frames = _frames(f)
        assert len(frames) == rows[e]["actions"] + 1
        assert frames[0].shape == first.shape
    # the first frame of epoch 0 is the env's own picture of the start (plus the strip)
    assert np.array_equal(_frames(files[0])[0][:-11], first[:-11])
    epoch0 = _frames(files[0])
    # the first epoch surprises LEAD1 (an empty model predicts nothing): cells framed red
    assert any(_has(f, WRONG) for f in epoch0[1:])
    # by epoch 5, LEAD1 follows a plan: its cells are dotted in the frames
    assert any(_has(f, PLAN) for f in _frames(files[2])[:-1])


def test_show_gif_is_the_optimal_path(tmp_path):
    gif = tmp_path / "t10.gif"
    res = CliRunner().invoke(main, ["show", "10", "--seed", "4", "--gif", str(gif)])
    assert res.exit_code == 0, res.output
    env = GridEnv(load_task(10), seed=4)
    _, info = env.reset()
    frames = _frames(gif)
    assert len(frames) == info["optimal"] + 1
    assert f"wrote {gif} ({info['optimal'] + 1} frames" in res.output
    assert frames[0].shape == with_strips(optimal_path_frames(env))[0].shape


@pytest.mark.parametrize("spec, n, want", [("0,10,last", 20, {0, 10, 19}), ("last", 5, {4}),
                                           ("2, 2", 3, {2})])
def test_parse_epochs(spec, n, want):
    assert parse_epochs(spec, n) == want


@pytest.mark.parametrize("spec, message", [
    ("0,x", "--record-epochs '0,x': expected epoch numbers"),
    ("7", "--record-epochs '7': epoch 7 is not in 0..5"),
])
def test_bad_record_epochs_is_one_line(spec, message, tmp_path):
    res = CliRunner().invoke(main, ["run", "2", "--agent", "adp", "--epochs", "6",
                                    "--record", str(tmp_path / "r"), "--record-epochs", spec])
    assert res.exit_code == 1
    assert res.output == f"lead1: error: {message}" + res.output.split(message, 1)[1]
    assert res.output.count("\n") == 1 and not (tmp_path / "r").exists()
