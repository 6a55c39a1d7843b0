"""Playback: the self-contained HTML of a run, in a real browser; live viewers on 127.0.0.1."""

import re

import numpy as np
import pytest
from browser import MESH_COUNT_JS, open_page, require_chromium
from conftest import SCENARIOS, run_cli

import armrl
from armrl.viz.playback import PlaybackUnavailable, playback_html, resample


@pytest.fixture(scope="module")
def case1_html(tmp_path_factory, paper_runs):
    result = paper_runs(1)
    html = playback_html(
        armrl.load_robot("paper_arm"), result.t, result.q, result.q_ref, title="paper_case1"
    )
    path = tmp_path_factory.mktemp("playback") / "playback.html"
    path.write_text(html, encoding="utf-8")
    return path


def test_playback_of_a_150_s_run_is_under_5_mb(case1_html):
    assert case1_html.stat().st_size < 5_000_000


def test_resampled_at_30_frames_per_second():
    t = np.arange(0, 10, 0.01)
    frames = resample(t, np.zeros((t.size, 2)), np.zeros((t.size, 2)))
    assert frames.t.size == 300 and np.allclose(np.diff(frames.t), 1 / 30, atol=0.01)


@pytest.mark.browser
def test_playback_draws_the_robot_and_it_moves(case1_html):
    require_chromium()
    from playwright.sync_api import sync_playwright

    requests = []
    with sync_playwright() as pw:
        browser, page = open_page(pw, case1_html, requests)
        try:
            # the paper arm's four visuals (base, two links, tool), for the robot and
            # for the reference's ghost
            assert page.evaluate(MESH_COUNT_JS) == 8
            page.wait_for_timeout(300)
            first = page.screenshot()
            page.wait_for_timeout(2000)
            second = page.screenshot()
            assert first != second
        finally:
            browser.close()
    fetched = [url for url in requests if not url.startswith(("file://", "data:", "blob:"))]
    assert requests and not fetched, fetched  # the page is self-contained: nothing fetched


def test_missing_meshes_keep_the_results_and_say_why_in_one_line(tmp_path):
    urdf = (SCENARIOS.parent / "robots" / "paper_arm.urdf").read_text()
    urdf = urdf.replace(
        '<geometry><sphere radius="0.09"/></geometry>',
        '<geometry><mesh filename="meshes/gone.stl"/></geometry>',
    )
    (tmp_path / "arm.urdf").write_text(urdf)
    with pytest.raises(PlaybackUnavailable):
        playback_html(
            armrl.load_robot(tmp_path / "arm.urdf"), np.zeros(1), np.zeros((1, 2)), np.zeros((1, 2))
        )
    scenario = (SCENARIOS / "paper_case1.toml").read_text()
    (tmp_path / "s.toml").write_text(scenario.replace('"../robots/paper_arm.urdf"', '"arm.urdf"'))
    out = tmp_path / "out"
    proc = run_cli("run", tmp_path / "s.toml", "--out", out, "--duration", "0.5", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    notes = [line for line in proc.stdout.splitlines() if "playback not available" in line]
    assert len(notes) == 1 and "gone.stl" in notes[0]
    assert (out / "summary.json").exists() and (out / "result.npz").exists()
    assert not (out / "playback.html").exists()


def test_no_html_writes_no_html(tmp_path):
    out = tmp_path / "out"
    proc = run_cli(
        "run",
        SCENARIOS / "paper_case1.toml",
        "--out",
        out,
        "--duration",
        "0.5",
        "--no-html",
        "--no-figures",
    )
    assert proc.returncode == 0, proc.stderr
    assert (out / "summary.json").exists() and not list(out.rglob("*.html"))


def test_run_live_then_play_on_loopback(tmp_path):
    out = tmp_path / "out"
    run = run_cli(
        "run",
        SCENARIOS / "paper_case1.toml",
        "--out",
        out,
        "--duration",
        "1",
        "--live",
        "--no-figures",
        "--no-html",
    )
    assert run.returncode == 0, run.stderr
    assert re.search(r"live viewer: http://127\.0\.0\.1:\d+/static/", run.stdout), run.stdout
    play = run_cli("play", out, "--speed", "20")
    assert play.returncode == 0, play.stderr
    assert re.search(r"live viewer: http://127\.0\.0\.1:\d+/static/", play.stdout)


def test_play_rejects_a_folder_that_is_not_a_run(tmp_path):
    proc = run_cli("play", tmp_path)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "not a run folder" in proc.stderr
