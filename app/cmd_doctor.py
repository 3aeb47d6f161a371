"""`waterdrop doctor`."""

from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser("doctor", help="doctor (not built yet)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    print("waterdrop: doctor is not built yet", file=sys.stderr)
    return 1
