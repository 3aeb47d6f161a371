"""`waterdrop gestures`."""

from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser("gestures", help="gestures (not built yet)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    print("waterdrop: gestures is not built yet", file=sys.stderr)
    return 1
