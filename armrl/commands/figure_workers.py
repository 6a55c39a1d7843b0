"""Worker processes that draw a run's figures and playback, started before the run simulates.

``armrl run`` starts them first: while the run simulates they load matplotlib and Meshcat on the
other core, and once it is done they draw (the figures in two halves, the playback page) while
the command writes the rest of the run folder.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path


def _load() -> None:
    os.nice(10)  # while the run simulates, it comes first
    import armrl.results.plots
    import armrl.viz.playback  # noqa: F401


def _ready() -> None:
    """A job that makes a worker start (and load) now."""


def _figures(names: list[str], result, folder: Path) -> list[Path]:
    from armrl.results.plots import save_figure

    return [save_figure(name, result, folder) for name in names]


def _playback(robot, result, title: str, path: Path) -> str | None:
    """Write the playback page; a one-line note where the robot's meshes cannot be loaded."""
    from armrl.viz.playback import PlaybackUnavailable, playback_html

    task = result.summary.task_space
    try:
        html = playback_html(robot, result.t, result.q, result.q_ref, title=title,
                             frame=None if task is None else task.frame)  # fmt: skip
    except PlaybackUnavailable as exc:
        return f"  playback not available: {exc}"
    path.write_text(html, encoding="utf-8")
    return None


class FigureWorkers:
    """A pool of ``workers`` processes for the figures and the playback page.

    The figures are those of :data:`armrl.results.plots.FIGURES`.

    Use as a context manager; :meth:`figures` and :meth:`playback` submit, :meth:`wait`
    returns the playback's note (None where there is none) and raises what a worker raised.
    """

    def __init__(self, workers: int = 2):
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        self._pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_load)
        for _ in range(workers):
            self._pool.submit(_ready)
        self._jobs: list[Future] = []
        self._note: Future | None = None

    def playback(self, robot, result, title: str, path: Path) -> None:
        """Submit the playback page of ``result`` on ``robot`` into ``path``."""
        self._note = self._pool.submit(_playback, robot, result, title, path)

    def figures(self, result, folder: Path) -> None:
        """Submit every figure of ``result`` into ``folder`` (PNG), in two halves."""
        from armrl.results.plots import figure_names

        folder.mkdir(parents=True, exist_ok=True)
        names = figure_names(result)
        for half in (names[::2], names[1::2]):
            self._jobs.append(self._pool.submit(_figures, half, result, folder))

    def wait(self) -> str | None:
        """Wait for what was submitted; the playback's note, if any."""
        jobs, self._jobs = self._jobs, []
        for job in jobs:
            job.result()
        note, self._note = self._note, None
        return None if note is None else note.result()

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
