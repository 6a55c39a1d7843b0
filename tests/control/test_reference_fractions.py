"""``amplitude_fraction`` is the share of each joint's range the sinusoid sweeps (the README's)."""

import numpy as np
from conftest import PAPER_ARM

from armrl.control.reference import make_reference, read_reference
from armrl.robot.model import load_robot
from armrl.scenario.reader import Reader


def test_a_fraction_of_one_sweeps_the_whole_range():
    robot = load_robot(PAPER_ARM)
    lo, hi = robot.lower, robot.upper
    assert np.all(np.isfinite(lo)) and np.all(hi > lo)
    table = {"amplitude_fraction": [1.0, 0.4], "offset_fraction": [0.5, 0.25], "frequency": 1.0}
    reference = make_reference(read_reference(Reader("<test>"), "reference", table, robot))
    q = np.array([reference(t)[0] for t in np.linspace(0.0, 2 * np.pi, 2001)])
    np.testing.assert_allclose(q.min(axis=0), [lo[0], lo[1] + 0.05 * (hi[1] - lo[1])], atol=1e-9)
    np.testing.assert_allclose(q.max(axis=0), [hi[0], lo[1] + 0.45 * (hi[1] - lo[1])], atol=1e-9)
