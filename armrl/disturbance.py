"""External disturbances ``d(t)`` acting on the plant (the controller never sees them).

Each disturbance gives ``d(t)`` ``(n,)`` [N m] and the bounds ``ζ1 ≥ |d|`` and ``ζ2 ≥ |ḋ|`` that the
RISE gain condition (27) is checked against.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """``d = amplitude ⊙ sin(frequency ⊙ t + phase) + offset``, per joint.

    Units: amplitude and offset [N m], frequency [rad/s], phase [rad].
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return self.amplitude * np.sin(self.frequency * t + self.phase) + self.offset

    def at(self, times: np.ndarray) -> np.ndarray:
        """``d`` at several times ``(m,)`` [s], ``(m, n)``."""
        return (
            self.amplitude * np.sin(np.multiply.outer(times, self.frequency) + self.phase)
            + self.offset
        )

    def bounds(self) -> tuple[float, float]:
        """``(ζ1, ζ2)``: bounds on ``|d|`` [N m] and ``|ḋ|`` [N m/s]."""
        a = np.abs(self.amplitude)
        return float(np.max(a + np.abs(self.offset))), float(np.max(a * np.abs(self.frequency)))


class RandomDisturbance:
    """Uniform random levels in ``[low, high]`` redrawn every ``hold`` seconds, joined smoothly.

    The paper's ``d = 10 rand(1)`` is a uniform draw in ``[0, 10]``. A fresh draw at every step
    would have an unbounded derivative, which RISE does not allow (its Assumption 3), so here each
    joint draws a new level every ``hold`` [s] and passes from one level to the next along a
    raised cosine: ``d`` stays in ``[low, high]``, takes uniform values at the draw times, and
    ``|ḋ| ≤ π (high - low) / (2 hold)``.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, hold: float, duration: float, seed: int):
        self.low = np.asarray(low, float)
        self.high = np.asarray(high, float)
        self.hold = float(hold)
        count = int(np.ceil(max(duration, 0.0) / self.hold)) + 2
        rng = np.random.default_rng([seed, 11])
        self._levels = rng.uniform(self.low, self.high, size=(count, self.low.size))

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return self.at(np.array([t]))[0]

    def at(self, times: np.ndarray) -> np.ndarray:
        """``d`` at several times ``(m,)`` [s], ``(m, n)``."""
        k = np.minimum((times // self.hold).astype(int), self._levels.shape[0] - 2)
        frac = np.clip(times / self.hold - k, 0.0, 1.0)
        blend = (0.5 * (1.0 - np.cos(np.pi * frac)))[:, None]
        return self._levels[k] + blend * (self._levels[k + 1] - self._levels[k])

    def bounds(self) -> tuple[float, float]:
        """``(ζ1, ζ2)``: bounds on ``|d|`` [N m] and ``|ḋ|`` [N m/s]."""
        zeta1 = float(np.max(np.maximum(np.abs(self.low), np.abs(self.high))))
        zeta2 = float(np.max(np.pi * (self.high - self.low) / (2.0 * self.hold)))
        return zeta1, zeta2


@dataclass(frozen=True)
class CustomDisturbance:
    """A user's ``d(t)``; ``zeta1``/``zeta2`` are the bounds it promises (None: not known)."""

    function: Callable[[float], np.ndarray]
    zeta1: float | None = None
    zeta2: float | None = None

    def __call__(self, t: float) -> np.ndarray:
        """``d(t)``, ``(n,)`` [N m]."""
        return np.asarray(self.function(t), float)

    def bounds(self) -> tuple[float | None, float | None]:
        """The bounds given by the user."""
        return self.zeta1, self.zeta2


@dataclass(frozen=True)
class NoDisturbance:
    """``d = 0``."""

    n: int

    def __call__(self, t: float) -> np.ndarray:
        """Zeros ``(n,)``."""
        return np.zeros(self.n)

    def bounds(self) -> tuple[float, float]:
        """``(0, 0)``."""
        return 0.0, 0.0


Disturbance = SinusoidalDisturbance | RandomDisturbance | CustomDisturbance | NoDisturbance
