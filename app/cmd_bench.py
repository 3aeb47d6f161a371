"""`waterdrop bench`."""

from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser("bench", help="bench (not built yet)")
    p.set_defaults(func=_bench)


def _bench(args) -> int:
    print("waterdrop: bench is not built yet", file=sys.stderr)
    return 1
