"""A progress bar on stderr (one line per job when stderr is not a terminal)."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total: int, stream=None, width: int = 28):
        self.total = max(1, total)
        self.done = 0
        self.stream = stream or sys.stderr
        self.width = width
        self.t0 = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def line(self, label: str) -> str:
        f = self.done / self.total
        bar = "#" * round(f * self.width) + "." * (self.width - round(f * self.width))
        el = time.perf_counter() - self.t0
        eta = f" eta {el / f - el:4.0f} s" if 0 < f < 1 else ""
        return f"[{bar}] {self.done}/{self.total} {el:5.0f} s{eta}  {label}"

    def start(self, label: str) -> None:
        if self.tty:
            self.stream.write("\r\033[K" + self.line(label + " ..."))
            self.stream.flush()

    def finish(self, label: str) -> None:
        self.done += 1
        if self.tty:
            self.stream.write("\r\033[K" + self.line(label) + ("\n" if self.done == self.total else ""))
        else:
            self.stream.write(self.line(label) + "\n")
        self.stream.flush()
