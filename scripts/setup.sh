#!/usr/bin/env bash
# Creates .venv and installs the pinned stack. Idempotent: a second run only checks.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
stamp=.venv/.installed-$(sha1sum pyproject.toml scripts/setup.sh | sha1sum | cut -c1-12)
if [ -f "$stamp" ]; then exit 0; fi
echo "setting up .venv (first run only; log in .venv/setup.log)" >&2
[ -x .venv/bin/python ] || "$PY" -m venv .venv
log=.venv/setup.log
pip() { .venv/bin/python -m pip --disable-pip-version-check "$@" >>"$log" 2>&1 || { tail -n 30 "$log" >&2; exit 1; }; }
pip install --upgrade pip
pip install -e ".[dev]"
# The hand model ships inside this wheel; its declared deps are not needed (see pyproject).
pip install --no-deps mediapipe==0.10.21
rm -f .venv/.installed-*
touch "$stamp"
