"""What is simulated: the true robot in either engine, and what lies between it and the controller.

Owns what both plants share (:mod:`~armrl.plant.base`), the Pinocchio plant and its Runge–Kutta
step, the MuJoCo plant, the engines by name, the plant's friction, the disturbance ``d(t)``, the
faults and the sensors and clock. The controller never reads any of it.
May import: robot, core.
Must not import: control, results, viz, scenario, sim, commands.
"""
