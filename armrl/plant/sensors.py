"""Sensors and clock as a robot's driver has them: encoders, estimated velocity, a jittery clock.

``[sensors]`` of a scenario puts them between the plant and the controller:

- **Encoders**: each joint's position is read as a whole number of counts (``encoder_counts``
  per revolution of a revolute joint, ``linear_resolution`` [m] per count of a prismatic one).
- **Velocity** is ``"measured"`` (the plant's, exact), or estimated from the encoder readings:
  ``"difference"`` (backward difference over the time between the controller's samples) or
  ``"filtered"`` (that difference through a Butterworth low-pass of order
  ``velocity_filter_order`` at ``velocity_cutoff`` [Hz], designed by SciPy at the nominal rate;
  ``"auto"``, the default, lets the gain design choose it: see :data:`CUTOFFS`).
- **Clock**: sample ``k`` is taken at ``k T + δ_k``, ``δ_k`` uniform in ``±jitter T``; a sample is
  missed with probability ``missed_samples``: the controller does not run and the driver holds the
  last torque.

:class:`Encoder` and :class:`VelocityEstimator` are the same pieces a real loop can use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from armrl.core.schema import Section, defaults_of, key, number
from armrl.core.seeds import Stream, rng
from armrl.robot.model import joint_ranges

VELOCITY_SOURCES = ("measured", "difference", "filtered")
FILTERS = ("butterworth",)
#: [Hz] the cut-offs ``velocity_cutoff = "auto"`` tries on each joint, widest first: the gain
#: design keeps, per joint, the widest whose torque noise fits its effort limit
#: (:func:`armrl.scenario.cutoffs.noise_over`). A wider filter lags less (a light joint tracks
#: better), a narrower one passes less of the encoder's quantisation through the loop's gain (a
#: heavy joint's torque). At a controller rate they do not all fit, :func:`cutoff_candidates`.
CUTOFFS = (400.0, 300.0, 200.0, 150.0, 100.0, 75.0, 50.0)
#: [Hz] the cut-off ``"auto"`` takes where the gains are stated, not designed (at most
#: :func:`widest_cutoff`).
DEFAULT_CUTOFF = 200.0
#: The widest cut-off ``"auto"`` picks, a fraction of the Nyquist frequency (half the controller
#: rate). The bilinear transform maps the Nyquist frequency to an infinite analogue one: near it
#: the digital filter's pole runs to ``z = -1`` (a first-order one alternates in sign) and it
#: hardly filters. 0.8 keeps the prewarping factor ``tan(0.4 π) ≈ 3`` and is the 400 Hz of
#: :data:`CUTOFFS` at 1 kHz.
NYQUIST_MARGIN = 0.8
#: The shortest interval the velocity estimate divides by, a fraction of the nominal period. A
#: driver's clock stamps each sample near ``k T``: two samples closer than half a period are a
#: glitch (a sample read twice, a stamp taken late), and one encoder count over 1 µs would read
#: a thousand times what it reads over a period; floored, it reads at most twice that much.
MIN_INTERVAL = 0.5


def widest_cutoff(rate: float) -> float:
    """[Hz] the widest cut-off ``"auto"`` takes at the controller rate ``rate`` [Hz]."""
    return NYQUIST_MARGIN * 0.5 * rate


def cutoff_candidates(rate: float) -> tuple[float, ...]:
    """[Hz] the cut-offs ``"auto"`` tries at the controller rate ``rate`` [Hz], widest first.

    Those of :data:`CUTOFFS` within :func:`widest_cutoff`; at a rate so low that none is, the
    same ratios down from it.
    """
    limit = widest_cutoff(rate)
    kept = tuple(c for c in CUTOFFS if c <= limit * (1.0 + 1e-12))
    return kept or tuple(limit * c / CUTOFFS[0] for c in CUTOFFS)


_NonNegative = number(ge=0)
_Cutoff = number(gt=0)
_Jitter = number(ge=0, le=0.49)
_Missed = number(ge=0, le=0.5)


class SensorKeys(Section):
    """The keys of ``[sensors]``: encoders, the velocity the controller reads, the clock."""

    encoder_counts: int = key(
        0, ge=0, le=2**40, unit="counts/rev", doc="encoder resolution of revolute joints (0: exact)"
    )
    linear_resolution: _NonNegative = key(
        0.0, unit="m", doc="per count, prismatic joints (0: exact)"
    )
    velocity: Literal[VELOCITY_SOURCES] = key(
        "measured", doc="the plant's velocity, a backward difference, or the difference low-passed"
    )
    velocity_filter: Literal[FILTERS] = key("butterworth", doc='the low-pass of `"filtered"`')
    velocity_filter_order: int = key(1, ge=1, le=4, doc="its order")
    velocity_cutoff: _Cutoff | Literal["auto"] = key(
        "auto",
        unit="Hz",
        doc='the filter\'s cut-off, below half the controller rate; `"auto"` '
        "chooses one per joint with the gains",
    )
    jitter: _Jitter = key(0.0, doc="half-width of the sample-time jitter, a fraction of the period")
    missed_samples: _Missed = key(
        0.0, doc="probability that a sample is missed (the driver holds the torque)"
    )


@dataclass(frozen=True)
@defaults_of(SensorKeys, velocity_cutoff=None)
class SensorSpec:
    """The ``[sensors]`` table, resolved (its defaults are :class:`SensorKeys`').

    Attributes:
        encoder_counts: counts per revolution of a revolute joint's encoder (0: exact positions).
        linear_resolution: [m] per count of a prismatic joint's encoder (0: exact).
        velocity: ``"measured"``, ``"difference"`` or ``"filtered"``.
        velocity_filter: the low-pass of ``"filtered"``: ``"butterworth"``.
        velocity_filter_order: its order (1 to 4).
        velocity_cutoff: its cut-off frequency [Hz], below half the controller rate, or one
            per joint ``(n,)``; None (``"auto"``): chosen per joint with the gains
            (:func:`cutoff_candidates`), and reported.
        jitter: half-width of the sample-time jitter, a fraction of the period, in ``[0, 0.5)``.
        missed_samples: probability that a sample is missed, in ``[0, 0.5]``.
    """

    encoder_counts: int
    linear_resolution: float  # [m]
    velocity: str
    velocity_filter: str
    velocity_filter_order: int
    velocity_cutoff: float | tuple[float, ...] | None  # [Hz]; None: "auto"
    jitter: float
    missed_samples: float

    @property
    def reads_differently(self) -> bool:
        """Whether the controller receives other positions or velocities than the plant's."""
        return bool(self.encoder_counts or self.linear_resolution or self.velocity != "measured")

    @property
    def any(self) -> bool:
        """Whether the sensors differ from exact ones on a perfect clock."""
        return bool(self.reads_differently or self.jitter or self.missed_samples)

    @property
    def auto_cutoff(self) -> bool:
        """Whether the velocity filter's cut-offs are left to the gain design (``"auto"``)."""
        return self.velocity == "filtered" and self.velocity_cutoff is None

    def applied(self) -> dict:
        """What the run applied, for the summary (the filter only where it is used)."""
        out = {k: getattr(self, k) for k in SensorSpec.__dataclass_fields__}
        if isinstance(self.velocity_cutoff, tuple):
            out["velocity_cutoff"] = list(self.velocity_cutoff)
        if self.encoder_counts:
            out["encoder_resolution_rad"] = 2.0 * np.pi / self.encoder_counts
        if self.velocity != "filtered":
            for name in ("velocity_filter", "velocity_filter_order", "velocity_cutoff"):
                out.pop(name)
        return out


class Encoder:
    """Positions read as whole counts: ``round(q / resolution) * resolution``.

    Args:
        resolution: ``(n,)`` [rad or m] per count; 0 reads that joint exactly.
    """

    def __init__(self, resolution: np.ndarray):
        self.resolution = np.asarray(resolution, float)
        self._exact = self.resolution == 0.0
        self._step = np.where(self._exact, 1.0, self.resolution)

    @classmethod
    def of(cls, kinds: tuple[str, ...], counts: int, linear_resolution: float) -> Encoder:
        """The encoders of joints of ``kinds`` (URDF joint types)."""
        angular = 2.0 * np.pi / counts if counts else 0.0
        return cls(np.array([linear_resolution if k == "prismatic" else angular for k in kinds]))

    def read(self, q: np.ndarray) -> np.ndarray:
        """The positions the encoders report for the true ``q`` ``(n,)``."""
        counts = np.round(q / self._step) * self._step
        return np.where(self._exact, q, counts)


class VelocityEstimator:
    """Joint velocity from successive position samples: a backward difference, low-passed or not.

    ``update(t, q)`` takes the sample at ``t`` [s] and returns the estimate ``(n,)``. The
    difference divides by the time since the last sample (a missed sample doubles it), but never
    by less than ``min_interval``; the filter (SciPy's Butterworth design at the nominal period,
    run as second-order sections) smooths it. A sample at or before the last one's time (a clock
    that repeats or steps back) leaves the estimate as it was and is the one the next sample is
    differenced from. A non-finite sample (or time) does not enter: its estimate is NaN, and the
    next finite one continues from the last good sample. The first sample gives zero.

    Args:
        n: joints.
        period: nominal sample period [s].
        kind: ``"difference"`` or ``"filtered"``.
        cutoff: cut-off of the filter [Hz], one for all joints or ``(n,)``.
        order: order of the filter.
        min_interval: [s] the shortest interval the difference divides by; None:
            :data:`MIN_INTERVAL` of ``period``.
    """

    def __init__(self, n: int, period: float, kind: str = "filtered",
                 cutoff: float | np.ndarray = DEFAULT_CUTOFF, order: int = 1,
                 min_interval: float | None = None):  # fmt: skip
        self.kind = kind
        self.min_interval = MIN_INTERVAL * period if min_interval is None else min_interval  # [s]
        self._q = None  # the last good sample
        self._t = 0.0  # [s]
        self._out = np.zeros(n)
        self._sos = None
        if kind == "filtered":
            import scipy.signal  # 0.8 s to import: only where a filter is used

            fs = 1.0 / period
            per_joint = np.broadcast_to(np.asarray(cutoff, float), (n,))
            self._sos = np.stack(  # (sections, 6, n): each joint's second-order sections
                [scipy.signal.butter(order, fc, fs=fs, output="sos") for fc in per_joint], axis=-1
            )
            self._z = np.zeros((self._sos.shape[0], 2, n))  # transposed direct form II state

    def update(self, t: float, q: np.ndarray) -> np.ndarray:
        """The velocity estimate ``(n,)`` [rad/s or m/s] with the sample ``q`` at ``t`` [s]."""
        if not (np.all(np.isfinite(q)) and math.isfinite(t)):
            return np.full_like(self._out, np.nan)
        if self._q is None or not t > self._t:  # the first sample, or a clock gone back
            self._q, self._t = q.copy(), t
            return self._out.copy()
        x = (q - self._q) / max(t - self._t, self.min_interval)
        self._q, self._t = q.copy(), t
        if self._sos is not None:
            for (b0, b1, b2, _, a1, a2), z in zip(self._sos, self._z, strict=True):
                y = b0 * x + z[0]
                z[0] = b1 * x - a1 * y + z[1]
                z[1] = b2 * x - a2 * y
                x = y
        self._out = x
        return x.copy()


def encoder_resolution(spec: SensorSpec, kinds: tuple[str, ...]) -> np.ndarray:
    """Each joint's encoder count ``(n,)`` [rad or m] (0: exact)."""
    return Encoder.of(kinds, spec.encoder_counts, spec.linear_resolution).resolution


MIN_COUNTS_PER_RANGE = 100  # an encoder reads a joint's range in at least this many counts


def coarse_encoders(spec: SensorSpec, robot) -> list[tuple[str, str]]:
    """Encoders coarser than 1/100 of their joint's range: ``(key, problem)`` per joint.

    The range is ``upper - lower`` (for an unbounded joint that of
    :func:`armrl.robot.model.joint_ranges`: a full turn, 1.2 m), in the joint's unit; the list is
    empty where every encoder is fine enough.
    """
    resolution = encoder_resolution(spec, tuple(j.kind for j in robot.joints))
    lo, hi = joint_ranges(robot)
    span = hi - lo
    out = []
    for j in np.nonzero(resolution * MIN_COUNTS_PER_RANGE > span)[0]:
        unit = robot.units[j].position
        key = "linear_resolution" if robot.units[j].prismatic else "encoder_counts"
        out.append(
            (
                key,
                f"joint '{robot.joint_names[j]}' would read its range of {span[j]:.3g} {unit} "
                f"in {span[j] / resolution[j]:.3g} counts of {resolution[j]:.3g} {unit}; give at "
                f"least {MIN_COUNTS_PER_RANGE} counts over the range",
            )
        )
    return out


def velocity_noise(spec: SensorSpec, period: float, resolution: np.ndarray, cutoff=None):
    """The standard deviation of the velocity estimate's quantisation noise ``(n,)`` [rad/s].

    The encoders' rounding error, uniform within half a count (``σ = count / √12``), through
    the difference and the filter (at ``cutoff`` [Hz], one or ``(n,)``, else the spec's). Zero
    where the velocity is measured.
    """
    transfers = velocity_transfers(spec, period, resolution.size, cutoff)
    if transfers is None:
        return np.zeros(resolution.size)
    import scipy.signal  # 0.8 s to import: only where a filter is used

    impulse = np.zeros(4096)
    impulse[0] = 1.0
    gain = np.zeros(resolution.size)
    for j, (b, a) in enumerate(transfers):
        # from positions: the difference (1 - z⁻¹)/T in place of the mean (1 + z⁻¹)/2
        b_position = np.convolve([1.0, -1.0], scipy.signal.deconvolve(b, [0.5, 0.5])[0]) / period
        h = scipy.signal.lfilter(b_position, a, impulse)
        gain[j] = np.sqrt(h @ h)
    return resolution / np.sqrt(12.0) * gain


def velocity_transfers(spec: SensorSpec, period: float, n: int, cutoff=None) -> list | None:
    """Each joint's :func:`velocity_transfer` (``cutoff`` one or ``(n,)``), or None (measured)."""
    if spec.velocity != "filtered":
        return None if spec.velocity == "measured" else [velocity_transfer(spec, period)] * n
    cutoff = cutoff if cutoff is not None else spec.velocity_cutoff
    return [velocity_transfer(spec, period, float(fc)) for fc in np.broadcast_to(cutoff, (n,))]


def velocity_transfer(
    spec: SensorSpec, period: float, cutoff: float | None = None
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(b, a)``: the estimator's transfer from true to estimated velocity, in powers of ``z⁻¹``.

    The backward difference of positions under a torque held over each period is the mean of
    the velocity at both ends, ``(1 + z⁻¹) / 2``; ``"filtered"`` follows it with the
    Butterworth low-pass at ``cutoff`` [Hz] (else the spec's). None where the velocity is
    measured.
    """
    if spec.velocity == "measured":
        return None
    b, a = np.array([0.5, 0.5]), np.array([1.0])
    if spec.velocity == "filtered":
        import scipy.signal  # 0.8 s to import: only where a filter is used

        cutoff = cutoff if cutoff is not None else spec.velocity_cutoff
        fb, fa = scipy.signal.butter(spec.velocity_filter_order, cutoff, fs=1.0 / period)
        b, a = np.convolve(b, fb), np.convolve(a, fa)
    return b, a


def sample_times(period: float, steps: int, jitter: float, seed: int) -> np.ndarray:
    """The instants of samples ``0 … steps`` [s] ``(steps + 1,)``: ``k T`` moved by ``±jitter T``.

    Sample 0 is at 0.
    """
    times = np.arange(steps + 1) * period
    if jitter:
        offsets = rng(seed, Stream.CLOCK).uniform(-jitter, jitter, steps + 1) * period
        offsets[0] = 0.0
        times = times + offsets
    return times


def missed(steps: int, probability: float, seed: int) -> np.ndarray:
    """Which samples are missed ``(steps,)`` (never the first)."""
    out = rng(seed, Stream.MISSED_SAMPLES).random(steps) < probability
    if steps:
        out[0] = False
    return out


class Sensors:
    """The sensors of one run: what the controller receives for the plant's true state."""

    def __init__(self, spec: SensorSpec, kinds: tuple[str, ...], period: float):
        self.spec = spec
        self.encoder = Encoder.of(kinds, spec.encoder_counts, spec.linear_resolution)
        self.velocity = None
        if spec.velocity != "measured":  # a cut-off of "auto" is resolved by now
            # the floor: never above the simulated clock's shortest interval, (1 - 2 jitter) T
            floor = min(MIN_INTERVAL, 1.0 - 2.0 * spec.jitter) * period  # [s]
            self.velocity = VelocityEstimator(
                len(kinds), period, spec.velocity, spec.velocity_cutoff,
                spec.velocity_filter_order, floor,
            )  # fmt: skip

    def measure(self, t: float, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, q̇)`` as the controller receives them at ``t`` [s]."""
        q = self.encoder.read(q)
        if self.velocity is not None:
            dq = self.velocity.update(t, q)
        return q, dq
