"""`python -m app` / `waterdrop`: one sub-command per module `app/cmd_<name>.py`.

Each command module has `register(subparsers)`, which adds its parser and sets `func`.
Bad input raises `UserError` (or a subclass of ValueError/OSError from the layers below);
main() prints one line on stderr and exits non-zero, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from app.errors import UserError

COMMANDS = ["run", "record", "gestures", "render", "soak", "validate", "bench", "doctor"]


class _Parser(argparse.ArgumentParser):
    """Usage mistakes get the same one-line treatment as other bad input."""

    def error(self, message: str):
        print(f"waterdrop: error: {self.prog}: {message} (see --help)", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="waterdrop", description="Gesture-driven SPH water kiosk.")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"app.cmd_{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    try:
        return int(args.func(args) or 0)
    except UserError as e:
        print(f"waterdrop: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("waterdrop: interrupted", file=sys.stderr)
        return 130
