#!/usr/bin/env bash
# Creates .venv and installs the pinned stack. Idempotent: a second run only checks.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
stamp=.venv/.installed-$(sha1sum pyproject.toml scripts/setup.sh | sha1sum | cut -c1-12)
if [ -f "$stamp" ]; then exit 0; fi
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[dev]"
# The hand model ships inside this wheel; its declared deps are not needed (see pyproject).
.venv/bin/python -m pip install -q --no-deps mediapipe==0.10.21
rm -f .venv/.installed-*
touch "$stamp"
