"""The threaded live view of a closed-loop run, and the entry points for replays (see ``wbc.view``)."""

from __future__ import annotations

import math
import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Iterable, Mapping

import meshcat
import numpy as np

from robots.robot import Robot
from wbc.view.chromium import screenshot
from wbc.view.geometry import robot_geometry
from wbc.view.replay import LogSlice, write_replay
from wbc.view.scene import Scene
from wbc.view.server import LOOPBACK, ServerWindow, is_loopback, network_url
from wbc.view.state import ContactInfo, State
from wbc.view.style import DEFAULT_FORCE_SCALE, DEFAULT_FPS


class Viewer:
    """Meshcat view of one robot and controller; see the ``wbc.view`` docstring.

    Args:
        robot: the ``robots.Robot`` (its pinocchio and MuJoCo models, surfaces and contact geoms).
        controller: a controller (its ``name`` and ``contacts`` are used) or just the name to display.
        contacts: contact objects with ``name``, ``frame``, ``basis`` (3 x dim, WORLD columns) and ``mu``,
            e.g. ``controller.contacts`` (the default when ``controller`` is a controller object).
        contact_bases: per contact name, the basis (3 x dim array, or a callable of t) that rotates the
            commanded force into WORLD; overrides the contacts' own.  A commanded force without a basis
            is not drawn.
        targets: per name, a motion target: a callable of t returning a point (3,), a frame (``pin.SE3``,
            4 x 4, or (position, 3 x 3 rotation)) or a motion reference's (position, velocity,
            acceleration); or a string naming a ``log.references`` entry whose first three values are a
            point.  Callables must be pure functions of t (they are called at display times only).
        friction_cones: draw the Coulomb cone ‖f_t‖ ≤ μ f_n of every contact on a surface with friction (μ of
            the contact, of its sliding friction, or of its surface).
        fps: live updates per second of wall time at most, and the replay frame rate.
        force_scale: arrow length per newton (m/N).
        q0: configuration shown before the first tick and used to place the camera (default robot.q0).
        camera: optional dict with ``target`` and/or ``position`` (WORLD, m) to override the automatic view.
        meshes: "visual" or "collision" meshes of a URDF robot (collision meshes make much smaller replays).
        live: start a local meshcat server and print its URL; False: replays only (no server, no port).
        open_browser: also open the URL in the default browser (never needed on headless machines).
        host: the address the live page is served on: 127.0.0.1 (this machine only, the default); "0.0.0.0"
            (every IPv4 interface), "::" (every IPv6 interface) or one interface's address to let other
            machines watch (the page has no authentication).  meshcat's command port stays on 127.0.0.1.
    """

    def __init__(self, robot: Robot, controller: Any = "", *, contacts: Iterable | None = None,
                 contact_bases: Mapping[str, Any] | None = None, targets: Mapping[str, Any] | None = None,
                 friction_cones: bool = False, fps: float = DEFAULT_FPS, force_scale: float = DEFAULT_FORCE_SCALE,
                 q0: Any = None, camera: Mapping[str, Any] | None = None, meshes: str = "visual", live: bool = True,
                 open_browser: bool = False, host: str = LOOPBACK):
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"viewer fps must be > 0, got {fps}")
        if not (np.isfinite(force_scale) and force_scale > 0):
            raise ValueError(f"viewer force_scale must be > 0 (m/N), got {force_scale}")
        if meshes not in ("visual", "collision"):
            raise ValueError(f"viewer meshes must be 'visual' or 'collision', got {meshes!r}")
        self.robot = robot
        if isinstance(controller, str):
            self.controller_name = controller
        else:
            self.controller_name = str(getattr(controller, "name", type(controller).__name__))
            if contacts is None:
                contacts = getattr(controller, "contacts", None)
        self.fps = float(fps)
        self.force_scale = float(force_scale)
        self.friction_cones = bool(friction_cones)
        self.meshes = meshes
        self.camera = dict(camera or {})
        self.q0 = np.array(robot.q0 if q0 is None else q0, dtype=float)
        if self.q0.shape != (robot.mj_model.nq,):
            raise ValueError(f"viewer q0 must have {robot.mj_model.nq} entries, got shape {self.q0.shape}")
        self._lock = threading.Lock()  # contacts are added from the live thread too
        self._contacts: dict[str, ContactInfo] = {}
        for c in contacts or ():
            basis = getattr(c, "basis", None)
            mu = float(getattr(c, "mu", 0.0)) if getattr(c, "has_friction", True) else 0.0
            if mu <= 0:  # a sliding (kinetic friction) or frictionless contact: the surface's Coulomb cone
                surface = getattr(c, "surface", None)
                mu = float(getattr(c, "sliding_mu", 0.0) or (surface.mu if surface is not None else 0.0))
            self._contacts[c.name] = ContactInfo(c.name, getattr(c, "frame", robot.tool_frame),
                                                 None if basis is None else np.array(basis, dtype=float), mu)
        for name, B in (contact_bases or {}).items():
            self.contact(name).basis = B if callable(B) else np.array(B, dtype=float).reshape(3, -1)
        self.targets = dict(targets or {})
        for name, spec in self.targets.items():
            if not (callable(spec) or isinstance(spec, str)):
                raise ValueError(f"viewer target {name!r} must be a callable of t or a log.references name")
        for info in self._contacts.values():
            if not robot.model.existFrame(info.frame):
                raise ValueError(f"viewer contact {info.name!r}: robot {robot.name!r} has no frame {info.frame!r}")
        self.geometry = robot_geometry(robot, meshes)

        # live machinery: on_tick hands states to a worker thread, which poses the scene and talks to meshcat
        self._scene: Scene | None = None
        self._cv = threading.Condition()
        self._pending: State | None = None
        self._published = 0
        self._done = 0
        self._stop = False
        self._error: BaseException | None = None
        self._last_publish = -math.inf
        self._latest: tuple[int, Any] | None = None
        self._latest_published_k: int | None = None
        self._thread: threading.Thread | None = None
        self._vis: meshcat.Visualizer | None = None
        if live:
            self._vis = meshcat.Visualizer(window=ServerWindow(host))
            try:
                print(f"wbc view of {self.controller_name or 'a run'} on {robot.name}: {self.url}"
                      + self._network_note(host), flush=True)
                self._scene = Scene(self, self._vis, "live", [self.q0])
                self._scene.send_state(State.at_rest(self.q0))
            except BaseException:
                self.close()
                raise
            self._thread = threading.Thread(target=self._worker, name="wbc-view", daemon=True)
            self._thread.start()
            if open_browser:
                self._vis.open()

    def _network_note(self, host: str) -> str:
        if is_loopback(host):
            return ""
        return f"  (served on {host}: other machines open {network_url(host, self._vis.window.web_port)})"

    # ------------------------------------------------------------------ public API

    @property
    def url(self) -> str | None:
        """The live view's address for a browser on this machine (None without a live server)."""
        return None if self._vis is None else self._vis.url()

    def on_tick(self, k: int, sim: Any, log: Any) -> None:
        """``run(..., on_tick=viewer.on_tick)``: show tick ``k`` of ``log`` if 1/fps of wall time has passed
        since the last shown tick (and always the run's last tick).  Reads the log only (``sim`` is not
        touched) and never blocks: a background thread poses the scene and sends it to meshcat."""
        if self._scene is None or self._error is not None:
            return
        self._latest = (k, log)
        now = time.perf_counter()
        if now - self._last_publish >= 1.0 / self.fps or k == len(log.t) - 1:
            self._last_publish = now
            self._publish(State.from_log(log, k))

    def flush(self, timeout: float = 10.0) -> None:
        """Send the latest tick seen by ``on_tick`` (even one the decimation skipped) and wait (at most
        ``timeout`` s) until the meshcat server has it; raises RuntimeError if the live view failed."""
        if self._scene is None:
            return
        if self._latest is not None and self._latest[0] != self._latest_published_k:
            self._publish(State.from_log(self._latest[1], self._latest[0]))
        with self._cv:
            self._cv.wait_for(lambda: self._done >= self._published or self._error is not None, timeout)
        if self._error is not None:
            raise RuntimeError(f"the live view failed: {self._error!r}") from self._error

    def display(self, q: Any, t: float = 0.0) -> None:
        """Show configuration ``q`` (no forces) at time ``t`` (s) in the live view and wait until it is sent."""
        if self._scene is None:
            raise RuntimeError("this viewer has no live view (live=False)")
        self._latest = None
        self._publish(State.at_rest(q, t))
        self.flush()

    def record(self, log: Any, path: str | os.PathLike, fps: float | None = None, loop: bool = True,
               title: str | None = None) -> Path:
        """Write the run in ``log`` as one self-contained HTML file (a meshcat animation, ``fps`` frames per
        second of simulated time, default the viewer's) and return its path.  The page plays the run in
        real time as it opens (looping if ``loop``); meshcat's Controls > Animations pause and scrub it."""
        return write_replay(self, log, path, self.fps if fps is None else float(fps), loop=loop, title=title)

    def snapshot(self, log: Any, png: str | os.PathLike, t: float | None = None,
                 size: tuple[int, int] = (800, 600), tail: float | None = None) -> Path:
        """A PNG (``size`` pixels) of the run at time ``t`` (s, default: its end), rendered by headless
        Chromium from a replay of the log up to ``t`` (README pictures; needs ``chromium``); with ``tail``, a
        replay of the last ``tail`` seconds only (a robot with many meshes: a long replay makes software WebGL
        render every frame of it)."""
        n = len(log.t)
        k = n - 1 if t is None else int(np.clip(np.searchsorted(log.t, t, side="right") - 1, 0, n - 1))
        start = 0 if tail is None else int(np.searchsorted(log.t, log.t[k] - tail, side="left"))
        upto = LogSlice(log, k + 1, start)
        with tempfile.TemporaryDirectory(prefix="wbc-snapshot-") as tmp:
            page = self.record(upto, Path(tmp) / "snapshot.html", loop=False)
            budget = int(1000 * (float(upto.t[-1] - upto.t[0]) + 3.0))
            return screenshot(page, png, size=size, budget_ms=budget)

    def close(self) -> None:
        """Stop the background thread and the meshcat server this viewer started."""
        if self._thread is not None:
            with self._cv:
                self._stop = True
                self._cv.notify_all()
            self._thread.join(timeout=10)
            self._thread = None
        if self._vis is not None:
            self._vis.window.close()
            self._vis = None
            self._scene = None

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def contact(self, name: str) -> ContactInfo:
        """What the viewer knows of contact ``name`` (created with the robot's first contact frame)."""
        with self._lock:
            if name not in self._contacts:
                frame = self.robot.contact_frames[0] if self.robot.contact_frames else self.robot.tool_frame
                self._contacts[name] = ContactInfo(name, frame)
            return self._contacts[name]

    @property
    def contact_names(self) -> list[str]:
        """The contacts the viewer knows of, in the order it learnt them."""
        with self._lock:
            return list(self._contacts)

    # ------------------------------------------------------------------ live machinery

    @property
    def frames_published(self) -> int:
        """How many states were handed to the live view (by ``on_tick``, ``flush`` and ``display``)."""
        return self._published

    def _publish(self, state: State) -> None:
        with self._cv:
            self._pending = state
            self._published += 1
            self._cv.notify_all()
        self._latest_published_k = state.k

    def _worker(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._pending is not None or self._stop)
                if self._pending is None:
                    return
                state, seq = self._pending, self._published
                self._pending = None
            try:
                if self._error is None:
                    self._scene.send_state(state)
            except Exception as e:  # noqa: BLE001 - the control loop must not die with the view
                self._error = e
                print(f"wbc view: live updates stopped: {e!r}", file=sys.stderr, flush=True)
            with self._cv:
                self._done = max(self._done, seq)
                self._cv.notify_all()


def record(robot: Robot, log: Any, path: str | os.PathLike, controller: Any = "", **viewer_args: Any) -> Path:
    """Write a replay of ``log`` to ``path`` without starting a live view; ``viewer_args`` are ``Viewer``'s
    (``fps`` included) and ``Viewer.record``'s ``loop``."""
    fps = viewer_args.pop("fps", DEFAULT_FPS)
    loop = viewer_args.pop("loop", True)
    return Viewer(robot, controller, live=False, fps=fps, **viewer_args).record(log, path, loop=loop)
