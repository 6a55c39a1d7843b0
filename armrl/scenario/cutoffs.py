"""The velocity filter's cut-off on each joint, chosen with the gains.

A wider low-pass on the differenced encoder readings lags less (a light joint tracks better); a
narrower one passes less of the encoders' quantisation through the loop's gain as torque noise
(a heavy joint's torque). With ``[sensors] velocity_cutoff = "auto"`` each joint gets the widest
of :func:`~armrl.plant.sensors.cutoff_candidates` (those below the controller rate's Nyquist
frequency) whose predicted torque noise fits its effort limit, and the gains are designed with those
filters in the loop.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armrl.control.gains import GainDesign
from armrl.plant.sensors import cutoff_candidates, velocity_noise

#: The torque noise's peak over its standard deviation (30 s at 1 kHz: about 4.5).
NOISE_PEAK = 5.0


def noise_over(design: GainDesign, velocity_noise: np.ndarray) -> np.ndarray:
    """What each joint's velocity noise adds to the torque noise of joints it does not fit.

    The torque noise of joint ``j`` is ``σ_j² = Σ_i K_ji² ν_i²`` for the velocity noise ``ν``
    ``(n,)`` [rad/s] and the loop's gain ``K`` (``c |M| / T`` at the largest ``|M_ji|`` over the
    workspace, scheduled; else the constant diagonal). At :data:`NOISE_PEAK` standard
    deviations it must stay within what the effort limit leaves beside the torque the reference
    needs (a bound with the model error and the disturbance in it).

    Returns:
        ``(n, n)``: row ``j``, the terms ``K_ji² ν_i²`` where joint ``j`` does not fit, else 0.
    """
    joints = design.joints
    if design.schedule is not None:
        gain = design.schedule / design.period * design.inertia_abs_max
    else:
        gain = np.diag(design.ks + 1.0)
    terms = gain**2 * np.asarray(velocity_noise) ** 2  # (n, n)
    headroom = np.array([j.effort - j.torque_needed for j in joints])
    over = NOISE_PEAK * np.sqrt(terms.sum(axis=1)) > headroom
    return np.where(over[:, None], terms, 0.0)


def with_cutoffs(designed, sensors, period: float, resolution: np.ndarray):
    """The design with, on each joint, the widest cut-off whose torque noise fits.

    The cut-offs are :func:`~armrl.plant.sensors.cutoff_candidates` at the rate ``1 / period``
    (``period`` [s]), the test :func:`noise_over`;
    a joint where none fits gets the narrowest. Every joint starts at the widest; where a joint's
    torque noise does not fit, the joint that contributes most to it steps down, and the gains
    are designed again (the loop's gain depends on every joint's filter), until all fit.
    """
    candidates = np.array(cutoff_candidates(1.0 / period))  # [Hz]
    last = candidates.size - 1
    step = np.zeros(resolution.size, dtype=int)  # index into candidates per joint
    while True:
        cutoff = candidates[step]
        gains = designed(cutoff)
        shares = noise_over(gains, velocity_noise(sensors, period, resolution, cutoff))
        shares[:, step == last] = 0.0  # those cannot step down
        worst = np.unique(np.argmax(shares[shares.any(axis=1)], axis=1))
        if worst.size == 0:
            return dataclasses.replace(gains, velocity_cutoff=tuple(float(c) for c in cutoff))
        step[worst] += 1
