"""A new disturbance kind: one class and a registration."""

from armrl import DISTURBANCES


@DISTURBANCES.register
class Ramp:
    kind = "ramp"

    def __init__(self, slope, until):
        self.slope, self.until = slope, until

    @classmethod
    def read(cls, rd, where, table, robot):
        return rd.keys(
            where,
            table,
            {
                "slope": lambda k, v: rd.vector(k, v, robot.nv),
                "until": lambda k, v: rd.number(k, v, positive=True),
            },
        )

    def __call__(self, t):  # d(t), (n,) [N m]
        return self.slope * min(t, self.until)

    def joint_bounds(self):  # ζ1, ζ2 per joint, for the gain condition and gains = "auto"
        return abs(self.slope) * self.until, abs(self.slope)

    def bounds(self):
        return float(max(abs(self.slope) * self.until)), float(max(abs(self.slope)))
