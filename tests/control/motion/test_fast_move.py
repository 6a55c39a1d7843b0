"""A jerk-limited rest-to-rest move: the arm comes to rest after it, and the gains do not
depend on how long the run is."""

import numpy as np
import pytest
from conftest import SCENARIOS

import armrl
from armrl.robot.model import joint_ranges

T_START = 0.5  # [s] at rest on the start before the move
HOLD = 2.5  # [s] at rest on the target after it


def jerk_move(q0, q1, limits=(2.175, 15.0, 7500.0), t_start=T_START):
    """A time-optimal jerk-limited rest-to-rest move, the same timing on every joint.

    The joint that moves farthest meets the ``(velocity [rad/s], acceleration [rad/s²], jerk
    [rad/s³])`` limits (seven phases of constant jerk: +J, 0, -J, 0, -J, 0, +J); the others
    follow the same profile scaled to their distance. Returns ``(reference(t), duration [s])``.
    """
    v_max, a_max, j_max = limits
    dist = q1 - q0
    far = np.abs(dist).max()
    tj = a_max / j_max  # [s] the jerk phases (the acceleration limit is reached: V/A > A/J)
    v = min(v_max, (-(a_max**2) / j_max + np.sqrt(a_max**4 / j_max**2 + 4 * a_max * far)) / 2)
    ta = v / a_max - tj  # [s] at the acceleration limit
    tv = far / v - (2 * tj + ta)  # [s] at the velocity limit
    phases = [(1, tj), (0, ta), (-1, tj), (0, tv), (-1, tj), (0, ta), (1, tj)]
    jerk = j_max * dist / far  # [rad/s³] per joint
    starts, t = [], 0.0
    q, dq, ddq = q0.copy(), np.zeros_like(q0), np.zeros_like(q0)
    for sign, span in phases:
        starts.append((t, sign * jerk, q, dq, ddq))
        jj = sign * jerk
        q, dq, ddq = (q + dq * span + ddq * span**2 / 2 + jj * span**3 / 6,
                      dq + ddq * span + jj * span**2 / 2, ddq + jj * span)  # fmt: skip
        t += span

    def reference(time):
        u = time - t_start
        if u <= 0.0 or u >= t:
            return (q0 if u <= 0.0 else q1).copy(), np.zeros_like(q0), np.zeros_like(q0)
        t0, jj, p, v, a = next(seg for seg in reversed(starts) if seg[0] <= u)
        r = u - t0
        return p + v * r + a * r**2 / 2 + jj * r**3 / 6, v + a * r + jj * r**2 / 2, a + jj * r

    return reference, t


def move_scenario(robot, seed, *, disturbed):
    """``track.toml`` with a fast move between two configurations drawn in the joint ranges."""
    table = dict(armrl.load_scenario(SCENARIOS / "track.toml").table)
    model = armrl.scenario_from_dict({**table, "robot": robot, "duration": 0.1}).model
    lo, hi = joint_ranges(model)
    gen = np.random.default_rng(seed)
    q0, q1 = (lo + (hi - lo) * gen.uniform(0.35, 0.65, model.nv) for _ in range(2))
    reference, move = jerk_move(q0, q1)
    table.update(robot=robot, seed=seed, duration=T_START + move + HOLD)
    table["simulation"] = {
        **table["simulation"],
        "log_rate": table["simulation"]["controller_rate"],
    }
    table["initial"] = {"q": "reference"}
    table["reference"] = {"kind": "custom", "trajectory": reference}
    if not disturbed:
        table = {k: v for k, v in table.items() if k not in ("disturbance", "uncertainty")}
    return armrl.scenario_from_dict(table), reference, T_START + move


@pytest.mark.parametrize(("robot", "disturbed"), [("panda", False), ("ur5", True)])
def test_the_arm_comes_to_rest_after_a_jerk_limited_move(robot, disturbed):
    sc, reference, end = move_scenario(robot, 3, disturbed=disturbed)
    result = armrl.simulate(sc)
    after = result.t >= end + 1.0  # [s] from 1 s after the move, logged at the controller rate
    dq_ref = np.array([reference(float(t))[1] for t in result.t[after]])
    velocity_error = np.sqrt(np.mean((dq_ref - result.dq[after]) ** 2, axis=0))  # [rad/s]
    tau = result.tau[after]
    window = 51  # [steps]: what moves faster than 50 ms
    kernel = np.ones(window) / window
    slow = np.array([np.convolve(tau[:, j], kernel, mode="same") for j in range(sc.n)]).T
    swing = np.abs(tau - slow)[window:-window].max(axis=0) / sc.model.effort_scale()
    assert velocity_error.max() <= 0.01, velocity_error
    assert swing.max() <= 0.01, swing


def test_the_gains_do_not_depend_on_the_run_s_length():
    track = armrl.load_scenario(SCENARIOS / "track.toml").table
    fast = {**track["reference"], "frequency": 4.0, "amplitude_fraction": 0.04}  # [rad/s]
    designs = [
        armrl.scenario_from_dict({**track, "reference": fast, "duration": d}).controller.design
        for d in (4.0, 30.0, 3000.0)
    ]
    for key in ("gamma1", "lambda2", "ks"):
        values = np.array([getattr(d, key) for d in designs])
        np.testing.assert_allclose(
            values, np.broadcast_to(values[0], values.shape), rtol=0.01, err_msg=key
        )


def test_a_move_gets_the_same_gains_however_long_the_hold_after_it():
    sc, reference, end = move_scenario("ur5", 0, disturbed=True)
    table = sc.table
    designs = [
        armrl.scenario_from_dict({**table, "duration": end + hold}).controller.design
        for hold in (0.5, 7.5)
    ]
    np.testing.assert_allclose(designs[0].gamma1, designs[1].gamma1, rtol=1e-12)
