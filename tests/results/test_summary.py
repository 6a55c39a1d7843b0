"""The typed summary: its keys are the documentation's, and it goes to JSON and back unchanged."""

import dataclasses
import json
import re

import pytest
from conftest import ROOT, SCENARIOS

import armrl
from armrl.results.summary import Summary, Tracking, summary_keys

# the run folder's page of the documentation (moved there from the README)
SUMMARY_PAGE = (ROOT / "docs" / "reference" / "summary.md").read_text(encoding="utf-8")


def _between(start: str, end: str) -> str:
    return SUMMARY_PAGE[SUMMARY_PAGE.index(start) : SUMMARY_PAGE.index(end)]


def test_the_docs_list_every_summary_key_in_order():
    listed = re.findall(
        r"`([^`]+)`", _between("<!-- summary keys -->", "<!-- end summary keys -->")
    )
    assert listed == list(summary_keys())


def test_the_docs_describe_every_tracking_key():
    bullet = _between("- `tracking` —", "- `scenario.toml` —")
    described = set(re.findall(r"`([^`]+)`", bullet))
    assert {f.name for f in dataclasses.fields(Tracking)} <= described


class Damper:  # a controller that does not learn
    def step(self, t, q, dq):
        return -20.0 * dq


@pytest.fixture(scope="module")
def runs():
    sc = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=1.0)
    diverging = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=5.0, mode="paper",
                                    seed=4242)  # fmt: skip
    bare = armrl.build_controller(diverging)
    bare.watchdog = None  # without it the paper mode's weights go non-finite on this seed
    return {
        "learning": armrl.simulate(sc, progress=False),
        "damper": armrl.simulate(sc, controller=Damper(), progress=False),
        "diverged": armrl.simulate(diverging, controller=bare, progress=False),
    }


@pytest.mark.parametrize("kind", ["learning", "damper", "diverged"])
def test_a_summary_goes_to_json_and_back(runs, kind, tmp_path):
    summary = runs[kind].summary
    data = summary.to_dict()
    assert tuple(data) == summary_keys()
    path = tmp_path / "summary.json"
    path.write_bytes(summary.to_json())
    again = Summary.load(path)
    assert json.loads(again.to_json()) == json.loads(summary.to_json())
    assert again.tracking == Tracking(**json.loads(path.read_text())["tracking"])


def test_the_learning_part_is_there_only_for_a_learning_controller(runs):
    learned = runs["learning"].summary
    assert learned.learning is not None and learned.learning.branch in (
        "stabilizing",
        "anti-stabilizing",
        "unknown",
    )
    plain = runs["damper"].summary
    assert plain.learning is None and plain.controller == "Damper"
    assert all(plain.to_dict()[k] is None for k in ("critic_weights", "branch", "basis"))
    assert runs["diverged"].summary.status == "diverged" and not runs["diverged"].success
    with pytest.raises(dataclasses.FrozenInstanceError):
        learned.status = "ok"
