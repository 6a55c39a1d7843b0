"""The Cartesian reference: a frame's path through inverse kinematics, checked by FK."""

import numpy as np
import pytest
from conftest import SCENARIOS, cli_in_process
from scipy.spatial.transform import Rotation

from armrl.control.motion.task_paths import Circle
from armrl.control.reference import MotionContext, make_reference, read_reference
from armrl.robot.model import load_robot
from armrl.scenario.reader import Reader

UR5_START = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]  # [rad] elbow bent, wrist away from x = z
RADIUS = 0.10  # [m]
PERIOD = 10.0  # [s]: 0.1 Hz


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


def tool_start(robot):
    """The UR5's tool position (3,) [m] and rotation (3, 3) at the start."""
    return robot.frame_pose(np.array(UR5_START))


def cartesian(robot, duration=10.0, folder=None, **keys):
    """The reference of a ``[reference]`` table (``frame`` among its keys, as in a file)."""
    table = {"kind": "cartesian", "start": UR5_START, **keys}
    context = MotionContext(folder, None, 1e-3, duration)
    return make_reference(read_reference(Reader("test"), "reference", table, robot, context))


def trace(robot, ref, times):
    """The frame's positions (T, 3) [m], rotations and velocities [m/s] along the reference."""
    q = np.array([ref(t)[0] for t in times])
    dq = np.array([ref(t)[1] for t in times])
    p, rot = robot.kinematics.poses(q, ref.frame)
    v = np.array(
        [robot.frame_jacobian(qk, ref.frame)[:3] @ vk for qk, vk in zip(q, dq, strict=True)]
    )
    return p, rot, v


def angle(a, b):
    """Angles [rad] between rotations a and b (T, 3, 3)."""
    rel = np.einsum("kji,kjl->kil", a, b)
    return np.arccos(np.clip(0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0), -1.0, 1.0))


def test_circle_axes_follow_the_base_x_axis_or_y_where_x_is_normal():
    t = np.array([0.0, 2.5])  # [s]: a quarter of the period apart
    tilted = Circle(np.zeros(3), 1.0, np.array([1.0, 0.0, 1.0]) / np.sqrt(2), 10.0)
    assert np.allclose(tilted.at(t)[0], [[0.5**0.5, 0, -(0.5**0.5)], [0, 1, 0]], atol=1e-12)
    on_x = Circle(np.zeros(3), 1.0, np.array([1.0, 0.0, 0.0]), 10.0, phase=np.pi / 2)
    assert np.allclose(on_x.at(t)[0], [[0, 0, 1], [0, -1, 0]], atol=1e-12)


def test_circle_joint_motion_puts_the_tool_on_the_circle_orientation_held(ur5):
    p0, r0 = tool_start(ur5)
    center = p0 - [RADIUS, 0.0, 0.0]
    ref = cartesian(ur5, shape="circle", center=center.tolist(), radius=RADIUS, period=PERIOD)
    times = np.random.default_rng(3).uniform(0.0, 10.0, 400)
    p, rot, v = trace(ur5, ref, times)
    arg = 2 * np.pi * times / PERIOD
    want = center + RADIUS * np.column_stack([np.cos(arg), np.sin(arg), 0 * arg])
    speed = RADIUS * 2 * np.pi / PERIOD  # [m/s]
    assert np.abs(p - want).max() < 1e-6  # [m]: 0.001 mm
    assert np.allclose(ref.poses(times)[0], want, atol=1e-12)  # the analytic path
    assert np.allclose(ref.path(times[0]), want[0], atol=1e-12)
    assert np.allclose(v, speed * np.column_stack([-np.sin(arg), np.cos(arg), 0 * arg]), atol=1e-6)
    assert angle(np.broadcast_to(r0, rot.shape), rot).max() < 1e-6  # [rad]: held at the start's
    assert 0 < ref.ik_residual["position_mm"] <= 1e-3
    assert ref.ik_residual["orientation_deg"] <= 1e-3
    assert ref.ik_residual["position_mm"] >= 1e3 * np.abs(p - want).max(axis=1).max() - 1e-9


def test_line_is_timed_at_rest_at_its_ends_within_its_speed(ur5):
    p0, r0 = tool_start(ur5)
    p1 = p0 + [0.0, 0.10, -0.05]
    speed = 0.05  # [m/s]
    ref = cartesian(ur5, shape="line", points=[p0.tolist(), p1.tolist()], speed=speed)
    end = ref.times[-1]
    assert np.linalg.norm(p1 - p0) / speed < end < np.linalg.norm(p1 - p0) / speed + 0.5
    for t in (0.0, end):
        _, dq, ddq = ref(t)
        assert np.abs(dq).max() < 1e-9 and np.abs(ddq).max() < 1e-9
    times = np.linspace(0.0, end, 2001)
    p, rot, v = trace(ur5, ref, times)
    assert np.abs(p[0] - p0).max() < 1e-6 and np.abs(p[-1] - p1).max() < 1e-6
    along = (p - p0) @ (p1 - p0) / np.linalg.norm(p1 - p0) ** 2
    off_line = p - p0 - along[:, None] * (p1 - p0)
    assert np.abs(off_line).max() < 1e-6 and np.all(np.diff(along) >= -1e-9)
    assert np.linalg.norm(v, axis=1).max() == pytest.approx(speed, rel=1e-4)  # reaches it
    assert np.linalg.norm(v, axis=1).max() <= speed * (1 + 1e-5)
    assert angle(np.broadcast_to(r0, rot.shape), rot).max() < 1e-6
    assert np.allclose(ref(end + 1.0)[0], ref.q[-1])  # holds the last point


def test_polyline_stops_at_each_corner(ur5):
    p0, _ = tool_start(ur5)
    corner = p0 + [0.0, 0.05, 0.0]
    points = [p0, corner, corner + [-0.05, 0.0, 0.0]]
    ref = cartesian(ur5, shape="polyline", points=[p.tolist() for p in points], speed=0.05)
    times = np.linspace(0.0, ref.times[-1], 4001)
    p, _, v = trace(ur5, ref, times)
    k = np.argmin(np.linalg.norm(p - corner, axis=1))
    assert np.linalg.norm(p[k] - corner) < 1e-6 and np.linalg.norm(v[k]) < 1e-3


def test_free_orientation_is_a_position_only_task_of_the_named_frame(ur5):
    p0, r0 = ur5.frame_pose(np.array(UR5_START), "wrist_3_link")
    center = p0 - [0.0, RADIUS, 0.0]
    ref = cartesian(ur5, frame="wrist_3_link", shape="circle", center=center.tolist(),
                    radius=RADIUS, period=PERIOD, normal=[1.0, 0.0, 0.0], phase=np.pi / 2,
                    orientation="free")  # fmt: skip
    assert ref.frame == "wrist_3_link"
    times = np.linspace(0.0, 10.0, 501)
    p, rot, _ = trace(ur5, ref, times)
    assert np.abs(p - ref.poses(times)[0]).max() < 1e-6
    assert ref.poses(times)[1] is None and ref.ik_residual["orientation_deg"] is None
    assert angle(np.broadcast_to(r0, rot.shape), rot).max() > 1e-3  # it is not held


def test_poses_from_a_csv_beside_the_scenario(ur5, tmp_path):
    p0, r0 = tool_start(ur5)
    t = np.arange(0.0, 6.0001, 0.02)  # [s]: 50 Hz
    s = 0.5 - 0.5 * np.cos(np.pi * t / 6.0)  # from rest to rest
    p = p0 + np.column_stack([-0.08 * s, 0.05 * np.sin(np.pi * s), 0.0 * s])
    turn = Rotation.from_matrix(r0) * Rotation.from_rotvec(np.outer(0.3 * s, [0.0, 0.0, 1.0]))
    quat = turn.as_quat()  # (qx, qy, qz, qw)
    columns = np.column_stack([quat[:, 3], p[:, 2], t, p[:, 0], quat[:, :3], p[:, 1]])
    header = "qw,z,t,x,qx,qy,qz,y"  # any order
    np.savetxt(tmp_path / "tool.csv", columns, delimiter=",", header=header, comments="")
    ref = cartesian(ur5, folder=tmp_path, shape="poses", path="tool.csv")
    got_p, got_r, _ = trace(ur5, ref, t)
    assert np.abs(got_p - p).max() < 1e-5  # [m]: the spline through the file's poses
    assert angle(turn.as_matrix(), got_r).max() < 1e-5  # [rad]
    assert ref.ik_residual["position_mm"] <= 1e-3


BASE = """extends = "{track}"
robot = "{robot}"
duration = {duration}
[initial]
q = "reference"
[reference]
kind = "cartesian"
blend = 0.0
{reference}
"""
CIRCLE = 'shape = "circle"\ncenter = [0.387, 0.109, 0.432]\nradius = 0.1\nperiod = 10.0\n'
START = "start = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]\n"
SINGULAR = "start = [0.0, -1.57, 1.57, -1.57, 0.0, 0.0]\n"  # wrist axes 4 and 6 aligned
Z1 = 'shape = "circle"\ncenter = [0.117, 0.0, 0.442]\nradius = 0.1\nperiod = 10.0\n'
CSV_OK = "t,x,y,z\n0,0.487,0.109,0.432\n1,0.487,0.12,0.432\n"
REFUSALS = [
    ("radius", CIRCLE.replace("0.1\n", "0.0\n", 1) + START, {}, "reference.radius: must be > 0"),
    ("normal", CIRCLE + "normal = [0, 0, 0]\n" + START, {}, "reference.normal: must not be zero"),
    ("nan", CIRCLE.replace("period = 10.0", "period = nan") + START, {}, "must be finite"),
    ("no shape", "radius = 0.1\n" + START, {}, "reference.shape: is required"),
    ("other shape's key", CIRCLE + "speed = 0.1\n" + START, {}, "reference.speed: is not a key"),
    (
        "line of one point",
        'shape = "line"\npoints = [[0.4, 0.1, 0.4]]\nspeed = 0.1\n' + START,
        {},
        "needs two points",
    ),  # fmt: skip
    ("out of reach", CIRCLE.replace("0.387", "2.0") + START, {}, "out of the arm's reach"),
    ("too fast", CIRCLE.replace("10.0", "0.3") + START, {}, "past its velocity limit"),
    (
        "singular",
        CIRCLE.replace("0.387, 0.109, 0.432", "0.3872, 0.1915, 0.5141") + SINGULAR,
        {},
        "at a singularity",
    ),  # fmt: skip
    (
        "start outside",
        CIRCLE + START.replace("1.57, -1.57, -1.57", "4.0, -1.57, -1.57"),
        {},
        "reference.start: joint 'elbow_joint' at 4 is outside its limits",
    ),  # fmt: skip
    ("csv missing", 'shape = "poses"\npath = "none.csv"\n' + START, {}, "no such file"),
    (
        "csv column",
        'shape = "poses"\npath = "p.csv"\n' + START,
        {"p.csv": CSV_OK.replace("t,x,y,z", "t,x,y")},
        "no column z",
    ),  # fmt: skip
    (
        "csv nan",
        'shape = "poses"\npath = "p.csv"\n' + START,
        {"p.csv": CSV_OK.replace("0.12", "nan")},
        "row 3, column y: nan is not finite",
    ),  # fmt: skip
    (
        "csv time",
        'shape = "poses"\npath = "p.csv"\n' + START,
        {"p.csv": CSV_OK.replace("\n1,", "\n0,")},
        "row 3: time 0 s does not come after",
    ),  # fmt: skip
    (
        "csv empty",
        'shape = "poses"\npath = "p.csv"\n' + START,
        {"p.csv": CSV_OK.replace("0.12", "")},
        "row 3, column y: empty",
    ),  # fmt: skip
]


@pytest.mark.parametrize("name, reference, files, needle", REFUSALS, ids=[c[0] for c in REFUSALS])
def test_bad_cartesian_reference_is_refused_in_one_line(tmp_path, name, reference, files, needle):
    text = BASE.format(track=SCENARIOS / "track.toml", robot="ur5", duration=5.0,
                       reference=reference)  # fmt: skip
    (tmp_path / "s.toml").write_text(text)
    for file, content in files.items():
        (tmp_path / file).write_text(content)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_a_joint_limit_the_path_needs_is_refused_naming_the_time_point_and_joint(tmp_path):
    start = "start = [0.0, 1.2, -1.0, -0.2, 0.0, 0.0]\n"
    text = BASE.format(track=SCENARIOS / "track.toml", robot="z1", duration=10.0,
                       reference=Z1 + start)  # fmt: skip
    (tmp_path / "s.toml").write_text(text)
    proc = cli_in_process("run", "s.toml", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 2
    line = proc.stderr.strip()
    assert "\n" not in line and "at t = 3.300 s the point [0.0688, 0.0876, 0.4420] m" in line
    assert "needs joint 'joint5' past its limits [-1.344, 1.344]" in line


def test_ur5_tool_circle_tracked_within_a_tenth_of_a_millimetre(tmp_path):
    """track.toml's disturbance and model error; the plant's tool by FK of result.npz's q."""
    import armrl

    text = BASE.format(track=SCENARIOS / "track.toml", robot="ur5", duration=6.0,
                       reference=CIRCLE + START)  # fmt: skip
    (tmp_path / "s.toml").write_text(text)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", str(out), "--no-figures", "--no-html",
                          cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    scenario = armrl.load_scenario(out / "scenario.toml")  # the folder's own, re-resolved
    ref = make_reference(scenario.reference)
    run = np.load(out / "result.npz")
    after = run["t"] >= 5.0  # [s]: after the start-up
    p, _ = scenario.model.kinematics.poses(run["q"][after], ref.frame)
    error = np.linalg.norm(p - ref.poses(run["t"][after])[0], axis=1)  # [m]
    assert after.sum() >= 90 and error.max() < 1e-4  # 0.1 mm
    assert ref.ik_residual["position_mm"] <= 1e-2
    assert np.all(np.abs(run["tau"]).max(axis=0) <= scenario.model.effort)


def test_redundant_joint_acceleration_is_the_derivative_of_its_velocity(ur5):
    """Position only on six joints: ``q̈`` at a knot is ``dq̇/dt``, the pull to the start included."""
    from armrl.control.motion.inverse_kinematics import Targets, solve_knots

    p0, _ = tool_start(ur5)
    circle = Circle(p0 - [RADIUS, 0.0, 0.0], RADIUS, np.array([0.0, 0.0, 1.0]), PERIOD)
    h = 1e-4  # [s]
    times = np.concatenate([np.linspace(0.0, 2.0, 21), 2.0 + h * np.arange(1, 3)])
    p, v, a = circle.at(times)
    zero = np.zeros_like(p)
    names = tuple(j.name for j in ur5.joints)
    targets = Targets(times, p, v, a, None, zero, zero)
    _, dq, ddq = solve_knots(ur5.kinematics.model, "tool0", targets, np.array(UR5_START), names)
    assert np.abs(ddq[-2] - (dq[-1] - dq[-3]) / (2 * h)).max() < 1e-8  # [rad/s²]


def test_the_ik_starts_at_the_runs_initial_q_and_a_second_start_is_refused(ur5):
    from armrl.core.errors import ScenarioError

    p0, _ = tool_start(ur5)
    table = {"kind": "cartesian", "shape": "circle", "center": (p0 - [RADIUS, 0, 0]).tolist(),
             "radius": RADIUS, "period": PERIOD}  # fmt: skip
    context = MotionContext(None, np.array(UR5_START), 1e-3, 2.0)
    spec = read_reference(Reader("test"), "reference", dict(table), ur5, context)
    assert np.abs(spec.params["q"][0] - UR5_START).max() < 1e-6  # on the path there already
    with pytest.raises(ScenarioError, match="reference.start: the run starts at"):
        read_reference(Reader("test"), "reference", {**table, "start": UR5_START}, ur5, context)


XARM7_START = [-0.628319, -0.18997, -0.628319, 1.661561, -0.628319, 0.482583, -0.628319]  # [rad]


def test_a_repeated_circle_on_a_redundant_arm_repeats_its_joint_motion_near_the_start():
    """Seven joints: the null space is held toward the start, not left to drift each lap."""
    xarm7 = load_robot("xarm7")
    ref = cartesian(xarm7, duration=3 * PERIOD, start=XARM7_START, shape="circle",
                    center=[0.022398, -0.365041, 0.797954], radius=RADIUS,
                    normal=[1.0, 1.0, 0.5], period=PERIOD)  # fmt: skip
    times = np.arange(PERIOD, 2 * PERIOD, 0.01)  # [s]: the second lap, against the third
    q = np.array([ref(t)[0] for t in times])
    later = np.array([ref(t + PERIOD)[0] for t in times])
    assert np.abs(later - q).max() < 1e-3  # [rad]
    laps = np.array([ref(k * PERIOD)[0] for k in range(4)])  # (4, 7) at the start of each lap
    assert np.abs(laps - XARM7_START).max() < 0.1  # [rad]
    assert ref.ik_residual["position_mm"] <= 1e-3


def test_a_redundant_line_is_at_rest_at_its_ends(ur5):
    """Position only on six joints: the hold toward the start does not move the arm at rest."""
    p0, _ = tool_start(ur5)
    points = [p0.tolist(), (p0 + [0.0, 0.10, -0.05]).tolist()]
    ref = cartesian(ur5, shape="line", points=points, speed=0.05, orientation="free")
    for t in (0.0, ref.times[-1]):
        _, dq, ddq = ref(t)
        assert np.abs(dq).max() < 1e-9 and np.abs(ddq).max() < 1e-9
