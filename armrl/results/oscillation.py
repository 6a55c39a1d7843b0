"""Whether a run ends in a sustained oscillation, measured at the controller rate.

A sampled loop can settle into a limit cycle at tens to hundreds of hertz while the position
error stays below a milliradian; a log at 100 Hz aliases it away. The figures here come from the
per-step logs (:class:`~armrl.results.result.RunLog`'s ``e``, ``s``, ``tau``) over the end of
the run, the last :data:`WINDOW` (at most its last half, and not measured where that is shorter
than :data:`SHORTEST`), each signal high-passed above :data:`HIGH_PASS`:

- the velocity error ``ė = s - λ1 e``: its RMS per joint, an oscillation above
  :data:`VELOCITY_RMS`;
- the torque: the amplitude of the sinusoid carrying its strongest spectral line (the power
  within two bins of the peak of a Hann-windowed spectrum), per joint over the joint's effort
  scale (:meth:`armrl.robot.model.Robot.effort_scale`), an oscillation above
  :data:`TORQUE_LINE`;

each only where the signal's strongest line holds at least :data:`TONAL_SHARE` of its
high-passed power (a tone, not the broadband noise that sensors put on the torque and, through
it, on the motion) and its RMS over the window's second half is at least :data:`SUSTAINED` of
that over the first (a cycle that lasts, not the end of a start's transient).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt

WINDOW = 1.0  # [s] the end of the run that is measured (at most its last half) ...
SHORTEST = 0.5  # [s] ... and no less: a shorter run is too short to tell a transient from a cycle
HIGH_PASS = 10.0  # [Hz] cut-off of the high-pass filter (4th-order Butterworth, zero phase)
VELOCITY_RMS = 0.01  # [rad/s, or m/s for a prismatic joint] high-passed velocity error RMS
TORQUE_LINE = 0.01  # [fraction of effort] amplitude of the torque's strongest line
TONAL_SHARE = 0.25  # share of a signal's high-passed power in its strongest line: a tone
SUSTAINED = 0.5  # second half of the window's RMS over the first's: a cycle, not a dying transient
_LOBE = 2  # [bins] either side of a Hann spectrum's peak that belong to its line


def _high_pass(x: np.ndarray, period: float) -> np.ndarray:
    """``x`` ``(K, n)`` above :data:`HIGH_PASS` (zero phase), its mean only where too slow.

    A controller rate whose Nyquist frequency is not well above the cut-off is left unfiltered.
    """
    if HIGH_PASS >= 0.45 / period:
        return x - x.mean(axis=0)
    sos = butter(4, HIGH_PASS, btype="highpass", fs=1.0 / period, output="sos")
    return sosfiltfilt(sos, x, axis=0)


def _sustain(x: np.ndarray) -> np.ndarray:
    """Per column of ``x`` ``(K, n)``: its RMS over the second half over that over the first."""
    half = x.shape[0] // 2
    first = np.sqrt(np.mean(x[:half] ** 2, axis=0))
    second = np.sqrt(np.mean(x[half:] ** 2, axis=0))
    return second / np.maximum(first, 1e-300)


def _strongest_line(x: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per column of ``x`` ``(K, n)``: its strongest line's amplitude, frequency [Hz] and share.

    The line is the power within :data:`_LOBE` bins of the peak of the Hann-windowed spectrum;
    its amplitude that of the sinusoid of that power, its share that of the signal's power.
    """
    x = x - x.mean(axis=0)
    window = np.hanning(x.shape[0])[:, None]
    power = np.abs(np.fft.rfft(x * window, axis=0)) ** 2
    power[0] = 0.0
    total = power.sum(axis=0)
    peak = np.argmax(power, axis=0)
    share = np.zeros(x.shape[1])
    for j, k in enumerate(peak):
        lobe = power[max(k - _LOBE, 0) : k + _LOBE + 1, j].sum()
        share[j] = lobe / total[j] if total[j] > 0 else 0.0
    rms = np.sqrt(np.mean(x**2, axis=0))
    frequency = np.fft.rfftfreq(x.shape[0], period)[peak]
    return np.sqrt(2.0 * share) * rms, frequency, share


def _line_figures(x: np.ndarray, period: float) -> tuple[np.ndarray, ...]:
    """Per column of ``x`` ``(2K, n)``: the figures of its last ``K`` samples, high-passed.

    Their RMS, their strongest line's amplitude, frequency [Hz] and share, and the second
    half's RMS over the first's.
    """
    count = x.shape[0] // 2
    high = _high_pass(x, period)[-count:]
    line, hz, share = _strongest_line(high, period)
    return np.sqrt(np.mean(high**2, axis=0)), line, hz, share, _sustain(high)


def oscillation_report(
    velocity_error: np.ndarray, tau: np.ndarray, period: float, effort_scale: np.ndarray, names
) -> dict | None:
    """The figures of the module's docstring, and the joints that oscillate.

    Args:
        velocity_error: the per-step ``ė = s - λ1 e`` ``(K, n)`` [rad/s or m/s].
        tau: the per-step torque ``(K, n)`` [N m or N].
        period: the controller's period [s].
        effort_scale: each joint's effort scale ``(n,)`` [N m or N].
        names: the joints' names ``(n,)``.

    Returns ``window_s`` (the window measured [s]), per joint ``velocity_error_rms`` [rad/s or
    m/s], ``velocity_error_hz`` and ``velocity_error_share`` (its strongest line and that
    line's share of its power), ``velocity_error_sustain`` (its RMS over the window's second
    half over that over the first), ``torque_line`` (over the effort scale), ``torque_line_hz``,
    ``torque_line_share`` and ``torque_sustain``, the thresholds, and ``oscillating`` (the
    joints that oscillate, by name); None where the window is shorter than :data:`SHORTEST` or
    not finite.
    """
    steps = velocity_error.shape[0]
    count = min(int(round(WINDOW / period)), steps // 2)
    recent = slice(steps - 2 * count, steps)  # the window, after as long a lead-in
    dv, tau = velocity_error[recent], tau[recent]
    if count * period < SHORTEST - 1e-9 or not np.all(np.isfinite(dv) & np.isfinite(tau)):
        return None
    dv_rms, _, dv_hz, dv_share, dv_sustain = _line_figures(dv, period)
    _, line, hz, share, torque_sustain = _line_figures(tau, period)
    line = line / np.asarray(effort_scale, float)
    moving = (dv_rms > VELOCITY_RMS) & (dv_share >= TONAL_SHARE) & (dv_sustain >= SUSTAINED)
    pushed = (line > TORQUE_LINE) & (share >= TONAL_SHARE) & (torque_sustain >= SUSTAINED)
    figures = {"velocity_error_rms": dv_rms, "velocity_error_hz": dv_hz,
               "velocity_error_share": dv_share, "velocity_error_sustain": dv_sustain,
               "torque_line": line, "torque_line_hz": hz, "torque_line_share": share,
               "torque_sustain": torque_sustain}  # fmt: skip
    return {
        "window_s": count * period,
        **{key: [float(v) for v in value] for key, value in figures.items()},
        "velocity_error_rms_limit": VELOCITY_RMS,
        "torque_line_limit": TORQUE_LINE,
        "tonal_share": TONAL_SHARE,
        "sustained": SUSTAINED,
        "oscillating": [names[j] for j in np.nonzero(moving | pushed)[0]],
    }
