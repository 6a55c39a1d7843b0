"""Waypoints: the rest-to-rest timing (Ruckig), the scenario kind, and its bar on the xArm7."""

import copy

import numpy as np
import pinocchio as pin
import pytest
from conftest import SCENARIOS, cli_in_process, learning_only_unconverged
from ruckig import InputParameter, Ruckig, Synchronization, Trajectory

import armrl
from armrl.control.motion.spline import JointSpline
from armrl.control.motion.timing import MARGIN, MIN_GAP, rest_to_rest
from armrl.control.motion.waypoints import EFFORT_SHARE, PATH_SAMPLES
from armrl.control.reference import make_reference
from armrl.core.errors import ScenarioError
from armrl.scenario import load_scenario, scenario_from_dict, write_scenario
from armrl.scenario.files import parse_file

PERIOD = 1e-3  # [s]


def _ruckig_alone(start, target, velocity, acceleration, jerk):
    """Ruckig's own rest-to-rest trajectory, phase-synchronised, as armrl asks for it."""
    inp = InputParameter(start.size)
    inp.current_position, inp.target_position = start.tolist(), target.tolist()
    inp.max_velocity, inp.max_acceleration = velocity.tolist(), acceleration.tolist()
    inp.max_jerk = jerk.tolist()
    inp.synchronization = Synchronization.Phase
    trajectory = Trajectory(start.size)
    Ruckig(start.size).calculate(inp, trajectory)
    return trajectory


@pytest.fixture
def motion(rng):
    """Five points of four coordinates, one repeated, with unequal limits per coordinate."""
    points = rng.uniform(-2.0, 2.0, (5, 4))
    points[3] = points[2]
    limits = rng.uniform(0.5, 2.0, 4), rng.uniform(1.0, 6.0, 4), rng.uniform(10.0, 60.0, 4)
    return points, limits


def test_rest_to_rest_is_reproduced_by_its_spline_within_the_limits(motion):
    points, (velocity, acceleration, jerk) = motion
    times, q, dq, ddq = rest_to_rest(points, velocity, acceleration, jerk, 0.3, PERIOD)
    assert times[0] == 0.0 and np.all(np.diff(times) > 0)
    assert np.diff(times).max() <= PERIOD * (1 + MIN_GAP) + 1e-12  # about every period
    spline = JointSpline(times, q, dq, ddq)
    dense = np.linspace(0.0, times[-1], 40_001)
    ref = np.array([spline(t) for t in dense])  # (T, 3, m)
    assert np.all(np.abs(ref[:, 1]) <= velocity)  # never over, between the samples too
    assert np.all(np.abs(ref[:, 2]) <= acceleration * (1 + 1e-6))
    jerk_seen = np.abs(np.diff(ref[:, 2], axis=0)) / np.diff(dense)[:, None]
    assert np.all(jerk_seen <= jerk * (1 + 1e-3))


@pytest.mark.parametrize("proportional", [False, True])
def test_each_move_is_ruckigs_time_optimal_one_reproduced_between_samples(motion, proportional):
    """Ruckig's motion between the samples; on the straight line where the limits allow it."""
    points, (velocity, acceleration, jerk) = motion
    if proportional:  # as the derived limits are: each coordinate's the same up to a scale
        acceleration, jerk = velocity / 0.3, velocity / 0.03
    hold = 0.25  # [s]
    times, q, dq, ddq = rest_to_rest(points, velocity, acceleration, jerk, hold, PERIOD)
    spline = JointSpline(times, q, dq, ddq)
    t0 = 0.0
    for i in range(1, len(points)):
        if np.all(points[i] == points[i - 1]):
            t0 += hold
            continue
        planned = (MARGIN * x for x in (velocity, acceleration, jerk))  # as rest_to_rest plans
        alone = _ruckig_alone(points[i - 1], points[i], *planned)
        # time-optimal: as long as the slowest coordinate needs on its own (to 1e-6 of it)
        assert alone.duration == pytest.approx(max(alone.independent_min_durations), rel=1e-6)
        arrival = times[np.searchsorted(times, t0 + alone.duration - 1e-6)]
        assert arrival - t0 == pytest.approx(alone.duration, rel=1e-6)
        step = points[i] - points[i - 1]
        for tau in np.linspace(0.0, arrival - t0, 997):
            got, want = np.array(spline(t0 + tau)), np.array(alone.at_time(tau))
            assert np.all(np.abs(got - want).max(axis=1) <= [1e-12, 1e-9, 1e-6])  # q, dq, ddq
            share = np.mean((got[0] - points[i - 1]) / step)
            on_line = np.abs(got[0] - (points[i - 1] + share * step)).max() <= 1e-9
            assert on_line or not proportional
        t0 = arrival + hold


def test_at_rest_on_each_point_through_its_hold_and_hold_zero(motion):
    points, limits = motion
    for hold in (0.5, 0.0):
        times, q, dq, ddq = rest_to_rest(points, *limits, hold, PERIOD)
        spline = JointSpline(times, q, dq, ddq)
        for point in points[1:]:
            at = np.nonzero(np.all(q == point, axis=1))[0]
            assert at.size >= 1  # the point is a knot, exactly
            span = np.linspace(times[at[0]], times[at[-1]], 50)
            for t in span:
                got = np.array(spline(t))
                assert np.abs(got[0] - point).max() <= 1e-12
                assert np.abs(got[1:]).max() <= 1e-12
            repeats = np.all(points[1:] == point, axis=1).sum()  # a repeated point: its holds
            assert times[at[-1]] - times[at[0]] == pytest.approx(repeats * hold, abs=1e-12)


def test_nothing_to_move_is_a_period_at_rest():
    point = np.array([[0.1, -0.2]])
    for points in (point, np.vstack([point, point])):
        times, q, dq, ddq = rest_to_rest(points, [1, 1], [1, 1], [1, 1], 0.0, PERIOD)
        assert times.tolist() == [0.0, PERIOD]
        assert np.all(q == point) and not dq.any() and not ddq.any()
    with pytest.raises(ValueError, match="jerk"):
        rest_to_rest(np.zeros((2, 2)), [1, 1], [1, 1], [1, 0], 0.0, PERIOD)


def _tables(**reference):
    """scenarios/waypoints.toml's tables, its reference's keys replaced by ``reference``."""
    tables = copy.deepcopy(parse_file(SCENARIOS / "waypoints.toml"))
    tables["reference"] = {"kind": "waypoints", **reference}
    return tables


XARM_POINTS = [[0.3, -0.2, 0.4, 1.2, 0.2, 0.8, -0.5], [-0.4, 0.3, -0.2, 1.8, -0.3, 1.2, 0.6]]


def test_the_motion_starts_at_the_fixed_start_and_reaches_each_point():
    start = [0.0, 0.1, 0.0, 1.0, 0.0, 1.0, 0.0]
    tables = _tables(points=XARM_POINTS, hold=0.4)
    tables["initial"] = {"q": start, "dq": [0.0] * 7}
    scenario = scenario_from_dict(tables)
    ref = make_reference(scenario.reference)
    assert np.array_equal(ref(0.0)[0], start)
    for point in XARM_POINTS:
        at = np.nonzero(np.all(ref.q == point, axis=1))[0]
        assert ref.times[at[-1]] - ref.times[at[0]] == pytest.approx(0.4)
    assert np.array_equal(ref(1e3)[0], XARM_POINTS[-1]) and ref.after == "hold"
    # the stated limits are the ones timed within
    speed = np.abs(ref.dq).max(axis=0)
    limit = 0.5 * scenario.model.velocity_limit  # velocity_fraction's default
    assert np.all(speed <= limit) and np.any(speed >= limit * (1 - 1e-6))


def test_repeat_loops_back_to_the_start_or_passes_again():
    loop = make_reference(scenario_from_dict(_tables(points=XARM_POINTS, repeat=True)).reference)
    assert loop.after == "loop" and np.array_equal(loop.q[0], loop.q[-1])
    period = loop.duration  # [s]
    for t in (0.3, 1.7, 2.9):
        assert np.allclose(np.array(loop(t)), np.array(loop(t + 2 * period)), atol=1e-9)
    once = make_reference(scenario_from_dict(_tables(points=XARM_POINTS)).reference)
    twice = make_reference(scenario_from_dict(_tables(points=XARM_POINTS, repeat=1)).reference)
    assert twice.duration > 2 * once.duration  # back to the start, then the points again
    assert np.array_equal(twice(1e3)[0], XARM_POINTS[-1])
    many = make_reference(scenario_from_dict(_tables(points=XARM_POINTS, repeat=10**6)).reference)
    assert 10.0 <= many.duration < 10.0 + 2 * twice.duration  # only the passes the run reaches


def _holds(ref, point) -> list[float]:
    """The times [s] ``ref`` stays at rest on ``point``, one per stay, in order (not passing)."""
    on = np.all(ref.q == point, axis=1) & np.all(ref.dq == 0, axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    stays = zip(edges[::2], edges[1::2], strict=True)
    return [float(ref.times[b - 1] - ref.times[a]) for a, b in stays if b - 1 > a]


@pytest.mark.parametrize("repeat", [False, 2, True])
def test_the_start_and_each_point_are_held_once_a_pass(repeat):
    points = [XARM_POINTS[0], XARM_POINTS[0], *XARM_POINTS[1:]]  # a point twice: one point
    ref = make_reference(
        scenario_from_dict(_tables(points=points, hold=0.3, repeat=repeat)).reference
    )
    passes = 3 if repeat == 2 else 1
    first, last = _holds(ref, XARM_POINTS[0]), _holds(ref, XARM_POINTS[-1])
    assert last == pytest.approx([0.3] * passes)
    if repeat is True:  # a loop: the start (the first point) held at the end of the pass
        assert ref.times[0] == 0.0 and np.any(ref.dq[1] != 0) and first == pytest.approx([0.3])
    else:  # held before the first move, and at each pass's start
        assert first == pytest.approx([0.3] * passes)
        assert ref.times[np.argmax(np.any(ref.dq != 0, axis=1)) - 1] == pytest.approx(0.3)


def test_derived_acceleration_fits_the_effort_and_stated_limits_are_used():
    scenario = scenario_from_dict(_tables(points=XARM_POINTS))
    robot, params = scenario.model, scenario.reference.params
    path = np.vstack([XARM_POINTS[0], XARM_POINTS])
    s = np.linspace(0.0, 1.0, PATH_SAMPLES)[:, None, None]
    configs = (path[:-1] + s * (path[1:] - path[:-1])).reshape(-1, 7)
    inertia = np.max([np.abs(robot.mass_matrix(q)) for q in configs], axis=0)
    # each move at the fastest its velocity limits allow: gravity, Coriolis and friction there
    steps = path[1:] - path[:-1]
    top = np.array([d / max(np.max(np.abs(d) / params["velocity"]), 1e-300) for d in steps])
    speeds = np.broadcast_to(top, (PATH_SAMPLES, *top.shape)).reshape(-1, 7)
    load = np.max([np.abs(pin.rnea(robot.model, robot.model.createData(), q, v, 0 * v)
                          + robot.damping * v + robot.friction_coulomb * np.sign(v))
                   for q, v in zip(configs, speeds, strict=True)], axis=0)  # fmt: skip
    torque = inertia @ params["acceleration"]  # every joint at its limit, the worst signs
    spare = EFFORT_SHARE * (robot.effort - load)
    assert np.all(torque <= spare * (1 + 1e-9)) and np.any(torque >= spare * (1 - 1e-9))
    stated = scenario_from_dict(
        _tables(points=XARM_POINTS, acceleration=2.0, jerk=[20.0] * 7, velocity_fraction=0.25)
    ).reference.params
    assert np.all(stated["acceleration"] == 2.0) and np.all(stated["jerk"] == 20.0)
    assert np.all(stated["velocity"] == 0.25 * robot.velocity_limit)


def test_points_in_an_extending_file_replace_the_bases_fractions(tmp_path):
    (tmp_path / "mine.toml").write_text(
        f'extends = "{SCENARIOS / "waypoints.toml"}"\n[reference]\npoints = {XARM_POINTS}\n'
    )
    params = load_scenario(tmp_path / "mine.toml").reference.params
    assert np.array_equal(params["points"], XARM_POINTS)


def test_the_written_scenario_resolves_the_same_motion(tmp_path):
    scenario = load_scenario(SCENARIOS / "waypoints.toml")
    write_scenario(scenario, tmp_path / "scenario.toml")
    again = load_scenario(tmp_path / "scenario.toml")
    for key in ("times", "q", "dq", "ddq"):
        assert np.array_equal(scenario.reference.params[key], again.reference.params[key])


def test_waypoints_on_the_xarm7_at_half_its_velocity_limits(tmp_path):
    """The bar: at rest at each point, within the velocity limit, tracking within 5 mrad after
    the start-up with track.toml's disturbance and model error, and no oscillation at the end."""
    tables = copy.deepcopy(parse_file(SCENARIOS / "waypoints.toml", {"duration": 7.0}))
    tables["simulation"]["log_rate"] = 1000.0  # [Hz] every step's error
    scenario = scenario_from_dict(tables)
    assert scenario.robot == "xarm7"
    ref = make_reference(scenario.reference)
    robot = scenario.model
    lo, hi = robot.lower, robot.upper
    points = lo + np.array([[0.42], [0.58], [0.5]]) * (hi - lo)
    for point in points:  # the reference through each hold
        at = np.nonzero(np.all(np.abs(ref.q - point) <= 1e-12, axis=1))[0]
        assert ref.times[at[-1]] - ref.times[at[0]] == pytest.approx(0.5)
        for t in np.linspace(ref.times[at[0]], ref.times[at[-1]], 101):
            q_ref, dq_ref, _ = ref(t)
            assert np.abs(q_ref - point).max() <= 1e-6 and np.abs(dq_ref).max() <= 1e-6
    assert ref.times[-1] <= scenario.duration - 1.5  # the end holds the last point
    dense = np.arange(0.0, ref.times[-1], 2e-4)
    speed = np.max([np.abs(ref(t)[1]) for t in dense], axis=0)
    assert np.all(speed <= robot.velocity_limit)

    result = armrl.simulate(scenario, progress=False)
    summary = result.summary
    assert summary.status == "ok" or learning_only_unconverged(summary), summary.status_reasons
    assert not any("oscillation" in reason for reason in summary.status_reasons)
    assert summary.oscillation["oscillating"] == []
    t, e = result.arrays["t"], np.abs(result.arrays["e"])
    assert np.abs(e[t >= 0.5]).max() <= 5e-3  # [rad] after the first hold
    assert np.all(np.array(summary.velocity["reference_peak"]) <= robot.velocity_limit)


MALFORMED = [
    ("empty", "points = []", "reference.points: must be a list of one or more points"),
    ("one coordinate short", "points = [[0.1]]", "reference.points[0]: gives 1 number; the robot "
     "has 2 joints"),
    ("nan", "points = [[0.1, nan]]", "reference.points[0]: entry 1 is nan"),
    ("not numbers", 'points = [[0.1, "a"]]', "reference.points[0]: must be a list of 2 numbers"),
    ("a number", "points = 0.5", "reference.points: must be a list of one or more points"),
    ("outside", "points = [[0.1, 0.2], [0.1, 9.0]]",
     "reference.points[1]: joint 'joint2' at 9 rad is above its upper limit"),
    ("neither", "hold = 1.0", "waypoints need points (joint coordinates) or points_fraction"),
    ("both", "points = [[0.1, 0.2]]\npoints_fraction = [0.5]",
     "reference.points_fraction: give points_fraction or points, not both"),
    ("fraction", "points_fraction = [[0.5, 1.5]]", "reference.points_fraction[0]: entry 1 is 1.5"),
    ("hold", "points = [[0.1, 0.2]]\nhold = -1", "reference.hold: must be >= 0"),
    ("repeat", 'points = [[0.1, 0.2]]\nrepeat = "yes"',
     "reference.repeat: must be true or false or a whole number"),
    ("velocity 0", "points = [[0.1, 0.2]]\nvelocity_fraction = 0",
     "reference.velocity_fraction: must be > 0, got 0"),
    ("velocity 2", "points = [[0.1, 0.2]]\nvelocity_fraction = 2",
     "reference.velocity_fraction: must be <= 1, got 2"),
    ("jerk", "points = [[0.1, 0.2]]\njerk = [1.0, 0.0]",
     "reference.jerk: every entry must be > 0, got [1.0, 0.0]"),
    ("unknown", "points = [[0.1, 0.2]]\nspeed = 1.0", "reference.speed: unknown key"),
]  # fmt: skip


@pytest.mark.parametrize("name, lines, needle", MALFORMED, ids=[c[0] for c in MALFORMED])
def test_malformed_waypoints_get_one_line(tmp_path, name, lines, needle):
    base = (SCENARIOS / "paper_case1.toml").read_text()
    base = base.replace('"../robots/paper_arm.urdf"', f'"{SCENARIOS.parent}/robots/paper_arm.urdf"')
    (tmp_path / "base.toml").write_text(base)
    text = f'extends = "base.toml"\n[reference]\nkind = "waypoints"\n{lines}\n'
    (tmp_path / "s.toml").write_text(text)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines_out = proc.stderr.strip().splitlines()
    assert len(lines_out) == 1 and needle in lines_out[0], proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_a_python_scenario_names_the_bad_point():
    with pytest.raises(ScenarioError, match=r"points\[1\]: joint 'joint4' at 5 rad is above"):
        scenario_from_dict(_tables(points=[XARM_POINTS[0], [0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0]]))
