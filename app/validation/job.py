"""One validation job (a case at one level and variant, or a stability entry), run in its own
process so that a crash or a hang in one job cannot take the others down, and every job gets a
fresh Taichi runtime.

    python -m app.validation.job SPEC_JSON OUT_JSON
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def run_job(spec: dict) -> dict:
    """Run a job in this process. spec: {"kind": "case", "case", "level", "variant", "extra" (optional,
    a label of app.validation.EXTRA_VARIANTS)} or {"kind": "stability", "entry", "quick"}."""
    if spec["kind"] == "case":
        from app.validation import EXTRA_VARIANTS, common

        mod = importlib.import_module(f"app.validation.{spec['case']}")
        extra = spec.get("extra")
        overrides = dict(EXTRA_VARIANTS[extra]["physics"]) if extra else {}
        common.PHYSICS_OVERRIDES.clear()
        common.PHYSICS_OVERRIDES.update(overrides)
        try:
            r = mod.run(spec["level"], spec["variant"])
        finally:
            common.PHYSICS_OVERRIDES.clear()
        r["level"] = spec["level"]
        r["spacing"] = mod.scene(spec["level"], spec["variant"])["fluid"]["spacing"]
        if extra:
            r["variant"] = variant_name(spec)
            r["extra"] = extra
            r["overrides"] = overrides
        return _with_backend(r)
    from app.validation import stability

    for e in stability.entries(spec.get("quick", False)):
        if e.name == spec["entry"]:
            return _with_backend(stability.run_entry(e, spec.get("quick", False)))
    raise ValueError(f"unknown stability entry {spec['entry']!r}")


def variant_name(spec: dict) -> str:
    """The row's variant: the pressure form, plus "+label" for an extra variant."""
    return spec["variant"] + (f"+{spec['extra']}" if spec.get("extra") else "")


def _with_backend(r: dict) -> dict:
    from sim import backend

    r["backend"] = backend.backend()
    return r


def run_isolated(spec: dict, timeout: float) -> dict:
    """Run a job in a child process; a crash, a hang or an exception becomes an error result."""
    with tempfile.TemporaryDirectory(prefix="waterdrop-job-") as tmp:
        out = Path(tmp) / "result.json"
        env = dict(os.environ)
        env["PYTHONPATH"] = str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        t0 = time.perf_counter()
        try:
            p = subprocess.run([sys.executable, "-m", "app.validation.job", json.dumps(spec), str(out)],
                               cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"error_message": f"timed out after {timeout:.0f} s", "wall_total_s": timeout}
        if out.exists():
            return json.loads(out.read_text())
        tail = (p.stderr or "").strip().splitlines()[-3:]
        how = f"exit status {p.returncode}" if p.returncode >= 0 else f"killed by signal {-p.returncode}"
        return {"error_message": f"{how}: {' / '.join(tail) or 'no output'}",
                "wall_total_s": time.perf_counter() - t0}


def main(argv: list[str]) -> int:
    spec = json.loads(argv[0])
    try:
        result = run_job(spec)
    except Exception as e:  # noqa: BLE001 - reported to the parent as this job's result
        result = {"error_message": f"{type(e).__name__}: {e}"}
    tmp = argv[1] + ".part"
    with open(tmp, "w") as f:
        json.dump(result, f)
    os.replace(tmp, argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
