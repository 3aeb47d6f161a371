"""`waterdrop validate`: arguments, the output folder rule, the report, the peer's absence, and
one small case end to end."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from app import peer
from app.cli import main
from app.validation import report
from sim.config import PhysicsConfig
from sim.seeding import seed

REPO = Path(__file__).resolve().parents[1]


def test_unknown_case_is_one_clear_error(capsys, tmp_path):
    assert main(["validate", "--case", "sloshing", "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown case 'sloshing'" in err[0]
    assert not (tmp_path / "v").exists()


def test_existing_report_is_not_overwritten_without_force(capsys, tmp_path):
    out = tmp_path / "v"
    out.mkdir()
    (out / "report.md").write_text("mine")
    assert main(["validate", "--case", "momentum", "--quick", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "report.md").read_text() == "mine"


def test_out_that_is_a_file_is_refused(capsys, tmp_path):
    f = tmp_path / "v"
    f.write_text("x")
    assert main(["validate", "--quick", "--out", str(f)]) == 2
    assert f.read_text() == "x"


def _fake_result():
    cases = []
    for case, err in (("dam_break", 0.1), ("momentum", 1e-6), ("cube_to_sphere", 0.05)):
        for v, k in (("accurate", 1.0), ("general", 2.0), ("accurate+paper", 3.0)):
            if v == "accurate+paper" and case != "cube_to_sphere":
                continue
            for level, (n, w) in enumerate(((500, 1.0), (2000, 4.0), (8000, 16.0))):
                # error ~ spacing^2 (spacing ~ n^-1/3)
                cases.append({"case": case, "variant": v, "level": level, "particles": n,
                              "spacing": 0.01 * (500 / n) ** (1 / 3), "error": err * k * (500 / n) ** (2 / 3),
                              "error_name": "e", "wall_s": w, "steps": 10, "status": "ok",
                              "series": {"T": [0, 1, 2], "Z": [1, 1.5, 2]} if case == "dam_break" else None})
    for r in cases:
        if r["series"] is None:
            del r["series"]
    failed = next(r for r in cases if r["case"] == "cube_to_sphere" and r["variant"] == "general"
                  and r["particles"] == 8000)
    failed.update(error=None, status="failed", reason="3 particles thrown off")
    peer_row = {"name": "SPlisHSPlasH WCSPH", "particles": 8000, "error": 0.07, "shift": 0.175,
                "rms_shifted": 0.07, "rms_raw": 0.43,
                "wall_s": 20.0, "steps": 100, "ms_per_step": 200.0, "dt": 0.00025,
                "series": {"T": [0, 1, 2], "Z": [1, 1.6, 2.1]}}
    stab = [{"case": "stiff_K_x1", "ok": True, "status": "passed", "detail": "fine"},
            {"case": "zero_particles", "ok": False, "status": "failed", "detail": "a | b"}]
    return {"cases": cases, "stability": stab, "peer": peer_row, "meta": {"quick": False, "total_s": 3.0}}


def test_report_markdown_and_plots(tmp_path):
    res = _fake_result()
    figs = report.plots(res, str(tmp_path))
    assert figs == ["errors_vs_wall_time.png", "dam_break_front.png"]
    for f in figs:
        assert (tmp_path / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res["meta"]["figures"] = figs
    from app.validation import convergence

    res["convergence"] = convergence.orders(res["cases"])
    md = report.markdown(res)
    assert "| dam_break | accurate | 8000 |" in md
    assert "raw RMS dZ 0.430; at the fixed gate shift +0.175: 0.070" in md
    assert "| zero_particles | **no** | failed | a / b |" in md  # a pipe inside a cell is escaped
    assert "## Accurate against general" in md
    # the failed run: no number, its reason, and no convergence order for its variant
    assert "| cube_to_sphere | general | 8000 | **failed** |" in md and "failed: 3 particles thrown off" in md
    orders = {(c["case"], c["variant"]): c["order"] for c in res["convergence"]}
    assert orders[("dam_break", "accurate")] == pytest.approx(2.0)
    assert orders[("cube_to_sphere", "general")] is None
    assert "| dam_break | accurate | 3.97, 6.3, 10 | 0.0157, 0.0397, 0.1 | 2.00 |" in md
    assert "| cube_to_sphere | general | 3.97, 6.3, 10 | -, 0.0397, 0.1 | - |" in md
    assert "## Variant paper: the paper's curvature force" in md
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    report._error_axes(ax, "cube_to_sphere", res)  # the error plot's legend carries the orders
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    plt.close(fig)
    assert labels == ["accurate, order 2.00", "general, 1 failed", "accurate+paper, order 2.00"]
    for r in res["cases"]:  # a case where every run failed still plots
        r.update(error=None, status="failed", reason="x")
    res["peer"] = None
    assert report.plots(res, str(tmp_path))[0] == "errors_vs_wall_time.png"
    assert "| cube_to_sphere | 8000 | 0.00787 | 0.0236 | 16.0 | 16.0 |" in md


def test_peer_absent_gives_a_reason(monkeypatch):
    monkeypatch.setattr(peer, "_candidates", lambda: ["/nonexistent/python3"])
    monkeypatch.setattr(peer, "_found", {})
    assert peer.splash_wcsph_block(1000, 10) is None
    r = peer.splash_dam_break(8)
    assert "not installed" in r["reason"] and "error" not in r
    assert "does not exist" in peer.unavailable_reason()


def test_peer_scenes_match_our_geometry():
    from app.validation import dam_break

    sc = peer.block_scene(10000)
    b = sc["FluidBlocks"][0]
    counts = [round((e - s) / 0.05) - 1 for s, e in zip(b["start"], b["end"], strict=True)]
    assert counts == [20, 25, 20]
    for level, want in ((20, [20, 40, 14]), (8, [8, 16, 5])):
        sc, dt = peer.dam_break_scene(level)
        b = sc["FluidBlocks"][0]
        s = dam_break.A / level
        counts = [round((e - st) / s) - 1 for st, e in zip(b["start"], b["end"], strict=True)]
        assert counts == want  # as many particles as our lattice (11,200 at level 20)
        assert math.prod(want) == len(seed(PhysicsConfig.from_scene(dam_break.scene(level, "accurate")))[0])
        assert b["start"][:2] == [0.0, 0.0]  # one diameter of clearance from the particle walls
    sc, dt = peer.dam_break_scene(20)
    assert dt == pytest.approx(0.00025)
    assert sc["Configuration"]["WCSPH"]["stiffness"] == pytest.approx(1e6)


@pytest.mark.skipif(peer.unavailable_reason() is not None,
                    reason="SPlisHSPlasH (pysplishsplash) not installed")
def test_peer_block_runs():
    r = peer.splash_wcsph_block(1000, 20)
    assert r["name"] == "SPlisHSPlasH WCSPH" and r["steps"] == 20 and r["ms_per_step"] > 0
    assert abs(r["particles"] - 1000) < 150


def test_validate_one_case_end_to_end(tmp_path):
    out = tmp_path / "v"
    p = subprocess.run([sys.executable, "-m", "app", "validate", "--case", "momentum", "--quick", "--no-peer",
                        "--json", "--out", str(out)], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert [r["variant"] for r in res["cases"]] == ["accurate", "general"]
    for r in res["cases"]:
        assert r["case"] == "momentum" and r["particles"] > 100
        assert r["error_name"] == "max_rel_drift_P_L" and r["wall_s"] > 0
        # both pressure forms are pairwise antisymmetric: momentum is kept to rounding
        assert r["error"] < 1e-3
    assert res["stability"] == []
    assert (out / "report.md").exists() and (out / "errors_vs_wall_time.png").exists()
    assert json.loads((out / "validation.json").read_text())["cases"] == res["cases"]
    again = subprocess.run([sys.executable, "-m", "app", "validate", "--case", "momentum", "--quick",
                            "--out", str(out)], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "--force" in again.stderr


def test_stability_entry_runs_and_reports_metrics():
    from app.validation import stability

    e = {x.name: x for x in stability.entries(quick=True)}
    r = stability.run_entry(e["one_particle"])
    assert r["case"] == "one_particle" and isinstance(r["ok"], bool) and r["detail"]
    if r["status"] != "refused":
        assert r["particles"] == 1 and r["leaked"] == 0
        for k in ("max_density_ratio", "max_speed", "energy_drift", "dt_min", "dt_max"):
            assert k in r


def test_report_from_an_earlier_result(tmp_path, capsys):
    src = tmp_path / "validation.json"
    src.write_text(json.dumps(_fake_result()))
    out = tmp_path / "again"
    assert main(["validate", "--from-json", str(src), "--out", str(out)]) == 0
    assert "| momentum | general | 8000 |" in (out / "report.md").read_text()
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["validate", "--from-json", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "is not JSON" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_job_list_full_and_quick():
    from app.cmd_validate import _jobs
    from app.validation import CASES, EXTRA_VARIANTS, SURFACE_CASES

    full = _jobs(list(CASES), True, quick=False)
    quick = _jobs(list(CASES), True, quick=True)
    case_jobs = [j for j in full if j["kind"] == "case"]
    levels = {c: len(__import__(f"app.validation.{c}", fromlist=["LEVELS"]).LEVELS) for c in CASES}
    for c in ("drop_oscillation", "laplace_pressure", "cube_to_sphere"):
        assert levels[c] == 4  # the finer level, R >= 14 spacings
    assert len([j for j in case_jobs if "extra" not in j]) == 2 * sum(levels.values())
    paper = [j for j in case_jobs if j.get("extra") == "paper"]
    assert {j["case"] for j in paper} == set(SURFACE_CASES) and all(j["variant"] == "accurate" for j in paper)
    assert len(paper) == sum(levels[c] for c in SURFACE_CASES)
    for label, extra in EXTRA_VARIANTS.items():
        n = sum(levels[c] for c in extra["cases"])
        assert len([j for j in case_jobs if j.get("extra") == label]) == n
    assert len([j for j in quick if j["kind"] == "case"]) == len(CASES) * 2
    assert any(j.get("entry") == "long_run_1000_steps" for j in quick)
    assert any(j.get("entry") == "long_run_100000_steps" for j in full)


def test_physics_overrides_apply_on_top():
    from app.validation import common

    sc = {"physics": {"pressure": "general"}, "fluid": {}}
    assert common.with_overrides(sc) is sc
    common.PHYSICS_OVERRIDES["surface_tension_model"] = "paper"
    try:
        out = common.with_overrides(sc)
    finally:
        common.PHYSICS_OVERRIDES.clear()
    assert out["physics"] == {"pressure": "general", "surface_tension_model": "paper"}
    assert sc["physics"] == {"pressure": "general"}
