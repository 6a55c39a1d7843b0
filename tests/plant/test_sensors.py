"""The velocity estimate at any controller rate, and on a clock that glitches."""

import copy

import numpy as np
import pytest
from conftest import SCENARIOS, learning_only_unconverged, run_cli

import armrl
from armrl.plant.sensors import (
    NYQUIST_MARGIN,
    Sensors,
    SensorSpec,
    VelocityEstimator,
    cutoff_candidates,
)

T = 0.001  # [s]
COUNT = 2.0 * np.pi / 131072  # [rad] one count of a 17-bit encoder


@pytest.mark.parametrize("rate", [100.0, 250.0, 500.0, 800.0, 1000.0, 2000.0])
def test_auto_candidates_stay_below_the_nyquist_frequency_with_margin(rate):
    candidates = cutoff_candidates(rate)  # [Hz]
    assert candidates and max(candidates) <= NYQUIST_MARGIN * 0.5 * rate * (1 + 1e-12)
    assert list(candidates) == sorted(candidates, reverse=True)


def _at_rate(name, rate, **changes):
    base = armrl.load_scenario(SCENARIOS / name, robot=changes.pop("robot", None))
    table = copy.deepcopy(base.table)
    table["simulation"].update(controller_rate=rate, **changes)
    return armrl.scenario_from_dict(table, base.source)


@pytest.mark.parametrize("rate, log_rate", [(500.0, 100.0), (250.0, 50.0)])
def test_auto_cut_offs_are_designed_and_run_at_a_low_controller_rate(rate, log_rate):
    sc = _at_rate("track_real_loop.toml", rate, log_rate=log_rate, robot="ur5")
    cutoff = np.array(sc.sensors.velocity_cutoff)
    assert cutoff.shape == (6,) and np.all(cutoff <= NYQUIST_MARGIN * 0.5 * rate)
    table = copy.deepcopy(sc.table)
    table["duration"] = 0.5
    table.pop("expect")  # the file's bounds are for its 30 s
    r = armrl.simulate(armrl.scenario_from_dict(table, sc.source), progress=False)
    assert learning_only_unconverged(r.summary), r.summary.status_reasons  # in 0.5 s


def test_auto_cut_off_with_stated_gains_stays_below_the_nyquist_frequency():
    base = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.5)
    table = copy.deepcopy(base.table)
    table["simulation"].update(controller_rate=250.0, log_rate=50.0)
    table["sensors"] = {"encoder_counts": 131072, "velocity": "filtered"}
    sc = armrl.scenario_from_dict(table, base.source)
    assert sc.sensors.velocity_cutoff <= NYQUIST_MARGIN * 125.0
    s = armrl.simulate(sc, progress=False).summary
    assert learning_only_unconverged(s), s.status_reasons  # in 0.5 s


def test_a_stated_cut_off_at_the_nyquist_frequency_is_refused_in_one_line(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        f'extends = "{SCENARIOS / "track_real_loop.toml"}"\n'
        "[simulation]\ncontroller_rate = 500.0\n[sensors]\nvelocity_cutoff = 250.0\n"
    )
    out = tmp_path / "out"
    done = run_cli("run", path, "--out", out, "--no-figures", "--no-html")
    assert done.returncode == 2
    line = done.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    for words in ("sensors.velocity_cutoff", "250 Hz", "half the controller rate", "auto",
                  "simulation.controller_rate"):  # fmt: skip
        assert words in line, line
    assert not out.exists()


@pytest.mark.parametrize("kind", ["difference", "filtered"])
def test_one_count_a_microsecond_after_a_sample_is_no_spike(kind):
    est = VelocityEstimator(1, T, kind, cutoff=200.0, order=1)
    for k in range(50):  # at rest
        assert est.update(k * T, np.zeros(1))[0] == 0.0
    spike = est.update(49 * T + 1e-6, np.array([COUNT]))  # the next count, 1 µs later
    # over half a period at least: twice what a count reads over a period, at most
    assert abs(spike[0]) <= 2.0 * COUNT / T
    assert est.min_interval == pytest.approx(0.5 * T)


@pytest.mark.parametrize("kind", ["difference", "filtered"])
def test_a_clock_that_repeats_or_goes_back_holds_the_estimate(kind):
    est = VelocityEstimator(1, T, kind, cutoff=200.0, order=1)
    v = 0.3  # [rad/s]
    for k in range(200):
        last = est.update(k * T, np.array([v * k * T]))
    assert last[0] == pytest.approx(v, rel=1e-6)
    t = 199 * T
    held = est.update(t, np.array([v * t + COUNT]))  # the same time again, one count on
    assert held[0] == last[0]
    held = est.update(t - 0.3 * T, np.array([v * t + COUNT]))  # a stamp 0.3 periods back
    assert held[0] == last[0]
    # then a sample 1 µs after the stamp that went back: no spike either
    assert abs(est.update(t - 0.3 * T + 1e-6, np.array([v * t + 2 * COUNT]))[0]) <= 2 * v
    assert np.isnan(est.update(float("nan"), np.array([v * t]))[0])  # a time that is no time
    for k in range(200, 400):  # and the estimate follows the ramp again
        out = est.update(k * T, np.array([v * k * T]))
    assert out[0] == pytest.approx(v, rel=1e-6)


def test_the_floor_never_cuts_an_interval_the_simulated_clock_makes():
    kinds = ("revolute",)
    for jitter, floor in [(0.0, 0.5), (0.1, 0.5), (0.3, 0.4), (0.45, 0.1)]:
        spec = SensorSpec(encoder_counts=131072, velocity="difference", jitter=jitter)
        est = Sensors(spec, kinds, T).velocity
        assert est.min_interval == pytest.approx(floor * T)
        assert est.min_interval <= (1.0 - 2.0 * jitter) * T + 1e-15
