"""A run's folder: what ``armrl run`` writes, and the same from Python (:func:`save_run`).

The folder holds ``summary.json`` and ``result.npz``, ``scenario.toml`` (with
``reference.npz`` where the reference is a Python function, sampled: :mod:`armrl.scenario.sampled`),
``table1.md`` where the controller learned, and unless left out the figures (``figures/*.png``)
and the playback page (``playback.html``). ``armrl run DIR/scenario.toml`` runs it again.
"""

from __future__ import annotations

from pathlib import Path

from armrl.results.result import Result, save_result, table1
from armrl.results.run_folder import write_folder
from armrl.scenario import SCENARIO_FILE, Scenario, write_scenario


def write_run_files(scenario: Scenario, result: Result, folder: Path) -> None:
    """Write the run's results, its scenario file and (a learning run's) Table 1 into ``folder``.

    Raises:
        ScenarioError: the scenario holds a value a file cannot (a Python function other than
            the reference, an object).
    """
    write_scenario(scenario, folder / SCENARIO_FILE)  # first: it is what may refuse
    save_result(result, folder)
    if result.summary.learning is not None:  # a controller that learns: its weights
        (folder / "table1.md").write_text(table1(result), encoding="utf-8")


def save_run(
    scenario: Scenario, result: Result, out: str | Path, *, figures: bool = True,
    playback: bool = True,
) -> str | None:  # fmt: skip
    """Write the run folder ``out`` of ``result`` (of ``scenario``), as ``armrl run`` does.

    The folder is written beside ``out`` and put in its place whole: a folder armrl wrote is
    replaced, any other refused; where something cannot be written, nothing is.

    Args:
        scenario: the scenario that ran.
        result: what :func:`armrl.simulate` returned for it.
        out: the folder.
        figures: draw ``figures/*.png``.
        playback: write ``playback.html``.

    Returns:
        A one-line note where the playback page cannot be drawn (the robot's meshes missing),
        else None.

    Raises:
        ArmrlError: ``out`` is a file or a folder armrl did not write; the scenario holds a value
            a file cannot.
    """
    notes = []

    def fill(folder: Path) -> None:
        write_run_files(scenario, result, folder)
        if figures:
            from armrl.results.plots import save_figures

            save_figures(result, folder / "figures")
        if playback:
            from armrl.viz.playback import PlaybackUnavailable, playback_html

            try:
                html = playback_html(scenario.model, result.t, result.q, result.q_ref,
                                     title=scenario.name)  # fmt: skip
            except PlaybackUnavailable as exc:
                notes.append(f"playback not available: {exc}")
            else:
                (folder / "playback.html").write_text(html, encoding="utf-8")

    write_folder(Path(out), fill)
    return notes[0] if notes else None
