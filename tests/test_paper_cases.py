"""The bars of the paper's three cases, on full 150 s runs in the default mode (about 10 s each)."""

import pytest

SETTLE_BAR = {1: 4.0, 2: None, 3: 5.0}  # [s]
LATE_BAR = {1: 0.03, 2: 0.015, 3: 0.021}  # [rad] max |e| of every joint over t >= late_start (5 s)
AFTER_PROBE_BAR = {1: 0.026, 2: 0.013, 3: 0.018}  # [rad] over t >= 100 s, the probe off


@pytest.fixture(params=[1, 2, 3], ids=lambda c: f"case{c}")
def case_run(request, paper_runs):
    return request.param, paper_runs(request.param).summary.to_dict()


def test_learns_the_exact_weights_on_the_stabilizing_branch(case_run):
    case, s = case_run
    assert s["status"] == "ok", s["message"]
    assert s["branch"] == "stabilizing", s["message"]
    assert s["max_weight_error"] <= 1e-3, s["max_weight_error"]
    assert s["duration_s"] == pytest.approx(150.0)


def test_tracking(case_run):
    case, s = case_run
    tr = s["tracking"]
    assert tr["settle_time_s"] is not None, s["message"]
    if SETTLE_BAR[case] is not None:
        assert tr["settle_time_s"] <= SETTLE_BAR[case]
    # per joint, over windows that do not depend on the settle time (README, "Results")
    assert max(tr["max_abs_error_late_rad"]) <= LATE_BAR[case]
    assert max(tr["max_abs_error_after_probe_rad"]) <= AFTER_PROBE_BAR[case]


def test_summary_states_the_warm_start_and_gain_condition(case_run):
    case, s = case_run
    adj = s["initial_weights"]["adjustment"]
    assert adj["policy"] == "u0 = -1 s" and adj["fit_residual"] < 1e-9
    # e-block weights are kept from the random draw, in [-1, 1]
    assert s["initial_weights"]["critic_start"][:3] == pytest.approx(
        s["initial_weights"]["critic_drawn"][:3]
    )
    assert all(-1 <= w <= 1 for w in s["initial_weights"]["critic_drawn"])
    assert s["rise_gain_condition"]["holds"] is False
