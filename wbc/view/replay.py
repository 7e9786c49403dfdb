"""Self-contained HTML replays of a run, built from its log alone.

One meshcat animation clip per moving node (position, quaternion and scale tracks; boolean ``visible``
tracks for the time display's digits), embedded with meshcat's viewer script into a single HTML page
(meshcat's static-HTML export, produced without a server: ``wbc.view.offline``) that plays in any browser,
offline, in real time.
"""

from __future__ import annotations

import html
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from meshcat.animation import Animation, AnimationClip, AnimationTrack

from wbc.view.offline import offline_visualizer
from wbc.view.scene import Scene, SceneSource
from wbc.view.state import State
from wbc.view.transforms import decompose

LAYOUT_CONFIGURATIONS = 60  # about this many of the run's configurations place the camera


class LogSlice:
    """Ticks ``start`` to ``n`` − 1 of a run log (what a replay reads of it; default: the first ``n``)."""

    def __init__(self, log: Any, n: int, start: int = 0):
        cut = slice(start, n)
        self.t, self.q = log.t[cut], log.q[cut]
        self.measured = {k: a[cut] for k, a in log.measured.items()}
        self.commanded = {k: a[cut] for k, a in log.commanded.items()}
        self.references = {k: a[cut] for k, a in log.references.items()}


def add_track(anim: Animation, vis: Any, path: str, prop: str, jstype: str, values: list, fps: float,
              discrete: bool) -> None:
    """Add to ``anim`` the track of property ``prop`` (three.js type ``jstype``) of node ``path``, one value
    per frame at ``fps``, with keys only where the value changes (and, for interpolated tracks, on the frame
    before, so that the value holds in between)."""
    n = len(values)
    keep = {0, n - 1}
    for i in range(1, n):
        if values[i] != values[i - 1]:
            keep.update((i,) if discrete else (i - 1, i))
    keep = sorted(keep)
    key = vis[path].path
    clip = anim.clips.get(key)
    if clip is None:
        clip = anim.clips[key] = AnimationClip(fps=fps)
    clip.tracks[prop] = AnimationTrack(prop, jstype, frames=[int(i) for i in keep], values=[values[i] for i in keep])


def write_replay(source: SceneSource, log: Any, path: str | os.PathLike, fps: float, loop: bool = True,
                 title: str | None = None) -> Path:
    """Write the run in ``log`` (``log.t`` (s), ``log.q``, ``log.measured``, ``log.commanded``,
    ``log.references``) as one HTML page drawn as ``source`` draws it, ``fps`` frames per second of simulated
    time, playing as it opens (looping if ``loop``), titled ``title`` (default: controller, robot and
    duration); return its path."""
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"replay fps must be > 0, got {fps}")
    robot = source.robot
    n = len(log.t)
    if n == 0:
        raise ValueError("cannot record an empty run log")
    if log.q.shape[1] != robot.mj_model.nq:
        raise ValueError(f"log has {log.q.shape[1]} joint positions, robot {robot.name!r} has {robot.mj_model.nq}")
    vis = offline_visualizer()
    step = max(1, n // LAYOUT_CONFIGURATIONS)
    scene = Scene(source, vis, "replay", list(log.q[::step]) + [log.q[-1]],
                  contact_names=list(dict.fromkeys(list(log.measured) + list(log.commanded))))
    t0, t1 = float(log.t[0]), float(log.t[-1])
    n_frames = int(math.floor((t1 - t0) * fps + 1e-9)) + 1
    ticks = [int(np.clip(np.searchsorted(log.t, t0 + i / fps + 1e-9, side="right") - 1, 0, n - 1))
             for i in range(n_frames)]
    if ticks[-1] != n - 1:
        ticks.append(n - 1)
    frames = [scene.frame(State.from_log(log, k)) for k in ticks]
    anim = Animation(default_framerate=fps)
    for p in frames[0][0]:
        parts = [decompose(f[0][p]) for f in frames]
        for idx, (prop, jstype) in enumerate((("position", "vector3"), ("quaternion", "quaternion"),
                                              ("scale", "vector3"))):
            add_track(anim, vis, p, prop, jstype, [v[idx] for v in parts], fps, discrete=False)
    for p in frames[0][1]:
        add_track(anim, vis, p, "visible", "boolean", [bool(f[1][p]) for f in frames], fps, discrete=True)
    vis.set_animation(anim, play=True, repetitions=float("inf") if loop else 1)
    page = vis.static_html()
    dt = float(log.t[1] - log.t[0]) if n > 1 else 0.0
    name = title or f"wbc: {source.controller_name or 'run'} on {robot.name}, {t1 - t0 + dt:.2f} s"
    page = page.replace("<title>MeshCat</title>", f"<title>{html.escape(name)}</title>", 1)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path
