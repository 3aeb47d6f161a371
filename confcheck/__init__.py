"""Checks for the tables of a scene file: one reader, shared by sim, render, gestures and app.

Stdlib only (no numpy, Taichi or MediaPipe), and outside the four layers on purpose: sim, render
and gestures may not import each other or app (DESIGN.md), but every one of them may import this.

    t = Table(scene.get("render", {}), "render", RenderConfigError)
    t.known({"width", "iso"})                      # an unknown key is an error
    width = t.integer("width", 640, 16, 7680)  # render.width: expected an integer in [16, 7680], got 'big'
    iso = t.number("iso", 0.5, 0.0, 0.95, lo_open=True)

Every error is the given exception type with one line that starts with the key's full name.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


def is_number(v) -> bool:
    """A finite int or float (True and False are not numbers here)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def number_range(lo: float | None, hi: float | None, lo_open: bool = False) -> str:
    """" in [lo, hi]", " > lo", " <= hi" or "": the words after "expected a number"."""
    if lo is not None and hi is not None:
        return f" in {'(' if lo_open else '['}{lo}, {hi}]"
    if lo is not None:
        return f" {'>' if lo_open else '>='} {lo}"
    return f" <= {hi}" if hi is not None else ""


def check_number(v, name: str, lo: float | None = None, hi: float | None = None, *,
                 lo_open: bool = False, error: type[Exception] = ValueError) -> float:
    """v as a float when it is a finite number within the bounds; else `error` naming `name`."""
    ok = is_number(v) and (lo is None or (v > lo if lo_open else v >= lo)) and (hi is None or v <= hi)
    if not ok:
        raise error(f"{name}: expected a number{number_range(lo, hi, lo_open)}, got {v!r}")
    return float(v)


class Table:
    """One table of a scene document (a dict), read key by key with defaults and bounds."""

    def __init__(self, data, prefix: str, error: type[Exception] = ValueError) -> None:
        if not isinstance(data, dict):
            raise error(f"{prefix}: expected a table")
        self.data, self.prefix, self.error = data, prefix, error

    @classmethod
    def of(cls, doc: dict, name: str, error: type[Exception] = ValueError,
           prefix: str | None = None) -> Table:
        """The table `name` of a document (empty when absent)."""
        return cls(doc.get(name, {}), prefix or name, error)

    def name(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def fail(self, key: str, what: str):
        raise self.error(f"{self.name(key)}: {what}")

    def known(self, keys: Iterable[str]) -> None:
        keys = set(keys)
        for k in self.data:
            if k not in keys:
                self.fail(k, f"unknown key (known: {', '.join(sorted(keys))})")

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: float, lo: float | None = None, hi: float | None = None, *,
               lo_open: bool = False) -> float:
        return check_number(self.data.get(key, default), self.name(key), lo, hi, lo_open=lo_open,
                            error=self.error)

    def integer(self, key: str, default: int, lo: int | None = None, hi: int | None = None) -> int:
        v = self.data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or (lo is not None and v < lo) or (
                hi is not None and v > hi):
            self.fail(key, f"expected an integer{number_range(lo, hi)}, got {v!r}")
        return int(v)

    def vector(self, key: str, default, n: int = 3) -> tuple[float, ...]:
        v = self.data.get(key, default)
        if not isinstance(v, list | tuple) or len(v) != n or not all(is_number(x) for x in v):
            self.fail(key, f"expected a list of {n} numbers, got {v!r}")
        return tuple(float(x) for x in v)

    def pair(self, key: str, default) -> tuple[float, float]:
        """[lo, hi] with lo < hi."""
        lo, hi = self.vector(key, default, 2)
        if not lo < hi:
            self.fail(key, f"expected [min, max] with min < max, got {self.data.get(key)!r}")
        return lo, hi

    def choice(self, key: str, default: str, options: Iterable[str]):
        options = tuple(options)
        v = self.data.get(key, default)
        if not isinstance(v, str) or v not in options:
            self.fail(key, f"expected one of {', '.join(options)}, got {v!r}")
        return v

    def flag(self, key: str, default: bool) -> bool:
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            self.fail(key, f"expected true or false, got {v!r}")
        return v

    def text(self, key: str, default: str, *, empty: bool = True) -> str:
        v = self.data.get(key, default)
        if not isinstance(v, str) or (not empty and not v):
            self.fail(key, f"expected a {'' if empty else 'non-empty '}string, got {v!r}")
        return v
