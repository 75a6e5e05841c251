"""Episodes you can watch: animated GIFs of chosen epochs, and of a BFS-optimal path.

``EpisodeRecorder`` is a Gymnasium wrapper: around a :class:`lead1.envs.grid_env.GridEnv` it keeps
one frame at the epoch's reset and one after every step (a GIF of ``steps + 1`` frames),
each the world beside the agent's view (:func:`lead1.envs.render.frame`). Given the agent, it
draws what the agent has in mind: LEAD1's current plan (the cells its queued actions
lead through, dotted white) and the view cells its model mispredicted (or could not
predict) at that step (framed in red). Below every frame a strip shows the step number
and a progress bar; it also keeps every frame distinct, since a GIF writer merges
identical frames (a bump into a wall would otherwise lose a frame).

GIFs are written with Pillow, once an epoch ends (a run cut short leaves only whole
files behind).
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable, Sequence

import gymnasium as gym
import numpy as np

from lead1.errors import InputError, OutputError
from lead1.outputs import inside
from lead1.envs.render import BACKGROUND, GAP, frame

#: Milliseconds a frame is shown.
FRAME_MS = 250

# A 3x5 pixel font for the step number: each digit five rows of three bits.
_DIGITS = ("111101101101111", "010110010010111", "111001111100111", "111001111001111",
           "101101111001001", "111100111001111", "111100111101111", "111001001001001",
           "111101111101111", "111101111001111")
_STRIP = 11   # pixels of the strip below a frame


def _strip(width: int, step: int, total: int) -> np.ndarray:
    """The strip below a frame: ``step`` in digits, then a bar of ``step / total``."""
    img = np.empty((_STRIP, width, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    x = GAP
    for ch in str(step):
        bits = np.array([int(b) for b in _DIGITS[int(ch)]], dtype=bool).reshape(5, 3)
        glyph = img[3:8, x:x + 3]
        glyph[bits] = (40, 40, 40)
        x += 4
    left = GAP + 4 * 4 + 4
    right = width - GAP
    if right > left and total > 0:
        img[4:7, left:right] = (210, 210, 210)
        img[4:7, left:left + round((right - left) * step / total)] = (60, 60, 60)
    return img


def with_strips(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Every frame with its strip (step k of len(frames) - 1)."""
    total = len(frames) - 1
    return [np.vstack([f, _strip(f.shape[1], k, total)]) for k, f in enumerate(frames)]


def write_gif(path, frames: Sequence[np.ndarray], ms: int = FRAME_MS) -> Path:
    """Write ``frames`` (RGB arrays, one size) as an animated GIF that loops."""
    from PIL import Image

    from lead1.outputs import write_whole

    path = Path(path)
    images = [Image.fromarray(f) for f in with_strips(frames)]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{path}: cannot write GIF: {e.strerror or e}") from None
    with write_whole(path, "GIF", binary=True) as fh:   # whole or not at all
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:],
                       duration=ms, loop=0, optimize=False)
    return path


def parse_epochs(spec: str, n_epochs: int) -> set[int]:
    """``"0,10,last"`` -> {0, 10, n_epochs - 1}; one InputError on anything else."""
    out = set()
    for part in spec.split(","):
        part = part.strip()
        if part == "last":
            out.add(n_epochs - 1)
            continue
        try:
            e = int(part)
        except ValueError:
            raise InputError(f"--record-epochs {spec!r}: expected epoch numbers (from 0) "
                             f"or 'last', separated by commas") from None
        if not 0 <= e < n_epochs:
            raise InputError(f"--record-epochs {spec!r}: epoch {e} is not in 0..{n_epochs - 1}")
        out.add(e)
    return out


def _path_cells(world, position, actions: Iterable[str]) -> list:
    cells, pos = [], position
    for a in actions:
        pos = world.step(pos, a)
        cells.append(pos)
    return cells


class EpisodeRecorder(gym.Wrapper):
    """Record the epochs numbered in ``epochs`` (0-based, counted by resets) as GIFs
    ``directory/<name>-epoch<NNN>.gif``. ``agent``: the agent acting, whose ``queue``
    (plan left) and ``anticipated`` (predicted next percept) are drawn if it has them.
    ``written`` lists the files so far."""

    def __init__(self, env, directory, epochs: set[int], name: str, agent=None):
        super().__init__(env)
        self.directory = Path(directory)
        self.epochs = set(epochs)
        self.name = name
        self.agent = agent
        self.epoch = -1
        self.frames: list[np.ndarray] | None = None
        self.written: list[Path] = []
        # another env (MiniGrid): its own rgb_array drawing, without plan or mispredictions
        self._grid = hasattr(env.unwrapped, "world")

    def _frame(self, wrong=(), plan=()):
        u = self.env.unwrapped
        if not self._grid:
            return np.asarray(self.env.render(), dtype=np.uint8)
        return frame(u.world, u.position, u.goal, u.goal_states, plan, wrong)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.epoch += 1
        self.frames = [self._frame()] if self.epoch in self.epochs else None
        return obs, info

    def step(self, action):
        predicted = getattr(self.agent, "anticipated", None)
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.frames is not None and not self._grid:
            self.frames.append(self._frame())
        elif self.frames is not None:
            u = self.env.unwrapped
            actual = u.percept()
            wrong = ([k for k, (p, a) in enumerate(zip(predicted, actual)) if p != a]
                     if predicted is not None else [])
            plan = _path_cells(u.world, u.position, getattr(self.agent, "queue", ()) or ())
            self.frames.append(self._frame(wrong, plan))
        if self.frames is not None and (terminated or truncated):
            path = inside(self.directory, f"{self.name}-epoch{self.epoch:03d}.gif")
            self.written.append(write_gif(path, self.frames))
            self.frames = None
        return obs, reward, terminated, truncated, info


def optimal_path_frames(env) -> list[np.ndarray]:
    """Frames of a BFS-optimal path through ``env``'s current epoch (a reset GridEnv),
    the path still ahead drawn as the plan: ``len(path) + 1`` frames."""
    u = env.unwrapped
    path = u.world.shortest_path(u.position, u.goal_states)
    frames = [frame(u.world, u.position, u.goal, u.goal_states,
                    _path_cells(u.world, u.position, path))]
    for k, a in enumerate(path):
        env.step(u.action_names.index(a))
        frames.append(frame(u.world, u.position, u.goal, u.goal_states,
                            _path_cells(u.world, u.position, path[k + 1:])))
    return frames


class Recording:
    """What ``lead1 run --record DIR --record-epochs ...`` asks for: GIFs of the epochs
    ``epochs`` of every trial into ``directory``; ``written`` lists the files so far."""

    def __init__(self, directory, epochs: set[int]):
        self.directory = Path(directory)
        self.epochs = set(epochs)
        self.written: list[Path] = []

    def planned(self, task, agent_name: str, trials: int) -> list[Path]:
        """Every GIF the trials ``0..trials-1`` will write (the names
        :class:`EpisodeRecorder` gives), known before they run."""
        return [inside(self.directory, f"{_name(task, agent_name, k)}-epoch{e:03d}.gif")
                for k in range(trials) for e in sorted(self.epochs)]

    def env(self, task, env_id: str | None, agent_name: str, trial: int, agent):
        """One trial's env, drawn in rgb_array and wrapped to record."""
        from lead1.envs.grid_env import GridEnv
        from lead1.envs.registration import make

        env = (GridEnv(task, render_mode="rgb_array") if env_id is None
               else make(env_id, render_mode="rgb_array"))
        from lead1.envs.minigrid import MiniGridAdapter

        if not isinstance(env.unwrapped, GridEnv) and not MiniGridAdapter().matches(env):
            raise InputError(f"--record: only for the project's grid envs and MiniGrid's, "
                             f"not {env_id}")
        return _Collected(env, self, _name(task, agent_name, trial), agent)


def _name(task, agent_name: str, trial: int) -> str:
    """What a trial's GIFs are named after: ``task01-lead1-trial0``."""
    return f"{task.name}-{agent_name}-trial{trial}"


class _Collected(EpisodeRecorder):
    """An EpisodeRecorder that also lists its files in its Recording."""

    def __init__(self, env, recording: Recording, name: str, agent):
        super().__init__(env, recording.directory, recording.epochs, name, agent)
        self.written = recording.written
