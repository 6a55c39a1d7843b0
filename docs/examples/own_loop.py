"""armrl from Python: a run, your own loop with what simulate draws, your own controller."""

import numpy as np

import armrl

scenario = armrl.load_scenario("scenarios/paper_case1.toml", seed=3, duration=0.5)
result = armrl.simulate(scenario)
print(result.summary.learning.max_weight_error, result.summary.learning.branch)
errors = result.e  # (T, n) tracking error [rad]; result.Wc (T, N) critic weights; ...

robot = armrl.load_robot("robots/paper_arm.urdf")  # or a name, a xacro path, MJCF, URDF text


def my_plant(t, q, dq, tau, period):
    """Yours: here the robot's own model, semi-implicit Euler over the period, tau held."""
    ddq = np.linalg.solve(robot.mass_matrix(q), tau - robot.coriolis_matrix(q, dq) @ dq
                          - robot.gravity(q) - robot.friction(dq))  # fmt: skip
    dq = dq + period * ddq
    return q + period * dq, dq


controller = armrl.build_controller(scenario)  # your own loop, with what simulate draws:
q, dq = armrl.initial_state(scenario)  # (n,) each: where simulate starts the plant
d = armrl.scenario_disturbance(scenario)  # d(t), (n,) [N m]: the plant gets tau - d(t)
for k in range(scenario.steps):  # simulate samples at t = k scenario.period [s]
    t = k * scenario.period
    tau = controller.step(t, q, dq)
    q, dq = my_plant(t, q, dq, tau - d(t), scenario.period)  # tau held over the period
q_ref, dq_ref, ddq_ref = controller.reference(t)  # the reference it follows (and is scored on)
reference = armrl.scenario_reference(scenario)  # the same, built alone (a blended start is the
#                                                 nominal one until anchored at the first sample)

# a driver that gives positions only: state the same filter in [sensors] so that the gains are
# designed with it
velocity = armrl.VelocityEstimator(scenario.n, 0.001, "filtered", cutoff=200.0, order=1)
tau = controller.step(t, q, velocity.update(t, q))  # t from the driver's clock [s]
print(controller.watchdog.events)  # what the watchdog did, and when (see A real loop)


class Damper:  # any object with step(t, q, dq) -> tau is a controller
    def step(self, t, q, dq):
        return -50.0 * dq


armrl.check_controller(Damper())  # what simulate checks first: one line if something lacks
armrl.simulate(scenario, controller=Damper())  # tracking, torque and cost; no learning keys

robot.mass_matrix(q), robot.coriolis_matrix(q, dq), robot.gravity(q), robot.friction(dq)
track = armrl.load_scenario("scenarios/track.toml", duration=0.5)  # any arm: scales with it
scenario = armrl.scenario_from_dict({**track.table, "robot": robot, "lock": []})
print(armrl.simulate(scenario).summary.status)
