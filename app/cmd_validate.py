"""`waterdrop validate`: physics cases (error and wall time per resolution and pressure form),
the stability matrix, and a comparison with SPlisHSPlasH on the dam break when it is installed.

Writes validation.json, report.md and PNG plots to --out (default out/validation); an existing
report there is replaced only with --force. --json prints the result on stdout.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
import time
from pathlib import Path

from app.errors import UserError

log = logging.getLogger("waterdrop.validate")

REPORT_FILES = ("validation.json", "report.md", "errors_vs_wall_time.png", "dam_break_front.png",
                "shapes.png")


def register(sub) -> None:
    from app.validation import CASES

    p = sub.add_parser("validate", help="physics validation: error against wall time, stability matrix",
                       description="Run the validation cases and the stability matrix; write a report.")
    p.add_argument("--case", action="append", metavar="C",
                   help=f"case to run (repeatable, or comma separated): {', '.join(CASES)}, stability; "
                        "default: all")
    p.add_argument("--quick", action="store_true", help="smallest resolution of each case only (smoke test)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    p.add_argument("--out", default="out/validation", help="report folder (default out/validation)")
    p.add_argument("--force", action="store_true", help="replace an existing report in --out")
    p.add_argument("--no-peer", action="store_true", help="skip the SPlisHSPlasH comparison")
    p.add_argument("--in-process", action="store_true",
                   help="run every job in this process (faster start, no isolation from crashes)")
    p.add_argument("--timeout", type=float, default=900.0, help="seconds allowed per job (default 900)")
    p.add_argument("--from-json", metavar="FILE",
                   help="do not run anything: write the report for an earlier validation.json")
    p.set_defaults(func=_run)


def _selected(args) -> tuple[list[str], bool]:
    from app.validation import CASES

    if not args.case:
        return list(CASES), True
    names = [c.strip() for arg in args.case for c in arg.split(",") if c.strip()]
    known = set(CASES) | {"stability"}
    bad = [c for c in names if c not in known]
    if bad:
        raise UserError(f"validate: unknown case {bad[0]!r} (known: {', '.join(CASES)}, stability)")
    return [c for c in CASES if c in names], "stability" in names


def _check_out(out: Path, force: bool) -> None:
    if out.exists() and not out.is_dir():
        raise UserError(f"validate: --out {out} is a file, not a folder")
    if out.is_dir() and not force:
        taken = [f for f in REPORT_FILES if (out / f).exists()]
        if taken:
            raise UserError(f"validate: {out} already holds a report ({taken[0]}); pass --force to replace "
                            "it or --out for another folder")


def _jobs(cases: list[str], stability: bool, quick: bool) -> list[dict]:
    """Every case at each level in both pressure forms, and in the full run the extra variants
    (app.validation.EXTRA_VARIANTS) on the accurate form; then the stability entries."""
    import importlib

    from app.validation import EXTRA_VARIANTS, VARIANTS
    from app.validation import stability as stab

    jobs = []
    for case in cases:
        levels = importlib.import_module(f"app.validation.{case}").LEVELS
        for level in levels[:1] if quick else levels:
            for v in VARIANTS:
                jobs.append({"kind": "case", "case": case, "level": level, "variant": v})
            if quick:
                continue
            for label, extra in EXTRA_VARIANTS.items():
                if case in extra["cases"]:
                    jobs.append({"kind": "case", "case": case, "level": level, "variant": "accurate",
                                 "extra": label})
    if stability:
        jobs += [{"kind": "stability", "entry": n, "quick": quick} for n in stab.entry_names(quick)]
    return jobs


def _label(spec: dict) -> str:
    from app.validation.job import variant_name

    if spec["kind"] == "case":
        return f"{spec['case']} {variant_name(spec)} level {spec['level']}"
    return f"stability {spec['entry']}"


def _run(args) -> int:
    from app.validation import report
    from app.validation.progress import Progress

    cases, stability = _selected(args)
    out = Path(args.out)
    _check_out(out, args.force)
    if args.from_json:
        result = _load(Path(args.from_json))
        _write(result, out, args.force)
        if args.json:
            print(json.dumps(result))
        return 0
    if args.timeout <= 0:
        raise UserError("validate: --timeout must be > 0")
    jobs = _jobs(cases, stability, args.quick)
    peer_level = None
    if "dam_break" in cases and not args.no_peer:
        from app.validation.dam_break import LEVELS, PEER_LEVEL

        peer_level = LEVELS[0] if args.quick else PEER_LEVEL
    prog = Progress(len(jobs) + (1 if peer_level else 0))
    t0 = time.perf_counter()
    result = {"cases": [], "stability": [], "peer": None}
    crashed = sum(_run_job(spec, args, prog, result) for spec in jobs)
    if peer_level:
        from app import peer

        prog.start("SPlisHSPlasH dam break")
        ours = [r for r in result["cases"] if r["case"] == "dam_break" and r.get("level") == peer_level]
        n = max((r.get("particles") or 0 for r in ours), default=0)
        result["peer"] = peer.splash_dam_break(peer_level, particles_expected=n or None)
        p = result["peer"]
        prog.finish("SPlisHSPlasH dam break: " + (f"error {p['error']:.3g}, {p['wall_s']:.1f} s"
                                                  if p.get("error") is not None else p.get("reason", "-")))
    backends = {r.get("backend") for r in result["cases"] + result["stability"] if r.get("backend")}
    result["meta"] = {"quick": args.quick, "total_s": round(time.perf_counter() - t0, 1),
                      "machine": report.machine(), "backend": ", ".join(sorted(backends)) or "?",
                      "isolated_jobs": not args.in_process}
    _write(result, out, args.force)
    ok = sum(1 for s in result["stability"] if s.get("ok"))
    log.info("validation written to %s (%d cases, stability %d/%d ok)", out, len(result["cases"]), ok,
             len(result["stability"]))
    if args.json:
        print(json.dumps(result))
    return 1 if crashed else 0


def _run_job(spec: dict, args, prog, result: dict) -> int:
    """Run one job into result["cases"] or result["stability"]; 1 when it crashed."""
    from app.validation import job

    label = _label(spec)
    prog.start(label)
    r = job.run_job(spec) if args.in_process else job.run_isolated(spec, args.timeout)
    crashed = "error_message" in r
    if crashed:
        log.error("%s: %s", label, r["error_message"])
        if spec["kind"] == "case":
            r.update(case=spec["case"], variant=job.variant_name(spec), level=spec["level"],
                     particles=None, error=None, error_name=None, wall_s=None, status="failed",
                     reason=r["error_message"])
        else:
            r.update(case=spec["entry"], ok=False, status="crashed", detail=r["error_message"])
    if spec["kind"] == "case":
        result["cases"].append(r)
        msg = (f"error {r['error']:.3g}" if r.get("error") is not None
               else f"failed: {r.get('reason') or 'no error value'}")
        prog.finish(f"{label}: {r.get('particles')} particles, {msg}, {r.get('wall_s') or 0:.1f} s")
    else:
        result["stability"].append(r)
        prog.finish(f"{label}: {r.get('status')}")
    return int(crashed)


def _load(path: Path) -> dict:
    try:
        result = json.loads(path.read_text())
    except OSError as e:
        raise UserError(f"validate: cannot read {path}: {e.strerror or e}") from e
    except ValueError as e:
        raise UserError(f"validate: {path} is not JSON: {e}") from e
    if not isinstance(result, dict) or not isinstance(result.get("cases"), list):
        raise UserError(f"validate: {path} is not a validation result (no \"cases\" list)")
    result.setdefault("stability", [])
    result.setdefault("peer", None)
    result.setdefault("meta", {})
    return result


def _write(result: dict, out: Path, force: bool) -> None:
    """Write everything into a temporary folder, then move the files into place."""
    from app.validation import convergence, report

    result["convergence"] = convergence.orders(result["cases"])
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".validation-", dir=out.parent))
    try:
        try:
            figs = report.plots(result, str(tmp))
        except Exception as e:  # noqa: BLE001 - the numbers matter more than the pictures
            log.error("validate: plots failed (%s: %s); writing the report without them", type(e).__name__, e)
            figs = []
        result["meta"]["figures"] = figs
        (tmp / "validation.json").write_text(json.dumps(result, indent=1))
        (tmp / "report.md").write_text(report.markdown(result))
        _check_out(out, force)  # nothing appeared meanwhile
        out.mkdir(exist_ok=True)
        for f in os.listdir(tmp):
            os.replace(tmp / f, out / f)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
