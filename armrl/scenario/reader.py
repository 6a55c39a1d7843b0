"""Checked reads of scenario values: each failure names the source, the key path and the value.

Every reader raises :class:`~armrl.core.errors.ScenarioError`; the kinds of a registry
(:mod:`armrl.core.kinds`) read their tables with one.
"""

from __future__ import annotations

import math

import numpy as np

from armrl.core.errors import ScenarioError


class Table(dict):
    """A scenario table that remembers every key a reader asked it about.

    The keys asked (``in``, ``get``, ``pop``, ``[]``, present or not) are the keys the table's
    readers know: an unknown key's message lists them (:meth:`Reader.leftovers`), so the hint
    is the readers' own key set. A copy (:meth:`Reader.table` of it) keeps what was asked.
    """

    def __init__(self, value=(), asked=()):
        super().__init__(value)
        self.asked = set(asked) | set(getattr(value, "asked", ()))

    def __contains__(self, key) -> bool:
        self.asked.add(key)
        return super().__contains__(key)

    def __getitem__(self, key):
        self.asked.add(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        """As :meth:`dict.get`, remembering ``key``."""
        self.asked.add(key)
        return super().get(key, default)

    def pop(self, key, *default):
        """As :meth:`dict.pop`, remembering ``key``."""
        self.asked.add(key)
        return super().pop(key, *default)


class Reader:
    """Typed, checked reads of scenario values; every failure names the source and key."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, problem: str):
        """Raise the :class:`ScenarioError` of ``key``."""
        raise ScenarioError(self.source, key, problem)

    def table(self, key: str, value) -> dict:
        """A table (a copy of it, whose keys a reader may pop): a :class:`Table`."""
        if not isinstance(value, dict):
            self.fail(key, f"must be a table of keys, got {type(value).__name__} {value!r}")
        return Table(value)

    def leftovers(self, prefix: str, table: dict, known) -> None:
        """Refuse the first key left in ``table``, naming the ``known`` ones.

        The keys named are ``known`` and every key the readers asked ``table`` about (a
        :class:`Table`'s), so that keys read before (``kind``, ``blend``, ``*_fraction``) are
        named too.
        """
        known = set(known) | {k for k in getattr(table, "asked", ()) if isinstance(k, str)}
        for key in table:
            where = f"{prefix}.{key}" if prefix else key
            self.fail(where, f"unknown key; known keys here are: {', '.join(sorted(known))}")

    def number(
        self, key, value, *, positive=False, nonnegative=False, low=None, high=None
    ) -> float:
        """A finite number, within the bounds asked for."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"must be a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(key, f"must be finite, got {value}")
        if positive and value <= 0:
            self.fail(key, f"must be > 0, got {value:g}")
        if nonnegative and value < 0:
            self.fail(key, f"must be >= 0, got {value:g}")
        if low is not None and value < low:
            self.fail(key, f"must be >= {low:g}, got {value:g}")
        if high is not None and value > high:
            self.fail(key, f"must be <= {high:g}, got {value:g}")
        return value

    def fraction(self, key, value) -> float:
        """A number in ``[0, 1)``."""
        value = self.number(key, value, nonnegative=True)
        if value >= 1.0:
            self.fail(key, f"must be below 1, got {value:g}")
        return value

    def integer(self, key, value, *, low=None, high=None) -> int:
        """A whole number in ``[low, high]``."""
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be a whole number, got {type(value).__name__} {value!r}")
        if low is not None and value < low:
            self.fail(key, f"must be >= {low}, got {value}")
        if high is not None and value > high:
            self.fail(key, f"must be <= {high}, got {value}")
        return int(value)

    def boolean(self, key, value) -> bool:
        """``true`` or ``false``."""
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {type(value).__name__} {value!r}")
        return value

    def string(self, key, value) -> str:
        """A string."""
        if not isinstance(value, str):
            self.fail(key, f"must be a string, got {type(value).__name__} {value!r}")
        return value

    def choice(self, key, value, options) -> str:
        """One of the strings ``options``."""
        value = self.string(key, value)
        if value not in options:
            self.fail(key, f"must be one of {', '.join(options)}; got {value!r}")
        return value

    def array(self, key, value, shape) -> np.ndarray:
        """A numeric array of ``shape``; a scalar fills a vector, a vector fills a diagonal."""
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, bool) or not isinstance(value, int | float | list | tuple):
            self.fail(
                key, f"must be a number or a list of numbers, got {type(value).__name__} {value!r}"
            )
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            self.fail(
                key, f"must be numbers in a regular {_shape_text(shape)} array, got {value!r}"
            )
        if arr.dtype == object or not np.issubdtype(arr.dtype, np.floating):
            self.fail(key, f"must be numbers, got {value!r}")
        if arr.ndim == 0:
            arr = (
                np.full(shape[0], float(arr)) if len(shape) == 1 else float(arr) * np.eye(shape[0])
            )
        elif len(shape) == 2 and arr.ndim == 1 and shape[0] == shape[1] and arr.size == shape[0]:
            arr = np.diag(arr)
        if arr.shape != tuple(shape):
            self.fail(
                key, f"must have shape {_shape_text(shape)}, got shape {_shape_text(arr.shape)}"
            )
        if not np.all(np.isfinite(arr)):
            self.fail(key, "must be finite numbers")
        return arr

    def vector(self, key, value, n, *, positive=False, nonnegative=False, high=None) -> np.ndarray:
        """An ``(n,)`` vector (a number fills it), every entry at most ``high`` if given."""
        arr = self.array(key, value, (n,))
        self._at_most(key, arr, high)
        if positive and np.any(arr <= 0):
            self.fail(key, f"every entry must be > 0, got {arr.tolist()}")
        if nonnegative and np.any(arr < 0):
            self.fail(key, f"every entry must be >= 0, got {arr.tolist()}")
        return arr

    def _at_most(self, key, arr, high) -> None:
        if high is not None and np.abs(arr).max() > high:
            self.fail(key, f"every entry must be within ±{high:g}, got {np.abs(arr).max():g}")

    def spd(self, key, value, n, *, high=None) -> np.ndarray:
        """A symmetric positive definite ``(n, n)`` matrix (a vector fills its diagonal)."""
        arr = self.array(key, value, (n, n))
        self._at_most(key, arr, high)
        if not np.allclose(arr, arr.T, rtol=0, atol=1e-12 * max(1.0, np.abs(arr).max())):
            self.fail(key, "must be symmetric")
        lam = np.linalg.eigvalsh(arr).min()
        if lam <= 0:
            self.fail(key, f"must be positive definite; its smallest eigenvalue is {lam:.4g}")
        return arr

    def interval(self, key, value) -> tuple[float, float]:
        """``[low, high]`` with ``low <= high``."""
        arr = self.array(key, value, (2,))
        if not arr[0] <= arr[1]:
            self.fail(key, f"must be [low, high] with low <= high, got {arr.tolist()}")
        return float(arr[0]), float(arr[1])

    def keys(self, section: str, value, spec: dict) -> dict:
        """Read a table's keys with ``spec = {key: reader(key_path, value)}``; reject others."""
        table = self.table(section, value)
        out = {}
        for key, read in spec.items():
            if key in table:
                out[key] = read(f"{section}.{key}", table.pop(key))
        self.leftovers(section, table, spec)
        return out

    def product(self, key, value, factor, what: str = "the joints' inertias") -> np.ndarray:
        """``value × factor`` (a scale per joint), refused where a product is not finite."""
        with np.errstate(over="ignore", invalid="ignore"):
            out = np.asarray(value, float) * np.asarray(factor, float)
        if not np.all(np.isfinite(out)):
            self.fail(key, f"times {what} it is not a finite number; give a smaller value")
        return out

    def function(self, key, value):
        """A callable (only a scenario given as a dict, in Python, can hold one)."""
        if not callable(value):
            self.fail(key, f"must be a callable, got {type(value).__name__}")
        return value

    def effort_fractions(self, section: str, table: dict, keys, robot) -> None:
        """Replace ``KEY_effort_fraction`` by ``KEY = fraction × effort`` per joint, in place.

        Where a joint states no effort limit, the fraction is of its largest gravity torque
        (:meth:`armrl.robot.model.Robot.effort_scale`).
        """
        for key in keys:
            name = f"{key}_effort_fraction"
            if name in table:
                if key in table:
                    self.fail(f"{section}.{name}", f"give {name} or {key}, not both")
                frac = self.vector(f"{section}.{name}", table.pop(name), robot.nv)
                table[key] = self.product(f"{section}.{name}", frac, robot.effort_scale(),
                                          "the joints' efforts")  # fmt: skip


def _shape_text(shape) -> str:
    return str(tuple(int(s) for s in shape))
