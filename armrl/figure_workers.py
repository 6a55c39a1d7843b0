"""Worker processes that draw a run's figures, started before the run so that it pays no wait.

``armrl run`` starts them first: while the run simulates they load matplotlib on the other core,
and once it is done they draw the figures (one job each) while the command writes the rest of the
run folder and builds the playback.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path


def _load() -> None:
    import armrl.plots  # noqa: F401  (matplotlib, loaded once per worker)


def _ready() -> None:
    """A job that makes a worker start (and load) now."""


class FigureWorkers:
    """A pool of ``workers`` processes drawing :data:`armrl.plots.FIGURES`.

    Use as a context manager; :meth:`draw` submits the figures of a result, :meth:`wait`
    returns their paths (and raises what a worker raised).
    """

    def __init__(self, workers: int = 2):
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        self._pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_load)
        for _ in range(workers):
            self._pool.submit(_ready)
        self._jobs: list[Future] = []

    def draw(self, result, folder: Path) -> None:
        """Submit every figure of ``result`` into ``folder`` (PNG)."""
        from armrl.plots import FIGURES, save_figure

        folder.mkdir(parents=True, exist_ok=True)
        self._jobs += [self._pool.submit(save_figure, name, result, folder) for name in FIGURES]

    def wait(self) -> list[Path]:
        """The paths of the figures submitted, once drawn."""
        jobs, self._jobs = self._jobs, []
        return [job.result() for job in jobs]

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
