"""External disturbances ``d(t)`` acting on the plant (the controller never sees them).

Each disturbance gives ``d(t)`` ``(n,)`` [N m] and the bounds ``ζ1 ≥ |d|`` and ``ζ2 ≥ |ḋ|`` that the
RISE gain condition (27) is checked against (per joint, ``joint_bounds()``, where it can). A kind
is one class registered in :data:`DISTURBANCES` (see :mod:`armrl.core.kinds`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from armrl.core import schema
from armrl.core.kinds import NoParameters, Registry, RunContext, tables_of
from armrl.core.memory import FLOAT, require
from armrl.core.schema import Function, Number, PerJoint, Section, key, parse
from armrl.core.seeds import PART_OFFSET, Stream, rng

#: The disturbance kinds a scenario can name (``[disturbance] kind``).
DISTURBANCES = Registry("disturbance")


def _torques(rd, where: str, params, robot, name: str) -> np.ndarray | None:
    """``params.name`` as ``(n,)`` [N m], or its ``name_effort_fraction`` times the joints' efforts.

    None where neither is given.
    """
    fraction = getattr(params, f"{name}_effort_fraction")
    if fraction is not None:
        key = f"{where}.{name}_effort_fraction"
        fraction = rd.vector(key, fraction, robot.nv)
        return rd.product(key, fraction, robot.effort_scale(), "the joints' efforts")
    value = getattr(params, name)
    return None if value is None else rd.vector(f"{where}.{name}", value, robot.nv)


@DISTURBANCES.register
@dataclass(frozen=True)
class SinusoidalDisturbance:
    """``d = amplitude ⊙ sin(frequency ⊙ t + phase) + offset``, per joint.

    Units: amplitude and offset [N m], frequency [rad/s], phase [rad].
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    kind = "sinusoid"

    class Params(Section):
        """The keys of ``[disturbance] kind = "sinusoid"``."""

        amplitude: PerJoint | None = key(
            None,
            doc="`d = offset + amplitude sin(frequency t + phase)`; required, or "
            "`amplitude_effort_fraction`",
            unit="N m",
        )
        amplitude_effort_fraction: PerJoint | None = key(
            None,
            doc="`amplitude` as a fraction of each joint's effort limit (of its largest gravity "
            "torque where the URDF states none)",
            excludes=("amplitude",),
        )
        frequency: PerJoint = key(1.0, doc="angular frequency", unit="rad/s")
        phase: PerJoint = key(0.0, doc="phase", unit="rad")
        offset: PerJoint = key(0.0, doc="constant part", unit="N m")
        offset_effort_fraction: PerJoint | None = key(
            None, doc="`offset` as a fraction of each joint's effort", excludes=("offset",)
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """Amplitude (required), frequency (1), phase and offset (0), each ``(n,)``.

        Amplitude and offset may be given as ``*_effort_fraction``.
        """
        params = parse(cls.Params, table, rd.source, where)
        amplitude = _torques(rd, where, params, robot, "amplitude")
        if amplitude is None:
            rd.fail(f"{where}.amplitude", "is required for a sinusoid (or "
                    "amplitude_effort_fraction)")  # fmt: skip
        return {
            "amplitude": amplitude,
            "frequency": rd.vector(f"{where}.frequency", params.frequency, robot.nv),
            "phase": rd.vector(f"{where}.phase", params.phase, robot.nv),
            "offset": _torques(rd, where, params, robot, "offset"),
        }

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return self.amplitude * np.sin(self.frequency * t + self.phase) + self.offset

    def at(self, times: np.ndarray) -> np.ndarray:
        """``d`` at several times ``(m,)`` [s], ``(m, n)``."""
        return (
            self.amplitude * np.sin(np.multiply.outer(times, self.frequency) + self.phase)
            + self.offset
        )

    def joint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ζ1, ζ2)`` per joint, ``(n,)`` each: bounds on ``|d_j|`` [N m], ``|ḋ_j|`` [N m/s]."""
        a = np.abs(self.amplitude)
        return a + np.abs(self.offset), a * np.abs(self.frequency)

    def joint_rate_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on ``|ḋ_j|`` [N m/s] and ``|d̈_j|`` [N m/s²] per joint, ``(n,)`` each."""
        a, w = np.abs(self.amplitude), np.abs(self.frequency)
        return a * w, a * w * w

    def bounds(self) -> tuple[float, float]:
        """``(ζ1, ζ2)``: bounds on ``|d|`` [N m] and ``|ḋ|`` [N m/s] over the joints."""
        z1, z2 = self.joint_bounds()
        return float(np.max(z1)), float(np.max(z2))


@DISTURBANCES.register
class RandomDisturbance:
    """Uniform random levels in ``[low, high]`` redrawn every ``hold`` seconds, joined smoothly.

    The paper's ``d = 10 rand(1)`` is a uniform draw in ``[0, 10]``. A fresh draw at every step
    would have an unbounded derivative, which RISE does not allow (its Assumption 3), so here each
    joint draws a new level every ``hold`` [s] and passes from one level to the next along a
    raised cosine: ``d`` stays in ``[low, high]``, takes uniform values at the draw times, and
    ``|ḋ| ≤ π (high - low) / (2 hold)``.
    """

    kind = "random"

    def __init__(self, low: np.ndarray, high: np.ndarray, hold: float, duration: float, seed: int):
        self.low = np.asarray(low, float)
        self.high = np.asarray(high, float)
        self.hold = float(hold)
        count = int(np.ceil(max(duration, 0.0) / self.hold)) + 2
        require(FLOAT * count * self.low.size, f"a random disturbance ({count:.3g} levels)",
                "duration, or raise disturbance.hold")  # fmt: skip
        gen = rng(seed, Stream.DISTURBANCE)
        self._levels = gen.uniform(self.low, self.high, size=(count, self.low.size))

    class Params(Section):
        """The keys of ``[disturbance] kind = "random"``."""

        low: PerJoint | None = key(
            None,
            doc="lower end of the uniform levels; required, or `low_effort_fraction`",
            unit="N m",
        )
        high: PerJoint | None = key(
            None, doc="upper end; required, or `high_effort_fraction`", unit="N m"
        )
        low_effort_fraction: PerJoint | None = key(
            None, doc="`low` as a fraction of each joint's effort", excludes=("low",)
        )
        high_effort_fraction: PerJoint | None = key(
            None, doc="`high` as a fraction of each joint's effort", excludes=("high",)
        )
        hold: Number = key(
            doc="a new level every `hold`, reached along a raised cosine (so `ḋ` is bounded)",
            unit="s",
            gt=0,
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """``low``, ``high`` (or their ``_effort_fraction``) and ``hold`` [s], all required."""
        params = parse(cls.Params, table, rd.source, where)
        got = {"low": _torques(rd, where, params, robot, "low"),
               "high": _torques(rd, where, params, robot, "high")}  # fmt: skip
        for name, value in got.items():
            if value is None:
                rd.fail(f"{where}.{name}", "is required for a random disturbance (or "
                        f"{name}_effort_fraction)")  # fmt: skip
        if np.any(got["low"] > got["high"]):
            rd.fail(f"{where}.low", f"must not exceed high; got {got['low'].tolist()}")
        return {**got, "hold": params.hold}

    @classmethod
    def build(cls, params: dict, run: RunContext) -> RandomDisturbance:
        """Levels for the whole run, drawn from the run's seed."""
        return cls(**params, duration=run.duration, seed=run.seed)

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return self.at(np.array([t]))[0]

    def at(self, times: np.ndarray) -> np.ndarray:
        """``d`` at several times ``(m,)`` [s], ``(m, n)``."""
        k = np.minimum((times // self.hold).astype(int), self._levels.shape[0] - 2)
        frac = np.clip(times / self.hold - k, 0.0, 1.0)
        blend = (0.5 * (1.0 - np.cos(np.pi * frac)))[:, None]
        return self._levels[k] + blend * (self._levels[k + 1] - self._levels[k])

    def joint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ζ1, ζ2)`` per joint, ``(n,)`` each: bounds on ``|d_j|`` [N m], ``|ḋ_j|`` [N m/s]."""
        zeta1 = np.maximum(np.abs(self.low), np.abs(self.high))
        return zeta1, np.pi * (self.high - self.low) / (2.0 * self.hold)

    def joint_rate_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on ``|ḋ_j|`` [N m/s] and ``|d̈_j|`` [N m/s²] per joint, ``(n,)`` each."""
        span = self.high - self.low
        return np.pi * span / (2.0 * self.hold), np.pi**2 * span / (2.0 * self.hold**2)

    def bounds(self) -> tuple[float, float]:
        """``(ζ1, ζ2)``: bounds on ``|d|`` [N m] and ``|ḋ|`` [N m/s] over the joints."""
        z1, z2 = self.joint_bounds()
        return float(np.max(z1)), float(np.max(z2))


@DISTURBANCES.register
@dataclass(frozen=True)
class CustomDisturbance:
    """A user's ``d(t)``; ``zeta1``/``zeta2`` are the bounds it promises (None: not known)."""

    function: Callable[[float], np.ndarray]
    zeta1: float | None = None
    zeta2: float | None = None

    kind = "custom"

    class Params(Section):
        """The keys of ``[disturbance] kind = "custom"`` (a scenario given in Python)."""

        function: Function = key(doc="`t -> d(t)`, (n,) [N m]")

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """``function`` (required), a callable ``t -> d`` from a scenario dict."""
        return {"function": parse(cls.Params, table, rd.source, where).function}

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return np.asarray(self.function(t), float)

    def bounds(self) -> tuple[float | None, float | None]:
        """The bounds given by the user."""
        return self.zeta1, self.zeta2


@DISTURBANCES.register
@dataclass(frozen=True)
class NoDisturbance(NoParameters):
    """``d = 0``."""

    n: int

    kind = "none"

    @classmethod
    def build(cls, params: dict, run: RunContext) -> NoDisturbance:
        """Zeros on the run's joints."""
        return cls(run.n)

    def __call__(self, t: float) -> np.ndarray:
        """Zeros ``(n,)``."""
        return np.zeros(self.n)

    def bounds(self) -> tuple[float, float]:
        """``(0, 0)``."""
        return 0.0, 0.0

    def joint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Zero per joint."""
        return np.zeros(self.n), np.zeros(self.n)

    joint_rate_bounds = joint_bounds


@DISTURBANCES.register
@dataclass(frozen=True)
class SumDisturbance:
    """The sum of several disturbances (e.g. a sinusoid and random levels); bounds add up."""

    parts: tuple

    kind = "sum"

    class Params(Section):
        """The keys of ``[disturbance] kind = "sum"``."""

        parts: tables_of("disturbance") = key(
            doc="the disturbance tables to add (`[[disturbance.parts]]`), each of a kind"
        )

    @classmethod
    def read(cls, rd, where: str, table: dict, robot) -> dict:
        """``parts``: a list of disturbance tables (``[[disturbance.parts]]``)."""
        params = parse(cls.Params, table, rd.source, where)
        return {
            "parts": tuple(
                read_disturbance(rd, f"{where}.parts[{k}]", part, robot)
                for k, part in enumerate(params.parts)
            )
        }

    @classmethod
    def build(cls, params: dict, run: RunContext) -> SumDisturbance:
        """Each part built for the run, a random part drawing from its own seed."""
        return cls(
            tuple(
                make_disturbance(part, run.n, run.duration, run.seed + PART_OFFSET * k)
                for k, part in enumerate(params["parts"])
            )
        )

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return sum(part(t) for part in self.parts)

    def at(self, times: np.ndarray) -> np.ndarray:
        """``d`` at several times ``(m,)`` [s], ``(m, n)``."""
        return sum(
            part.at(times) if hasattr(part, "at") else np.array([part(t) for t in times])
            for part in self.parts
        )

    def _added(self, name: str) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The parts' ``name()`` bounds added per joint (None where a part states none)."""
        bounds = [getattr(p, name)() if hasattr(p, name) else (None, None) for p in self.parts]
        if any(b[0] is None or b[1] is None for b in bounds):
            return None, None
        return sum(b[0] for b in bounds), sum(b[1] for b in bounds)

    def joint_bounds(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The parts' bounds on ``|d_j|`` and ``|ḋ_j|`` added per joint."""
        return self._added("joint_bounds")

    def joint_rate_bounds(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The parts' bounds on ``|ḋ_j|`` and ``|d̈_j|`` added per joint."""
        return self._added("joint_rate_bounds")

    def bounds(self) -> tuple[float | None, float | None]:
        """``(ζ1, ζ2)`` over the joints (None where a part states none)."""
        z1, z2 = self.joint_bounds()
        return (None, None) if z1 is None else (float(np.max(z1)), float(np.max(z2)))


Disturbance = (
    SinusoidalDisturbance | RandomDisturbance | CustomDisturbance | NoDisturbance | SumDisturbance
)


@dataclass(frozen=True)
class DisturbanceSpec:
    """A disturbance as a scenario states it: its ``kind`` and checked ``params``.

    Its class is built from the params; for a sum, ``params["parts"]`` holds the parts' specs.
    """

    kind: str = "none"
    params: dict = field(default_factory=dict)


class DisturbanceShared(schema.Section):
    """The keys of ``[disturbance]`` whatever its kind."""

    kind: str = schema.key(
        "none", doc="the disturbance's kind (a registered kind); the plant gets `τ − d(t)`"
    )


def read_disturbance(rd, where: str, value, robot) -> DisturbanceSpec:
    """The :class:`DisturbanceSpec` of a scenario table ``value`` (kind ``none`` by default)."""
    table = rd.table(where, value)
    stated = {k: table.pop(k) for k in DisturbanceShared.model_fields if k in table}
    shared = schema.parse(DisturbanceShared, stated, rd.source, where)
    kind = rd.choice(f"{where}.kind", shared.kind, DISTURBANCES.names())
    return DisturbanceSpec(kind, DISTURBANCES[kind].read(rd, where, table, robot))


def make_disturbance(spec: DisturbanceSpec, n: int, duration: float, seed: int) -> Disturbance:
    """The disturbance of a spec for one run of ``duration`` [s] (random draws from ``seed``)."""
    return DISTURBANCES.build(spec.kind, spec.params, RunContext(n, duration, seed))
