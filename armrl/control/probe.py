"""The exploration signal: a seeded sum of sinusoids added to the actor's input for a while."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.core.seeds import Stream, rng


@dataclass(frozen=True)
class ProbeConfig:
    """A sum of sinusoids on every joint, switched off at ``until``.

    Attributes:
        amplitude: amplitude of each sinusoid [N m].
        frequencies: angular frequencies ``(m,)`` [rad/s].
        until: time after which the probe is zero [s].
    """

    amplitude: float
    frequencies: tuple[float, ...]
    until: float


class Probe:
    """``p_j(t) = amplitude Σ_k sin(ω_k t + φ_jk)`` for ``t < until``; phases from ``seed``.

    The controller's compiled step evaluates it from :attr:`frequencies` and :attr:`phases`.
    """

    def __init__(self, config: ProbeConfig, n: int, seed: int):
        self.config = config
        self.frequencies = np.asarray(config.frequencies, float)  # (m,) [rad/s]
        self.phases = rng(seed, Stream.PROBE).uniform(0, 2 * np.pi, (n, self.frequencies.size))
