"""Meshcat live view of a closed-loop run, and self-contained HTML replays.

    viewer = Viewer(robot, controller, targets={"tool": task.motion})   # starts meshcat, prints its URL
    log = wbc.run(controller, robot, 4.0, q0, on_tick=viewer.on_tick)   # live, decimated to ``fps``
    viewer.record(log, "run.html")                                      # one offline HTML file
    viewer.close()

What is drawn (WORLD frame, metres):
  - the robot, posed from the same models the controller and the simulation use: the URDF's visual
    meshes through pinocchio (``robot.model``) when the robot comes from a URDF (the Panda), and MuJoCo's
    primitive geoms (``robot.mj_model``: capsules, spheres, boxes, cylinders, meshes) otherwise, plus the
    contact geoms (the tool sphere) in every case;
  - the environment: every MuJoCo geom of the world body (the scene's walls, inclines and tables are
    translucent boxes) and a grid (a floor for 3-D robots, a grid behind the motion plane for planar arms);
  - per contact: the contact point (a sphere, shown while MuJoCo or the controller has a force there), the
    force MuJoCo measures on the robot (red arrow) and the force the controller asked for (green arrow,
    rotated from the contact basis into WORLD), both ``force_scale`` metres per newton, tail at the contact
    point; optionally the friction cone (apex at the contact point, around the outward normal);
  - the motion targets (magenta spheres; a triad when a target is a frame);
  - a heads-up display fixed to the camera: controller and robot name, the simulated time, a legend.

The live view never writes simulation state and never sleeps in the control loop: ``on_tick`` copies one
tick of the log at most ``fps`` times per second of wall time (the last tick of a run always) and a
background thread poses the scene and talks to meshcat.  A run's numbers are the same with and without it
(bit for bit whenever the run itself is reproducible: proxsuite's AVX2/AVX-512 builds round differently
with the heap addresses of their work arrays, see ``tests/test_view.py``).  The live view shows the run as
fast as it computes; a replay plays it in real time.

Replays are built from a ``RunLog`` alone (``log.q``, ``log.t``, ``log.measured``, ``log.commanded``,
``log.references``), as one meshcat animation clip per moving node, embedded with meshcat's viewer
script into a single HTML file (meshcat's static-HTML export, produced without a server) that plays in
any browser, offline.  The time display of a replay is animated too.
"""

from __future__ import annotations

import html as html_lib
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import mujoco
import numpy as np
import pinocchio as pin
import umsgpack

with warnings.catch_warnings():  # meshcat's server module imports pyzmq's deprecated eventloop shim
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    import meshcat.transformations as mtf
    from meshcat.animation import Animation, AnimationClip, AnimationTrack

from robots.robot import Robot

DEFAULT_FPS = 30.0  # live update rate and replay frame rate (frames per second)
DEFAULT_FORCE_SCALE = 0.02  # m of arrow per N
MEASURED_COLOR = 0xD62728  # MuJoCo's contact force
COMMANDED_COLOR = 0x2CA02C  # the controller's expected contact force
TARGET_COLOR = 0xC000C0
CONTACT_COLOR = 0xFFD000
CONE_COLOR = 0xFF9900
GRID_COLOR = 0xA8A8A8
TINY = 1e-6  # scale of a hidden node (meshcat 0.3 has no visibility transform; properties pile up)
HUD_PATH = "/Cameras/default/rotated/<object>/wbc_hud"  # children of the camera: fixed on screen
TIME_TEMPLATE = "t = ###.## s"  # '#' = a digit position of the time display
FONT = "monospace"


# --------------------------------------------------------------------------------------------------
# meshcat elements that meshcat 0.3.2's Python side lacks (its viewer script supports them)
# --------------------------------------------------------------------------------------------------

class _TextTexture(mg.Texture):
    """The viewer's ``_text`` texture: ``text`` drawn in black, centred on a 256 x 256 canvas."""

    def __init__(self, text: str, font_size: int = 48, font_face: str = FONT):
        super().__init__()
        self.text, self.font_size, self.font_face = text, int(font_size), font_face

    def lower(self, object_data):
        return {"uuid": self.uuid, "type": "_text", "text": self.text, "font_size": self.font_size,
                "font_face": self.font_face}


class _Plane(mg.Geometry):
    def __init__(self, width: float, height: float):
        super().__init__()
        self.width, self.height = float(width), float(height)

    def lower(self, object_data):
        return {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width, "height": self.height}


class _OnTopMesh(mg.Mesh):
    """A mesh drawn after the scene and through it (heads-up display, forces): its material should not
    test depth."""

    def __init__(self, geometry, material, render_order: int = 1000):
        super().__init__(geometry, material)
        self.render_order = int(render_order)

    def lower(self):
        data = super().lower()
        data["object"]["renderOrder"] = self.render_order
        return data


def _text_object(text: str, size: float, font_size: int = 48) -> mg.Mesh:
    material = mg.MeshBasicMaterial(map=_TextTexture(text, font_size), transparent=True, depthTest=False,
                                    depthWrite=False)
    return _OnTopMesh(_Plane(size, size), material)


def _hud_square(size: float, color: int) -> mg.Mesh:
    return _OnTopMesh(_Plane(size, size), mg.MeshBasicMaterial(color=color, depthTest=False, depthWrite=False))


# --------------------------------------------------------------------------------------------------
# a meshcat "window" without a server, for replays
# --------------------------------------------------------------------------------------------------

class _Reply:
    def __init__(self):
        self.data = b""

    def send(self, data: bytes) -> None:
        self.data = data


class _OfflineWindow:
    """Keeps the scene tree exactly as meshcat's server does (its own command handler, in process) and
    renders the server's static HTML, so that replays need no server, port or browser connection."""

    def __init__(self):
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.websocket_pool: set = set()
        self.zmq_socket = _Reply()

    def forward_to_websockets(self, frames) -> None:  # no browser attached
        pass

    def _handle(self, frames) -> bytes:
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        ZMQWebSocketBridge.handle_zmq(self, frames)
        return self.zmq_socket.data

    def send(self, command) -> None:
        data = command.lower()
        reply = self._handle([data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)])
        if reply != b"ok":
            raise RuntimeError(f"meshcat rejected {data['type']}: {reply!r}")

    def get_scene(self) -> str:
        return self._handle([b"get_scene"]).decode("utf-8")


# --------------------------------------------------------------------------------------------------
# small geometry helpers
# --------------------------------------------------------------------------------------------------

def _T(R=None, p=None, scale=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if scale is not None:
        T[:3, :3] = T[:3, :3] @ np.diag(np.broadcast_to(np.asarray(scale, dtype=float), (3,)))
    if p is not None:
        T[:3, 3] = p
    return T


def _hidden(p=None) -> np.ndarray:
    return _T(p=p, scale=TINY)


def _y_to(d: np.ndarray) -> np.ndarray:
    """A rotation whose y axis is the unit vector ``d`` (meshcat cylinders and cones lie along y)."""
    y = d / np.linalg.norm(d)
    ref = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, ref)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


_RX90 = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # maps y to z: meshcat cylinder -> MuJoCo's z axis


def _quat_mat(quat_wxyz) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat_wxyz, dtype=float))
    return R.reshape(3, 3)


def _color(rgba) -> tuple[int, float]:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b, float(rgba[3])


def _phong(rgba) -> mg.MeshPhongMaterial:
    color, alpha = _color(rgba)
    return mg.MeshPhongMaterial(color=color, opacity=alpha, transparent=alpha < 1.0)


def _decompose(T: np.ndarray) -> tuple[list, list, list]:
    """(position, quaternion x y z w, scale) of a rotation-times-diagonal-scale transform."""
    M = T[:3, :3]
    s = np.linalg.norm(M, axis=0)
    R = np.eye(4)
    R[:3, :3] = M / s
    w, x, y, z = mtf.quaternion_from_matrix(R)
    return [float(c) for c in T[:3, 3]], [float(x), float(y), float(z), float(w)], [float(c) for c in s]


def _grid_lines(origin, u, v, half_u: float, half_v: float, spacing: float) -> mg.LineSegments:
    origin, u, v = (np.asarray(a, dtype=float) for a in (origin, u, v))
    pts = []
    nu, nv = int(math.floor(half_u / spacing)), int(math.floor(half_v / spacing))
    for i in range(-nu, nu + 1):
        pts += [origin + i * spacing * u - half_v * v, origin + i * spacing * u + half_v * v]
    for j in range(-nv, nv + 1):
        pts += [origin + j * spacing * v - half_u * u, origin + j * spacing * v + half_u * u]
    position = np.array(pts, dtype=np.float32).T
    return mg.LineSegments(mg.PointsGeometry(position), mg.LineBasicMaterial(color=GRID_COLOR, opacity=0.8))


# --------------------------------------------------------------------------------------------------
# chromium helper (tests, README screenshots)
# --------------------------------------------------------------------------------------------------

def chromium() -> str | None:
    """The path of a Chromium-family browser, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(target: str | os.PathLike, png: str | os.PathLike, size: tuple[int, int] = (800, 600),
               budget_ms: int = 5000, timeout: float = 30.0, attempts: int = 2) -> Path:
    """Load ``target`` (a URL, or an HTML file path) in headless Chromium and save a PNG screenshot.

    ``budget_ms`` is the virtual time the page runs before the shot (meshcat loads and, for a replay,
    plays); keep it >= 1000 (Chromium can hang with tiny budgets).  A browser that hangs is killed after
    ``timeout`` seconds and started again, ``attempts`` times in all.  Raises RuntimeError if no browser is
    installed or no image was written.
    """
    exe = chromium()
    if exe is None:
        raise RuntimeError("no chromium browser found (Debian: apt-get install chromium)")
    url = str(target)
    if "://" not in url:
        url = Path(url).resolve().as_uri()
    png = Path(png).resolve()
    error = ""
    for _ in range(max(1, int(attempts))):
        if png.exists():
            png.unlink()
        profile = tempfile.mkdtemp(prefix="wbc-chromium-")
        # software WebGL (SwiftShader): no GPU or display needed; the opt-in flag is for our own pages only
        cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--hide-scrollbars", f"--user-data-dir={profile}", f"--virtual-time-budget={int(budget_ms)}",
               f"--screenshot={png}", f"--window-size={int(size[0])},{int(size[1])}", url]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        try:
            _, err = proc.communicate(timeout=timeout)
            error = f"exit {proc.returncode}: {err.decode(errors='replace')[-2000:]}"
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # the browser and its helper processes (its own session)
            proc.communicate()
            error = f"chromium hung for {timeout} s"
        finally:
            shutil.rmtree(profile, ignore_errors=True)
        if png.is_file() and png.stat().st_size > 0:
            return png
    raise RuntimeError(f"chromium wrote no screenshot of {url} ({error})")


# --------------------------------------------------------------------------------------------------
# the viewer
# --------------------------------------------------------------------------------------------------

@dataclass
class _ContactInfo:
    name: str
    frame: str
    basis: Any = None  # 3 x dim array, or a callable t -> 3 x dim, or None (commanded force not drawn)
    mu: float = 0.0

    def basis_at(self, t: float):
        B = self.basis(t) if callable(self.basis) else self.basis
        return None if B is None else np.asarray(B, dtype=float).reshape(3, -1)


@dataclass
class _State:
    """One tick, copied out of the log."""

    k: int
    t: float
    q: np.ndarray
    measured: dict[str, np.ndarray]
    commanded: dict[str, np.ndarray]
    references: dict[str, np.ndarray]

    @classmethod
    def from_log(cls, log, k: int) -> "_State":
        return cls(k=int(k), t=float(log.t[k]), q=np.array(log.q[k], dtype=float),
                   measured={n: np.array(a[k], dtype=float) for n, a in log.measured.items()},
                   commanded={n: np.array(a[k], dtype=float) for n, a in log.commanded.items()},
                   references={n: np.array(a[k], dtype=float) for n, a in log.references.items()})


class _LogSlice:
    """The first ``n`` ticks of a run log (what a replay reads of it)."""

    def __init__(self, log, n: int):
        self.controller = getattr(log, "controller", "")
        self.t, self.q = log.t[:n], log.q[:n]
        self.measured = {k: a[:n] for k, a in log.measured.items()}
        self.commanded = {k: a[:n] for k, a in log.commanded.items()}
        self.references = {k: a[:n] for k, a in log.references.items()}


class Viewer:
    """Meshcat view of one robot and controller; see the module docstring.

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
        live: start meshcat's local server and print its URL; False: replays only (no server, no port).
        open_browser: also open the URL in the default browser (never needed on headless machines).
    """

    def __init__(self, robot: Robot, controller: Any = "", *, contacts: Iterable | None = None,
                 contact_bases: Mapping[str, Any] | None = None, targets: Mapping[str, Any] | None = None,
                 friction_cones: bool = False, fps: float = DEFAULT_FPS, force_scale: float = DEFAULT_FORCE_SCALE,
                 q0=None, camera: Mapping[str, Any] | None = None, meshes: str = "visual", live: bool = True,
                 open_browser: bool = False):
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
        self._lock = threading.Lock()
        self._contacts: dict[str, _ContactInfo] = {}
        for c in contacts or ():
            basis = getattr(c, "basis", None)
            mu = float(getattr(c, "mu", 0.0)) if getattr(c, "has_friction", True) else 0.0
            if mu <= 0:  # a sliding (kinetic friction) or frictionless contact: the surface's Coulomb cone
                surface = getattr(c, "surface", None)
                mu = float(getattr(c, "sliding_mu", 0.0) or (surface.mu if surface is not None else 0.0))
            self._contacts[c.name] = _ContactInfo(c.name, getattr(c, "frame", robot.tool_frame),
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
        self.pin_geoms, self.mj_geoms, self.env_geoms = _robot_geometry(robot, meshes)

        # live machinery
        self._scene: _Scene | None = None
        self._cv = threading.Condition()
        self._pending: _State | None = None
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
            self._vis = meshcat.Visualizer()  # starts meshcat's local server (a subprocess), prints its URL
            try:
                print(f"wbc view of {self.controller_name or 'a run'} on {robot.name}: {self.url}", flush=True)
                self._scene = _Scene(self, self._vis, "live", [self.q0])
                self._scene.send_state(_State(-1, 0.0, self.q0, {}, {}, {}))
            except BaseException:
                self.close()
                raise
            self._thread = threading.Thread(target=self._worker, name="wbc-view", daemon=True)
            self._thread.start()
            if open_browser:
                self._vis.open()

    # ------------------------------------------------------------------ public API

    @property
    def url(self) -> str | None:
        """The live view's address (None without a live server)."""
        return None if self._vis is None else self._vis.url()

    def on_tick(self, k: int, sim, log) -> None:
        """``wbc.run(..., on_tick=viewer.on_tick)``: show tick ``k`` of ``log`` if 1/fps of wall time has
        passed since the last shown tick (and always the run's last tick).  Reads the log only (``sim`` is
        not touched) and never blocks: a background thread poses the scene and sends it to meshcat."""
        if self._scene is None or self._error is not None:
            return
        self._latest = (k, log)
        now = time.perf_counter()
        if now - self._last_publish >= 1.0 / self.fps or k == len(log.t) - 1:
            self._last_publish = now
            self._publish(_State.from_log(log, k))

    def flush(self, timeout: float = 10.0) -> None:
        """Send the latest tick seen by ``on_tick`` (even one the decimation skipped) and wait until the
        meshcat server has it; raises RuntimeError if the live view failed."""
        if self._scene is None:
            return
        if self._latest is not None and self._latest[0] != self._latest_published_k:
            self._publish(_State.from_log(self._latest[1], self._latest[0]))
        with self._cv:
            self._cv.wait_for(lambda: self._done >= self._published or self._error is not None, timeout)
        if self._error is not None:
            raise RuntimeError(f"the live view failed: {self._error!r}") from self._error

    def display(self, q, t: float = 0.0) -> None:
        """Show configuration ``q`` (no forces) at time ``t`` in the live view and wait until it is sent."""
        if self._scene is None:
            raise RuntimeError("this viewer has no live view (live=False)")
        self._latest = None
        self._publish(_State(-1, float(t), np.array(q, dtype=float), {}, {}, {}))
        self.flush()

    def record(self, log, path: str | os.PathLike, fps: float | None = None, loop: bool = True,
               title: str | None = None) -> Path:
        """Write the run in ``log`` as one self-contained HTML file (a meshcat animation, ``fps`` frames per
        second of simulated time, default the viewer's) and return its path.  The page plays the run in
        real time as it opens (looping if ``loop``); meshcat's Controls > Animations pause and scrub it."""
        fps = self.fps if fps is None else float(fps)
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"replay fps must be > 0, got {fps}")
        n = len(log.t)
        if n == 0:
            raise ValueError("cannot record an empty run log")
        if log.q.shape[1] != self.robot.mj_model.nq:
            raise ValueError(f"log has {log.q.shape[1]} joint positions, robot {self.robot.name!r} has {self.robot.mj_model.nq}")
        vis = meshcat.Visualizer(window=_OfflineWindow())
        step = max(1, n // 60)
        scene = _Scene(self, vis, "replay", list(log.q[::step]) + [log.q[-1]],
                       contact_names=list(dict.fromkeys(list(log.measured) + list(log.commanded))))
        t0, t1 = float(log.t[0]), float(log.t[-1])
        n_frames = int(math.floor((t1 - t0) * fps + 1e-9)) + 1
        ticks = [int(np.clip(np.searchsorted(log.t, t0 + i / fps + 1e-9, side="right") - 1, 0, n - 1))
                 for i in range(n_frames)]
        if ticks[-1] != n - 1:
            ticks.append(n - 1)
        frames = [scene.frame(_State.from_log(log, k)) for k in ticks]
        anim = Animation(default_framerate=fps)
        for p in frames[0][0]:
            parts = [_decompose(f[0][p]) for f in frames]
            for idx, (prop, jstype) in enumerate((("position", "vector3"), ("quaternion", "quaternion"),
                                                  ("scale", "vector3"))):
                _add_track(anim, vis, p, prop, jstype, [v[idx] for v in parts], fps, discrete=False)
        for p in frames[0][1]:
            _add_track(anim, vis, p, "visible", "boolean", [bool(f[1][p]) for f in frames], fps, discrete=True)
        vis.set_animation(anim, play=True, repetitions=float("inf") if loop else 1)
        page = vis.static_html()
        dt = float(log.t[1] - log.t[0]) if n > 1 else 0.0
        name = title or f"wbc: {self.controller_name or 'run'} on {self.robot.name}, {t1 - t0 + dt:.2f} s"
        page = page.replace("<title>MeshCat</title>", f"<title>{html_lib.escape(name)}</title>", 1)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(page, encoding="utf-8")
        return path

    def snapshot(self, log, png: str | os.PathLike, t: float | None = None, size: tuple[int, int] = (800, 600)) -> Path:
        """A PNG of the run at time ``t`` (default: its end), rendered by headless Chromium from a replay of
        the log up to ``t`` (README pictures; needs ``chromium``)."""
        n = len(log.t)
        k = n - 1 if t is None else int(np.clip(np.searchsorted(log.t, t, side="right") - 1, 0, n - 1))
        upto = _LogSlice(log, k + 1)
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
            proc = getattr(self._vis.window, "server_proc", None)
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
            try:
                self._vis.window.zmq_socket.close(linger=0)
            except Exception:  # noqa: BLE001 - best effort
                pass
            self._vis = None
            self._scene = None

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def contact(self, name: str) -> "_ContactInfo":
        """What the viewer knows of contact ``name`` (created with the robot's first contact frame)."""
        with self._lock:
            if name not in self._contacts:
                frame = self.robot.contact_frames[0] if self.robot.contact_frames else self.robot.tool_frame
                self._contacts[name] = _ContactInfo(name, frame)
            return self._contacts[name]

    @property
    def contact_names(self) -> list[str]:
        with self._lock:
            return list(self._contacts)

    # ------------------------------------------------------------------ live machinery

    @property
    def frames_published(self) -> int:
        """How many states were handed to the live view (by ``on_tick``, ``flush`` and ``display``)."""
        return self._published

    def _publish(self, state: _State) -> None:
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


def _robot_geometry(robot: Robot, meshes: str):
    """(pinocchio geoms, MuJoCo robot geoms, MuJoCo world geoms), each a list of (node, parent, local T, object).

    A URDF robot is drawn with the URDF's meshes (pinocchio geometry on ``robot.model``, parent = joint
    index) and MuJoCo's contact geoms; any other robot with MuJoCo's geoms (parent = MuJoCo body).
    """
    m = robot.mj_model
    pin_geoms = []
    source = str(robot.source)
    is_urdf_path = source.strip().lower().endswith(".urdf") and "\n" not in source.strip() and Path(source.strip()).is_file()
    if "<robot" in source[:5000] or is_urdf_path:
        kind = pin.GeometryType.VISUAL if meshes == "visual" else pin.GeometryType.COLLISION
        try:
            if is_urdf_path:
                gmodel = pin.buildGeomFromUrdf(robot.model, source.strip(), kind)
            else:
                gmodel = pin.buildGeomFromUrdfString(robot.model, source, kind)
        except Exception as e:  # noqa: BLE001 - fall back to MuJoCo's geoms
            warnings.warn(f"viewer: no URDF geometry for {robot.name} ({e}); drawing MuJoCo's geoms", stacklevel=3)
            gmodel = None
        if gmodel is not None:
            for i, go in enumerate(gmodel.geometryObjects):
                obj = _pin_object(go)
                if obj is None:
                    continue
                T = go.placement.homogeneous @ np.diag(np.concatenate([np.asarray(go.meshScale, dtype=float), [1.0]]))
                if isinstance(obj, tuple) and len(obj) == 3:
                    T, obj = T @ _T(obj[2]), obj[:2]
                pin_geoms.append((f"g{i}_{go.name}", int(go.parentJoint), T, obj))
    robot_geoms, env_geoms = [], []
    contact_ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in robot.contact_geoms}
    for gid in range(m.ngeom):
        if m.geom_group[gid] >= 3:  # MuJoCo's hidden groups
            continue
        body = int(m.geom_bodyid[gid])
        if body != 0 and pin_geoms and gid not in contact_ids:
            continue  # the URDF meshes draw this body
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, gid) or f"geom{gid}"
        parts = _mj_objects(m, gid)
        T = _T(_quat_mat(m.geom_quat[gid]), m.geom_pos[gid])
        for j, (T_part, obj) in enumerate(parts):
            node = name if len(parts) == 1 else f"{name}_{j}"
            (robot_geoms if body != 0 else env_geoms).append((node, body, T @ T_part, obj))
    return pin_geoms, robot_geoms, env_geoms


def _pin_object(go):
    path = go.meshPath
    rgba = np.asarray(go.meshColor, dtype=float)
    if path:
        ext = Path(path).suffix.lower()
        try:
            if ext == ".dae":
                from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

                return DaeMeshGeometry(path)
            if ext == ".stl":
                return (mg.StlMeshGeometry.from_file(path), _phong(rgba))
            if ext == ".obj":
                return (mg.ObjMeshGeometry.from_file(path), _phong(rgba))
        except Exception as e:  # noqa: BLE001
            warnings.warn(f"viewer: cannot load mesh {path}: {e}", stacklevel=4)
            return None
    g = go.geometry
    kind = type(g).__name__
    if kind == "Sphere":
        return (mg.Sphere(g.radius), _phong(rgba))
    if kind == "Box":
        return (mg.Box(2 * np.asarray(g.halfSide)), _phong(rgba))
    if kind in ("Cylinder", "Capsule"):  # (a capsule's caps are left out)
        return (mg.Cylinder(2 * g.halfLength, g.radius), _phong(rgba), _RX90)
    return None


def _mj_objects(m: mujoco.MjModel, gid: int) -> list[tuple[np.ndarray, Any]]:
    """MuJoCo geom ``gid`` as meshcat (geometry, material) parts with their poses in the geom frame."""
    size = m.geom_size[gid]
    rgba = m.mat_rgba[m.geom_matid[gid]] if m.geom_matid[gid] >= 0 else m.geom_rgba[gid]
    mat = _phong(rgba)
    t = m.geom_type[gid]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_SPHERE:
        return [(np.eye(4), (mg.Sphere(size[0]), mat))]
    if t == G.mjGEOM_CAPSULE:
        return [(_T(_RX90), (mg.Cylinder(2 * size[1], size[0]), mat)),
                (_T(p=[0, 0, size[1]]), (mg.Sphere(size[0]), mat)),
                (_T(p=[0, 0, -size[1]]), (mg.Sphere(size[0]), mat))]
    if t == G.mjGEOM_CYLINDER:
        return [(_T(_RX90), (mg.Cylinder(2 * size[1], size[0]), mat))]
    if t == G.mjGEOM_ELLIPSOID:
        return [(np.eye(4), (mg.Ellipsoid(size[:3]), mat))]
    if t == G.mjGEOM_BOX:
        return [(np.eye(4), (mg.Box(2 * size[:3]), mat))]
    if t == G.mjGEOM_PLANE:
        hx, hy = (s if s > 0 else 5.0 for s in size[:2])
        return [(_T(p=[0, 0, -0.0005]), (mg.Box([2 * hx, 2 * hy, 0.001]), mat))]
    if t == G.mjGEOM_MESH and m.geom_dataid[gid] >= 0:
        mid = m.geom_dataid[gid]
        va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
        fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
        verts = np.array(m.mesh_vert[va:va + vn], dtype=float)
        faces = np.array(m.mesh_face[fa:fa + fn], dtype=np.int32)
        return [(np.eye(4), (mg.TriangularMeshGeometry(verts, faces), mat))]
    return []


def _set_object(node, obj) -> None:
    if isinstance(obj, tuple):
        node.set_object(obj[0], obj[1])
    elif isinstance(obj, mg.Object):
        node.set_object(obj)
    else:  # pinocchio's DaeMeshGeometry is a whole set_object command (it keeps the file's materials)
        obj.path = node.path
        node.window.send(obj)


def _add_track(anim: Animation, vis, path: str, prop: str, jstype: str, values: list, fps: float,
               discrete: bool) -> None:
    """One animation track with keys only where the value changes (and, for interpolated tracks, on the
    frame before, so that the value holds in between)."""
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


class _Scene:
    """One meshcat scene of a viewer (the live one, or one replay): its layout, its own model data."""

    ROOT = "/meshcat/wbc"

    def __init__(self, viewer: Viewer, vis, mode: str, configurations, contact_names: Iterable[str] = ()):
        self.viewer = viewer
        self.robot = viewer.robot
        self.vis = vis
        self.mode = mode
        self.pdata = self.robot.model.createData()
        self.mdata = mujoco.MjData(self.robot.mj_model)
        self.frame_ids: dict[str, int] = {}
        self.contacts: list[str] = []
        self.sent: dict[str, np.ndarray] = {}
        self.hud_T: dict[str, np.ndarray] = {}
        self.digit_slots: list[str] = []
        self.body_names = {b: mujoco.mj_id2name(self.robot.mj_model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
                           for b in range(self.robot.mj_model.nbody)}
        self._build(configurations, contact_names)

    # ------------------------------------------------------------------ kinematics

    def frame_id(self, frame: str) -> int:
        if frame not in self.frame_ids:
            if not self.robot.model.existFrame(frame):
                raise ValueError(f"robot {self.robot.name!r} has no frame {frame!r}")
            self.frame_ids[frame] = self.robot.model.getFrameId(frame)
        return self.frame_ids[frame]

    def parent_poses(self, q: np.ndarray):
        """WORLD poses of the pinocchio joints and MuJoCo bodies that carry geoms, at q."""
        model, data = self.robot.model, self.pdata
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        joints = {j: data.oMi[j].homogeneous for j in {g[1] for g in self.viewer.pin_geoms}}
        m, d = self.robot.mj_model, self.mdata
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        bodies = {b: _T(d.xmat[b].reshape(3, 3), d.xpos[b]) for b in {g[1] for g in self.viewer.mj_geoms}}
        return joints, bodies

    def _scene_points(self, configurations) -> np.ndarray:
        pts = [np.zeros(3)]
        tool = self.frame_id(self.robot.tool_frame)
        for q in configurations:
            self.parent_poses(np.asarray(q, dtype=float))
            pts += [self.pdata.oMi[j].translation.copy() for j in range(1, self.robot.model.njoints)]
            pts += [self.pdata.oMf[tool].translation.copy()]
            pts += [self.mdata.xpos[b].copy() for b in range(1, self.robot.mj_model.nbody)]
        pts += [np.asarray(s.point, dtype=float) for s in self.robot.surfaces]
        return np.array(pts)

    # ------------------------------------------------------------------ static scene

    def _build(self, configurations, contact_names) -> None:
        vis, robot, viewer = self.vis, self.robot, self.viewer
        pts = self._scene_points(configurations)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center = 0.5 * (lo + hi)
        radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.3)
        self.scale = radius
        self.arrow_radius = 0.008 * radius
        self.head_len = 0.05 * radius
        self.cone_height = 0.05 * radius  # smallest cone drawn
        planar = robot.plane is not None
        target = np.asarray(viewer.camera.get("target", center + np.array([0.0, 0.0, 0.12 * radius])), dtype=float)
        if "position" in viewer.camera:
            offset = np.asarray(viewer.camera["position"], dtype=float) - target
        else:
            if planar:
                out = 3 - sum(robot.plane)
                direction = np.zeros(3)
                direction[out] = -1.0
                direction[robot.plane[0]] += 0.18
                direction[robot.plane[1]] += 0.12
            else:
                direction = np.array([1.0, 0.75, 0.55])
            offset = direction / np.linalg.norm(direction) * (1.5 * radius + 0.2)
        vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
        vis["/Background"].set_property("bottom_color", [0.78, 0.81, 0.86])
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        # the camera's position is in three.js coordinates (y up): (x, z, -y) of meshcat's WORLD
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])])
        root = vis[self.ROOT]
        root.set_transform(_T(p=-target))  # the camera orbits meshcat's origin: bring the target there

        for node, _, T, obj in viewer.env_geoms:
            _set_object(root["env"][node], obj)
            root["env"][node].set_transform(T)
        spacing = 0.1 if radius < 0.8 else 0.25
        if planar:
            out = 3 - sum(robot.plane)
            a, b = robot.plane
            origin = np.zeros(3)
            origin[a], origin[b] = (np.round(center[[a, b]] / spacing) * spacing)
            origin[out] = 0.35 * radius
            grid = _grid_lines(origin, np.eye(3)[a], np.eye(3)[b], 1.6 * radius, 1.6 * radius, spacing)
        else:
            bottoms = [0.0] + [float(s.point[2]) - s.thickness for s in robot.surfaces if s.normal[2] > 0.5]
            origin = np.array([np.round(center[0] / spacing) * spacing, np.round(center[1] / spacing) * spacing,
                               min(bottoms) - 1e-3])
            grid = _grid_lines(origin, [1, 0, 0], [0, 1, 0], 1.6 * radius, 1.6 * radius, spacing)
        root["env"]["grid"].set_object(grid)
        root["env"]["world_axes"].set_object(mg.triad(0.15 * radius))

        for node, joint, T, obj in viewer.pin_geoms:
            _set_object(root["robot"][f"j{joint}"][node], obj)
            root["robot"][f"j{joint}"][node].set_transform(T)
        for node, body, T, obj in viewer.mj_geoms:
            parent = root["robot"][f"b{body}_{self.body_names[body]}"]
            _set_object(parent[node], obj)
            parent[node].set_transform(T)

        self.build_contacts(list(dict.fromkeys(viewer.contact_names + list(contact_names))))
        for name in viewer.targets:
            node = root["targets"][name]
            node["point"].set_object(mg.Sphere(0.02 * radius),
                                     mg.MeshLambertMaterial(color=TARGET_COLOR, opacity=0.8, transparent=True))
            node["axes"].set_object(mg.triad(0.12 * radius))
        self._build_hud()

    def build_contacts(self, names: Iterable[str]) -> None:
        root = self.vis[self.ROOT]["contacts"]
        r = self.arrow_radius
        for name in names:
            if name in self.contacts:
                continue
            info = self.viewer.contact(name)
            self.frame_id(info.frame)
            c = root[name]
            tool = self.robot.tool_radius if info.frame == self.robot.tool_frame else 0.0
            # forces are drawn through the robot (a force along a link would hide inside it)
            c["point"].set_object(_OnTopMesh(mg.Sphere(max(1.3 * tool, 0.012 * self.scale)),
                                             mg.MeshLambertMaterial(color=CONTACT_COLOR, transparent=True, depthTest=False), 12))
            for kind, color, radius, opacity, order in (("commanded", COMMANDED_COLOR, 1.8 * r, 0.5, 10),
                                                        ("measured", MEASURED_COLOR, r, 1.0, 11)):
                # both transparent: three.js draws opaque meshes first, and renderOrder only sorts within a pass
                mat = mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=True, depthTest=False)
                c[kind]["shaft"].set_object(_OnTopMesh(mg.Cylinder(1.0, radius), mat, order))
                c[kind]["head"].set_object(_OnTopMesh(
                    mg.Cylinder(self.head_len, radiusTop=0.0, radiusBottom=2.4 * radius), mat, order))
            if self.viewer.friction_cones and info.mu > 0:  # unit height, scaled to the forces per frame
                c["cone"].set_object(mg.Cylinder(1.0, radiusTop=info.mu, radiusBottom=0.0),
                                     mg.MeshLambertMaterial(color=CONE_COLOR, opacity=0.35, transparent=True))
            self.contacts.append(name)

    def _build_hud(self) -> None:
        """Title, time and legend, as children of the camera 1 m in front of it (fixed on screen)."""
        vis, viewer = self.vis, self.viewer
        hud = vis[HUD_PATH]
        hud.set_transform(_T(p=[0.0, 0.0, -1.0]))
        name = viewer.controller_name
        hud["title"].set_object(_text_object(f"{name}  |  {self.robot.name}" if name else self.robot.name, 0.62, 26))
        hud["title"].set_transform(_T(p=[0.0, 0.66, 0.0]))
        # the time: one plane per character; a digit position holds ten planes, one of them shown
        pitch, size, font, y = 0.034, 0.12, 120, 0.585  # a monospace advance (0.6 em) of 120 px on 0.12 / 256
        n = len(TIME_TEMPLATE)
        for i, ch in enumerate(TIME_TEMPLATE):
            x = (i - (n - 1) / 2) * pitch
            if ch == " ":
                continue
            if ch != "#":
                hud["time"][f"c{i}"].set_object(_text_object(ch, size, font))
                hud["time"][f"c{i}"].set_transform(_T(p=[x, y, 0.0]))
                continue
            slot = f"{HUD_PATH}/time/p{i}"
            self.digit_slots.append(slot)
            for dgt in range(10):
                p = f"{slot}/d{dgt}"
                vis[p].set_object(_text_object(str(dgt), size, font))
                self.hud_T[p] = _T(p=[x, y, 0.0])
                vis[p].set_transform(self.hud_T[p] if self.mode == "replay" else self.hud_T[p] @ _hidden())
        if self.contacts or self.robot.surfaces:
            y = 0.515
            for key, color, label, x in (("m", MEASURED_COLOR, "MuJoCo force", -0.30),
                                         ("c", COMMANDED_COLOR, "commanded", 0.04)):
                hud["legend"][f"{key}_box"].set_object(_hud_square(0.022, color))
                hud["legend"][f"{key}_box"].set_transform(_T(p=[x, y, 0.0]))
                hud["legend"][f"{key}_txt"].set_object(_text_object(label, 0.30, 30))
                hud["legend"][f"{key}_txt"].set_transform(_T(p=[x + 0.165, y, 0.0]))

    # ------------------------------------------------------------------ one frame

    def send_state(self, state: _State) -> None:
        """Live: pose the scene at ``state`` and send the transforms that changed."""
        new = [n for n in list(state.measured) + list(state.commanded) if n not in self.contacts]
        if new:
            self.build_contacts(new)
        transforms, visible = self.frame(state)
        for p, shown in visible.items():  # live: hide by scale (visibility properties pile up on the server)
            transforms[p] = self.hud_T[p] if shown else self.hud_T[p] @ _hidden()
        for p, T in transforms.items():
            last = self.sent.get(p)
            if last is None or not np.array_equal(last, T):
                self.vis[p].set_transform(T)
                self.sent[p] = T

    def time_digits(self, t: float) -> dict[str, bool]:
        """Visibility of every digit plane at time t (leading zeros blank)."""
        value = min(int(round(max(t, 0.0) * 100)), 99999)
        chars = f"{value // 100:3d}{value % 100:02d}"
        out = {}
        for slot, ch in zip(self.digit_slots, chars):
            for dgt in range(10):
                out[f"{slot}/d{dgt}"] = ch == str(dgt)
        return out

    def target_pose(self, spec, state: _State):
        if isinstance(spec, str):
            value = state.references.get(spec)
            return (None, None) if value is None or value.size < 3 else (value[:3], None)
        value = spec(state.t)
        if isinstance(value, pin.SE3):
            return value.translation, value.rotation
        if isinstance(value, tuple) and len(value) >= 2:
            first, second = np.asarray(value[0], dtype=float), np.asarray(value[1], dtype=float)
            if second.shape == (3, 3):
                return first.reshape(3), second
            return first.reshape(-1)[:3], None  # a motion reference: (position, velocity, acceleration)
        arr = np.asarray(value, dtype=float)
        if arr.shape == (4, 4):
            return arr[:3, 3], arr[:3, :3]
        return arr.reshape(-1)[:3], None

    def arrow_T(self, tail: np.ndarray, vec) -> tuple[np.ndarray, np.ndarray]:
        """Transforms of an arrow's shaft (unit cylinder) and head (cone) for force ``vec`` at ``tail``."""
        if vec is None or not np.all(np.isfinite(vec)) or not np.all(np.isfinite(tail)):
            return _hidden(), _hidden()
        L = float(np.linalg.norm(vec)) * self.viewer.force_scale
        if L < 1e-6:
            return _hidden(tail), _hidden(tail)
        d = np.asarray(vec, dtype=float) / np.linalg.norm(vec)
        R = _y_to(d)
        h = min(self.head_len, 0.5 * L)
        shaft = L - h
        return (_T(R, tail + 0.5 * shaft * d, [1.0, max(shaft, TINY), 1.0]),
                _T(R, tail + (shaft + 0.5 * h) * d, h / self.head_len))

    def frame(self, state: _State) -> tuple[dict[str, np.ndarray], dict[str, bool]]:
        """Transforms of every moving node (scene-root coordinates = WORLD) and the digit visibilities."""
        root, robot = self.ROOT, self.robot
        joints, bodies = self.parent_poses(state.q)
        T: dict[str, np.ndarray] = {}
        for j, M in joints.items():
            T[f"{root}/robot/j{j}"] = M
        for b, M in bodies.items():
            T[f"{root}/robot/b{b}_{self.body_names[b]}"] = M
        for name in self.contacts:
            info = self.viewer.contact(name)
            p = self.pdata.oMf[self.frame_id(info.frame)].translation.copy()
            B = info.basis_at(state.t)
            normal = B[:, -1] if B is not None else self._nearest_normal(p)
            tool = robot.tool_radius if info.frame == robot.tool_frame else 0.0
            point = p - tool * normal if normal is not None else p
            f_meas = state.measured.get(name)
            lam = state.commanded.get(name)
            f_cmd = None
            if lam is not None and B is not None and lam.size == B.shape[1] and np.all(np.isfinite(lam)):
                f_cmd = B @ lam
            touching = any(f is not None and np.all(np.isfinite(f)) and np.linalg.norm(f) > 1e-6
                           for f in (f_meas, f_cmd))
            base = f"{root}/contacts/{name}"
            T[f"{base}/point"] = _T(p=point) if touching else _hidden(point)
            T[f"{base}/measured/shaft"], T[f"{base}/measured/head"] = self.arrow_T(point, f_meas)
            T[f"{base}/commanded/shaft"], T[f"{base}/commanded/head"] = self.arrow_T(point, f_cmd)
            if self.viewer.friction_cones and info.mu > 0:
                # as tall as the forces' normal components (an arrow inside the cone is within Coulomb's law)
                if normal is None:
                    T[f"{base}/cone"] = _hidden(point)
                else:
                    fn = [float(f @ normal) for f in (f_meas, f_cmd) if f is not None and np.all(np.isfinite(f))]
                    h = max([self.cone_height] + [1.15 * self.viewer.force_scale * x for x in fn])
                    T[f"{base}/cone"] = _T(_y_to(normal), point + 0.5 * h * normal, h)
        for name, spec in self.viewer.targets.items():
            p, R = self.target_pose(spec, state)
            base = f"{root}/targets/{name}"
            if p is None or not np.all(np.isfinite(p)):
                T[f"{base}/point"], T[f"{base}/axes"] = _hidden(), _hidden()
                continue
            T[f"{base}/point"] = _T(p=p)
            T[f"{base}/axes"] = _T(R, p) if R is not None else _hidden(p)
        return T, self.time_digits(state.t)

    def _nearest_normal(self, p: np.ndarray):
        if not self.robot.surfaces:
            return None
        s = min(self.robot.surfaces, key=lambda s: abs(s.signed_distance(p)))
        return np.asarray(s.normal, dtype=float)

def record(robot: Robot, log, path: str | os.PathLike, controller: Any = "", **viewer_args) -> Path:
    """Write a replay of ``log`` to ``path`` without starting a live view; see ``Viewer.record``."""
    fps = viewer_args.pop("fps", DEFAULT_FPS)
    loop = viewer_args.pop("loop", True)
    return Viewer(robot, controller, live=False, fps=fps, **viewer_args).record(log, path, loop=loop)


__all__ = ["Viewer", "chromium", "record", "screenshot"]
