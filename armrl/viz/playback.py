"""The playback of a run: the robot, a translucent ghost at the reference, a frame's two paths.

:func:`build_scene` fills any Meshcat visualizer (a :class:`~armrl.viz.recorder.SceneRecorder`
for a file, a live server for ``armrl play``); :func:`playback_html` makes the self-contained
page that ``armrl run`` writes as ``playback.html``.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from pinocchio.visualize import MeshcatVisualizer
from scipy.spatial.transform import Rotation

from armrl.core.errors import ArmrlError
from armrl.robot.mjcf_text import asset_files
from armrl.robot.model import Robot, lock_configuration
from armrl.viz.recorder import SceneRecorder

FPS = 30  # frames per second of simulated time
GHOST_RGBA = [0.1, 0.75, 0.3, 0.3]


class PlaybackUnavailable(ArmrlError):
    """The robot's visual geometry cannot be loaded (missing meshes, say)."""


@dataclass(frozen=True)
class Frames:
    """A run resampled for playback.

    Attributes:
        t: ``(F,)`` [s].
        q: ``(F, n)`` joint positions.
        q_ref: ``(F, n)`` reference.
    """

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray


def resample(t: np.ndarray, q: np.ndarray, q_ref: np.ndarray, fps: float = FPS) -> Frames:
    """Resample logged series ``(T,)``, ``(T, n)`` to ``fps`` frames per simulated second."""
    if t.size == 0:
        return Frames(t, q, q_ref)
    grid = np.arange(t[0], t[-1] + 1e-9, 1.0 / fps)
    idx = np.minimum(np.searchsorted(t, grid), t.size - 1)
    return Frames(t[idx], q[idx], q_ref[idx])


def visual_model(robot: Robot) -> pin.GeometryModel:
    """The robot's visual geometry, meshes resolved in its package folders.

    Raises:
        PlaybackUnavailable: a mesh cannot be found or read.
    """
    if robot.source.format == "mjcf":
        return _mjcf_visual_model(robot)
    dirs = [str(p) for p in robot.source.package_dirs]
    _check_meshes(robot)
    try:
        geometry = pin.buildGeomFromUrdfString(
            robot.model, robot.xml, pin.GeometryType.VISUAL, package_dirs=dirs
        )
    except (RuntimeError, ValueError, OSError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise PlaybackUnavailable(
            f"the visual geometry of {robot.source.label} cannot be loaded ({first})"
        ) from exc
    return geometry


def _mjcf_visual_model(robot: Robot) -> pin.GeometryModel:
    """The visual geometry of an MJCF robot (its meshes and MuJoCo's primitive shapes).

    The file's asset folders were checked when it was loaded
    (:func:`armrl.robot.mjcf_text.expand`).
    """
    for tag, name, _, file in asset_files(ET.fromstring(robot.xml), Path.cwd()):
        if not file.is_file():
            raise PlaybackUnavailable(f"{tag} {name} of {robot.source.label} not found ({file})")
    with tempfile.TemporaryDirectory(prefix="armrl-mjcf-") as folder:
        path = str(Path(folder) / "robot.xml")
        Path(path).write_text(_visual_mjcf(robot.xml), encoding="utf-8")
        try:
            full = pin.buildModelFromMJCF(path)
            geometry = pin.buildGeomFromMJCF(full, path, pin.GeometryType.VISUAL)
            if robot.locked:
                ids, q_lock = lock_configuration(full, robot.locked)
                _, (geometry,) = pin.buildReducedModel(full, [geometry], ids, q_lock)
        except (RuntimeError, ValueError, OSError, IndexError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise PlaybackUnavailable(
                f"the visual geometry of {robot.source.label} cannot be loaded ({first})"
            ) from exc
    return geometry


def _visual_mjcf(xml: str) -> str:
    """The MJCF without its collision geoms, where it marks visual ones (contype = conaffinity = 0).

    A file that marks none is drawn whole.
    """
    import mujoco

    spec = mujoco.MjSpec.from_string(xml)
    model = spec.compile()
    colliding = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    geoms = list(spec.geoms)  # in the compiled model's order
    if colliding.all() or not colliding.any() or len(geoms) != model.ngeom:
        return xml
    for geom, collides in zip(geoms, colliding, strict=True):
        if collides:
            spec.delete(geom)
    return spec.to_xml()


def _check_meshes(robot: Robot) -> None:
    """Check that every mesh of the URDF exists inside the robot's package folders.

    It runs before any mesh is read, so a URDF cannot make armrl open a file elsewhere.
    """
    roots = [Path(d).resolve() for d in robot.source.package_dirs]
    for mesh in ET.fromstring(robot.xml).iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://"):  # inside the package it names, not only a root
            package, _, rest = name.removeprefix("package://").partition("/")
            named = (
                [] if package in ("", ".", "..") else [(root / package).resolve() for root in roots]
            )
            inside = [(p / rest).resolve() for p in named]
            inside = [c for c, p in zip(inside, named, strict=True) if c.is_relative_to(p)]
        else:
            rel = Path(name.removeprefix("file://"))
            base = robot.source.urdf.parent if robot.source.urdf is not None else Path.cwd()
            c = (rel if rel.is_absolute() else base / rel).resolve()
            inside = [c] if any(c.is_relative_to(root) for root in roots) else []
        if not inside:
            raise PlaybackUnavailable(
                f"mesh {name} of {robot.source.label} lies outside the robot's package folders "
                f"({', '.join(map(str, roots))}); armrl reads no file outside them"
            )
        if not any(c.is_file() for c in inside):
            raise PlaybackUnavailable(f"mesh {name} of {robot.source.label} not found")


def build_scene(
    vis: meshcat.Visualizer,
    robot: Robot,
    geometry: pin.GeometryModel,
    frames: Frames,
    frame: str | None = None,
):
    """Load robot, ghost and paths into ``vis``; return the two Pinocchio visualizers.

    The paths are those of ``frame`` (the robot's tool frame by default) at ``q`` (``path``,
    red) and at ``q_ref`` (``reference_path``, green), as Meshcat lines.
    """
    frame = frame or robot.tool_frame
    actual = MeshcatVisualizer(robot.model, None, geometry)
    actual.initViewer(viewer=vis)
    actual.loadViewerModel(rootNodeName="robot")
    ghost = MeshcatVisualizer(robot.model, None, geometry.copy())
    ghost.initViewer(viewer=vis)
    ghost.loadViewerModel(rootNodeName="reference", visual_color=GHOST_RGBA)
    reach = 0.5  # [m] at least
    if frames.t.size > 1:
        for name, q, color in (
            ("path", frames.q, 0xD62728),
            ("reference_path", frames.q_ref, 0x2CA02C),
        ):
            points = robot.kinematics.poses(q, frame)[0].T  # (3, F) [m]
            reach = max(reach, float(np.linalg.norm(points, axis=0).max()))
            vis[name].set_object(
                mg.Line(mg.PointsGeometry(points), mg.LineBasicMaterial(color=color))
            )
    # Camera in front of the world x-z plane, a little above: world (x, y, z) is (x, z, -y) in
    # the viewer's y-up frame.
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [0.4 * reach, 0.5 * reach, 1.9 * reach]
    )
    if frames.t.size:
        actual.display(frames.q[0])
        ghost.display(frames.q_ref[0])
    return actual, ghost


def _moving_tracks(
    viz: MeshcatVisualizer, q: np.ndarray
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Positions ``(F, 3)`` and quaternions ``(F, 4)`` (``x y z w``) along ``q`` ``(F, n)``.

    By viewer name, for the geometries that joints move; those fixed to the world keep their
    first placement.
    """
    moving = [k for k, g in enumerate(viz.visual_model.geometryObjects) if g.parentJoint != 0]
    pos = np.empty((len(moving), q.shape[0], 3))
    rot = np.empty((len(moving), q.shape[0], 3, 3))
    for f, qf in enumerate(q):
        pin.forwardKinematics(viz.model, viz.data, qf)
        pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
        for m, k in enumerate(moving):
            placement = viz.visual_data.oMg[k]
            pos[m, f], rot[m, f] = placement.translation, placement.rotation
    tracks = {}
    for m, k in enumerate(moving):
        name = viz.getViewerNodeName(viz.visual_model.geometryObjects[k], pin.GeometryType.VISUAL)
        tracks[name] = (pos[m], Rotation.from_matrix(rot[m]).as_quat())
    return tracks


def animate(vis: meshcat.Visualizer, actual, ghost, frames: Frames, fps: float = FPS) -> None:
    """Add the run as a Meshcat animation (its play/pause and time controls)."""
    anim = Animation(default_framerate=fps)
    keys = list(range(frames.t.size))
    for viz, q in ((actual, frames.q), (ghost, frames.q_ref)):
        for name, (pos, quat) in _moving_tracks(viz, q).items():
            anim.clips[vis[name].path] = AnimationClip(
                tracks={
                    "position": AnimationTrack("position", "vector3", keys, pos.tolist()),
                    "quaternion": AnimationTrack("quaternion", "quaternion", keys, quat.tolist()),
                },
                fps=fps,
            )
    vis.set_animation(anim, play=True, repetitions=1000)


def playback_html(
    robot: Robot, t, q, q_ref, *, title: str = "armrl", fps: float = FPS, frame: str | None = None
) -> str:
    """The self-contained playback page of a run (arrays as in ``result.npz``).

    ``frame``: the frame whose paths are drawn (the robot's tool frame by default).

    Raises:
        PlaybackUnavailable: the robot's meshes cannot be loaded.
    """
    geometry = visual_model(robot)
    frames = resample(np.asarray(t), np.asarray(q), np.asarray(q_ref), fps)
    recorder = SceneRecorder()
    vis = meshcat.Visualizer(window=recorder)
    frame = frame or robot.tool_frame
    actual, ghost = build_scene(vis, robot, geometry, frames, frame)
    animate(vis, actual, ghost, frames, fps)
    caption = (
        f"{title}: robot solid, reference translucent green; path of {frame} red, the "
        f"reference's green; {frames.t[-1] if frames.t.size else 0:.1f} s at {fps:g} frames/s"
    )
    return recorder.static_html(title=title, caption=caption)
