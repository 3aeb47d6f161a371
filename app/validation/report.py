"""The validation report: JSON, a markdown table and plots (error against wall time, log-log)."""

from __future__ import annotations

import math
import os
import platform

from app.validation import CASES, EXTRA_VARIANTS, VARIANTS
from app.validation.convergence import lookup

CASE_TITLES = {
    "dam_break": "Dam break (Martin & Moyce)",
    "drop_oscillation": "Drop oscillation (Rayleigh l=2)",
    "laplace_pressure": "Laplace pressure",
    "hydrostatic": "Hydrostatic column",
    "momentum": "Momentum drift",
    "momentum_surface_tension": "Momentum drift, surface tension on",
    "cube_to_sphere": "Cube to sphere",
}

# per case: extra keys worth a column in the table, with a format
DETAILS = {
    "dam_break": [("rms_shifted", "RMS at the gate shift {:.3f}"), ("shift", "(shift {:+.3f})"),
                  ("mean_raw", "mean dZ {:+.3f}")],
    "drop_oscillation": [("omega_ratio", "omega/omega_R {:.3f}"), ("crossings", "{} crossings"),
                         ("half_period_irregularity", "half periods within {:.0%}"),
                         ("omega_fit", "fitted omega {:.3g} rad/s"), ("omega_theory", "(Rayleigh {:.3g})"),
                         ("decay_ratio", "decay/Lamb {:.2f}")],
    "laplace_pressure": [("dp_ratio", "p_in/(2 sigma/R) {:.3f}"),
                         ("force_balance_ratio", "force balance F/(2 pi R sigma) {:.3f}"),
                         ("spurious_speed_max", "v_spurious {:.3g} m/s")],
    "hydrostatic": [("profile_rel_l2", "profile p(y) {:.3f}"), ("slope_ratio", "slope/(-rho g) {:.3f}"),
                    ("slope_ratio_bulk", "bulk {:.3f}"),
                    ("bottom_ratio", "p_bottom/ref {:.3f}")],
    "momentum": [("drift_P", "dP {:.2g}"), ("drift_L", "dL {:.2g}")],
    "momentum_surface_tension": [("drift_P", "dP {:.2g}"), ("drift_L", "dL {:.2g}")],
    "cube_to_sphere": [("shape_rms", "shape RMS {:.3f}"), ("ratio_final", "late mean {:.3f}"),
                       ("ratio_min", "min {:.3f}"), ("time_to_ratio_1_1", "t(ratio<1.1) {:.3f} s"),
                       ("ejected_max", "thrown off {}")],
}
STYLES = ("o-", "s--", "^:", "d-.", "v-", "P--")


def machine() -> str:
    cpu = platform.processor() or "cpu"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores"


def _fmt(v, spec="{:.3g}") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return "-"
    return spec.format(v)


def _details(r: dict) -> str:
    parts = []
    for key, spec in DETAILS.get(r["case"], []):
        v = r.get(key)
        if v is not None:
            parts.append(spec.format(v))
    if r.get("failed"):
        parts.append(f"stopped: {r['failed']}")
    elif r.get("reason") and not r.get("error_message"):
        parts.append(f"failed: {r['reason']}")
    if r.get("error_message"):
        parts.append(f"error: {r['error_message']}")
    return "; ".join(parts)


def _error_cell(r: dict) -> str:
    if r.get("error") is None and (r.get("status") == "failed" or r.get("error_message")):
        return "**failed**"
    return _fmt(r.get("error"))


def _order_cell(o: float | None) -> str:
    return "-" if o is None else f"{o:.2f}"


def markdown(result: dict) -> str:
    meta = result.get("meta", {})
    lines = ["# Validation report", ""]
    lines.append(f"Machine: {meta.get('machine', machine())}; backend {meta.get('backend', '?')}; "
                 f"{'quick (smallest resolution only)' if meta.get('quick') else 'full'} run; "
                 f"total {meta.get('total_s', 0):.0f} s wall. Wall time = time in `advance` "
                 "(build, compile and sampling excluded). A failed row has no error: its reason is in "
                 "the details.")
    lines.append("")
    lines.append("![error against wall time](errors_vs_wall_time.png)")
    lines.append("")
    lines.append("| case | variant | particles | error | error measure | wall s | steps | details |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for r in result["cases"]:
        lines.append(f"| {r['case']} | {r['variant']} | {r.get('particles', '-')} | {_error_cell(r)} | "
                     f"{r.get('error_name', '-')} | {_fmt(r.get('wall_s'), '{:.1f}')} | "
                     f"{r.get('steps', '-')} | "
                     f"{_details(r).replace('|', '/')} |")
    lines += _convergence_lines(result)
    lines += _peer_lines(result.get("peer"))
    lines += _forms_lines(result)
    lines += _extra_lines(result)
    lines += _stability_lines(result.get("stability"))
    lines += ["", "## How each case is set up", ""]
    for case in CASES:
        if any(r["case"] == case for r in result["cases"]):
            lines.append(f"- **{case}**: {_setup_text(case)}")
    made = result.get("meta", {}).get("figures", [])
    figs = [f for f in ("dam_break_front.png", "shapes.png") if f in made]
    if figs:
        lines += ["", "## More plots", ""] + [f"![{f}]({f})" for f in figs]
    return "\n".join(lines) + "\n"


def _convergence_lines(result: dict) -> list[str]:
    conv = result.get("convergence") or []
    if not conv:
        return []
    lines = ["", "## Convergence order (finest three levels)", "",
             "Slope of log(error) against log(spacing): error ~ spacing^order, so > 0 converges. "
             "None (-) with fewer than three levels or a failed run among them.", "",
             "| case | variant | spacings (mm) | errors | order |", "|---|---|---|---|---|"]
    for c in conv:
        sp = ", ".join(f"{s * 1000:.3g}" for s in c["spacings"])
        er = ", ".join(_fmt(e) for e in c["errors"])
        lines.append(f"| {c['case']} | {c['variant']} | {sp} | {er} | {_order_cell(c['order'])} |")
    return lines


def _peer_lines(peer: dict | None) -> list[str]:
    if not peer:
        return []
    lines = ["", "## Peer: SPlisHSPlasH on the same dam break", ""]
    if peer.get("rms_raw") is not None:
        at_gate = (f"; at the fixed gate shift {peer['shift']:+.3f}: {peer['rms_shifted']:.3f}"
                   if peer.get("rms_shifted") is not None else "")
        lines.append(f"{peer['name']}, {peer['particles']} fluid particles: raw RMS dZ {peer['rms_raw']:.3f}"
                     f"{at_gate}; {peer['wall_s']:.1f} s wall for {peer['steps']} steps "
                     f"({peer['ms_per_step']:.1f} ms/step, dt {peer['dt'] * 1000:.3g} ms).")
    else:
        lines.append(f"not run: {peer.get('reason', '?')}")
    return lines


def _forms_lines(result: dict) -> list[str]:
    lines = ["", "## Accurate against general pressure form (finest resolution)", "",
             "| case | error accurate | error general | order accurate | order general | wall s accurate | "
             "wall s general |", "|---|---|---|---|---|---|---|"]
    conv = result.get("convergence")
    for case in CASES:
        best = {}
        for v in VARIANTS:
            cand = [r for r in result["cases"] if r["case"] == case and r["variant"] == v]
            if cand:
                best[v] = max(cand, key=lambda r: r.get("particles") or 0)
        if not best:
            continue
        a, g = best.get("accurate", {}), best.get("general", {})
        lines.append(f"| {case} | {_error_cell(a) if a else '-'} | {_error_cell(g) if g else '-'} | "
                     f"{_order_cell(lookup(conv, case, 'accurate'))} | "
                     f"{_order_cell(lookup(conv, case, 'general'))} | "
                     f"{_fmt(a.get('wall_s'), '{:.1f}')} | {_fmt(g.get('wall_s'), '{:.1f}')} |")
    return lines


def _extra_lines(result: dict) -> list[str]:
    """One table per extra variant (EXTRA_VARIANTS, or any other "+label" rows) beside the default."""
    labels = list(dict.fromkeys(r["variant"].split("+", 1)[1] for r in result["cases"]
                                if "+" in (r.get("variant") or "")))
    lines = []
    for label in labels:
        title = EXTRA_VARIANTS.get(label, {}).get("title", label)
        lines += ["", f"## Variant {label}: {title} (accurate pressure form)", "",
                  f"| case | particles | error default | error {label} | wall s default | wall s {label} | "
                  f"details {label} |", "|---|---|---|---|---|---|---|"]
        for r in (q for q in result["cases"] if q["variant"] == f"accurate+{label}"):
            base = [q for q in result["cases"] if q["case"] == r["case"] and q["variant"] == "accurate"
                    and q.get("level") == r.get("level")]
            b = base[0] if base else {}
            lines.append(f"| {r['case']} | {r.get('particles', '-')} | {_error_cell(b) if b else '-'} | "
                         f"{_error_cell(r)} | {_fmt(b.get('wall_s'), '{:.1f}')} | "
                         f"{_fmt(r.get('wall_s'), '{:.1f}')} | "
                         f"{_details(r).replace('|', '/')} |")
    return lines


def _stability_lines(stab: list | None) -> list[str]:
    if not stab:
        return []
    ok = sum(1 for s in stab if s.get("ok"))
    lines = ["", "## Stability matrix", "", f"{ok} of {len(stab)} entries ok. A refusal is ok only where the "
             "entry may refuse.", "", "| entry | ok | status | detail |", "|---|---|---|---|"]
    for s in stab:
        lines.append(f"| {s['case']} | {'yes' if s['ok'] else '**no**'} | {s.get('status', '-')} | "
                     f"{s.get('detail', '').replace('|', '/')} |")
    return lines


def _widen(ax, decades: float = 1.0) -> None:
    """At least `decades` per log axis around the data, so that few points still read well."""
    from matplotlib.ticker import LogLocator, NullFormatter

    for get, set_, axis in ((ax.get_xlim, ax.set_xlim, ax.xaxis), (ax.get_ylim, ax.set_ylim, ax.yaxis)):
        lo, hi = get()
        if lo > 0 and hi > 0 and math.log10(hi / lo) < decades:
            mid = math.sqrt(lo * hi)
            f = 10 ** (decades / 2)
            set_(mid / f, mid * f)
        axis.set_major_locator(LogLocator(base=10))
        axis.set_minor_formatter(NullFormatter())


def _setup_text(case: str) -> str:
    """The case module's docstring, joined into one paragraph."""
    import importlib

    doc = importlib.import_module(f"app.validation.{case}").__doc__ or ""
    return " ".join(doc.split())


def _error_axes(ax, case: str, result: dict) -> None:
    """One case's error against wall time, a line per variant labelled with its convergence order."""
    present = list(dict.fromkeys(r["variant"] for r in result["cases"] if r["case"] == case))
    present = [v for v in VARIANTS if v in present] + [v for v in present if v not in VARIANTS]
    conv = result.get("convergence")
    plotted = 0
    for v, style in zip(present, STYLES * 2, strict=False):
        rs = sorted((r for r in result["cases"] if r["case"] == case and r["variant"] == v
                     and r.get("error") is not None and r.get("wall_s")), key=lambda r: r["wall_s"])
        n_failed = sum(1 for r in result["cases"] if r["case"] == case and r["variant"] == v
                       and r.get("error") is None)
        label = v + (f", order {lookup(conv, case, v):.2f}" if lookup(conv, case, v) is not None else "")
        label += f", {n_failed} failed" if n_failed else ""
        if rs:
            plotted += len(rs)
            ax.plot([r["wall_s"] for r in rs], [max(r["error"], 1e-12) for r in rs], style, label=label)
            for r in rs:
                ax.annotate(str(r["particles"]), (r["wall_s"], max(r["error"], 1e-12)), fontsize=7,
                            textcoords="offset points", xytext=(3, 3))
        elif n_failed:
            ax.plot([], [], style, label=label)
    peer = result.get("peer")
    if case == "dam_break" and peer and peer.get("rms_raw") is not None and peer.get("wall_s"):
        plotted += 1
        ax.plot([peer["wall_s"]], [peer["rms_raw"]], "r*", markersize=12, label=f"{peer['name']} (raw)")
    if plotted:
        ax.set_xscale("log")
        ax.set_yscale("log")
        _widen(ax)
    else:
        ax.text(0.5, 0.5, "every run failed", ha="center", va="center", transform=ax.transAxes)
        ax.set_xticks([])
        ax.set_yticks([])
    ax.set_title(CASE_TITLES.get(case, case), fontsize=10)
    ax.set_xlabel("wall time (s)")
    names_err = {r["error_name"] for r in result["cases"] if r["case"] == case and r.get("error_name")}
    ax.set_ylabel(", ".join(sorted(names_err)), fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def plots(result: dict, folder: str) -> list[str]:
    """Write the PNGs into folder; returns their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for name, draw in (("errors_vs_wall_time.png", _plot_errors), ("dam_break_front.png", _plot_dam_break),
                       ("shapes.png", _plot_shapes)):
        fig = draw(plt, result)
        if fig is not None:
            fig.tight_layout()
            fig.savefig(os.path.join(folder, name), dpi=110)
            plt.close(fig)
            names.append(name)
    return names


def _plot_errors(plt, result: dict):
    cases = [c for c in CASES if any(r["case"] == c for r in result["cases"])]
    if not cases:
        return None
    cols = 3
    rows_n = math.ceil(len(cases) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(5 * cols, 4 * rows_n), squeeze=False)
    for ax, case in zip(axes.flat, cases, strict=False):
        _error_axes(ax, case, result)
    for ax in list(axes.flat)[len(cases):]:
        ax.axis("off")
    return fig


def _plot_dam_break(plt, result: dict):
    db = [r for r in result["cases"] if r["case"] == "dam_break" and r.get("series")]
    if not db:
        return None
    from app.validation.dam_break import MM_T, MM_Z

    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(MM_T, MM_Z, "ko", label="Martin & Moyce 1952, n^2 = 2")
    for r in db:
        ax.plot(r["series"]["T"], r["series"]["Z"], "-" if r["variant"] == "accurate" else "--",
                label=f"{r['variant']} {r['particles']} (raw)")
    peer = result.get("peer")
    if peer and peer.get("series"):
        ax.plot(peer["series"]["T"], peer["series"]["Z"], "r:", label=f"{peer['name']} {peer['particles']}")
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("Z = x/a")
    ax.set_xlim(0, 4.2)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def _plot_shapes(plt, result: dict):
    shp = [r for r in result["cases"]
           if r["case"] in ("drop_oscillation", "cube_to_sphere") and r.get("series")]
    if not shp:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, case, ylab in ((axes[0], "drop_oscillation", "axis ratio sqrt(<y^2>/<x^2>)"),
                           (axes[1], "cube_to_sphere", "diagonal / axis extent")):
        for r in (q for q in shp if q["case"] == case):
            ax.plot(r["series"]["t"], r["series"]["ratio"], "-" if r["variant"] == "accurate" else "--",
                    label=f"{r['variant']} {r['particles']}")
        ax.set_title(CASE_TITLES[case], fontsize=10)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylab)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    return fig
