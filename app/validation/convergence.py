"""Convergence order of each case: the slope of log(error) against log(spacing).

Fitted (least squares) over the finest three levels of a case and variant; order p means the
error falls like spacing^p, so p > 0 is convergence and p <= 0 is none. With fewer than three
levels, or a failed run (no error) among the finest three, there is no order.
"""

from __future__ import annotations

import math

import numpy as np

FINEST = 3


def order(spacings, errors) -> float | None:
    """Slope of log error against log spacing over the FINEST smallest spacings, None if any of
    those has no positive finite error or fewer levels exist."""
    pairs = sorted(zip(spacings, errors, strict=True), key=lambda p: p[0])[:FINEST]
    if len(pairs) < FINEST:
        return None
    if any(e is None or not math.isfinite(e) or e <= 0 or s <= 0 for s, e in pairs):
        return None
    ls = np.log([s for s, _ in pairs])
    le = np.log([e for _, e in pairs])
    return float(np.polyfit(ls, le, 1)[0])


def orders(rows: list[dict]) -> list[dict]:
    """One entry per (case, variant) of the result rows, in their first-seen order:
    {"case", "variant", "order", "spacings", "errors"} (spacings and errors of the finest three)."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        if r.get("spacing") is None:
            continue
        groups.setdefault((r["case"], r["variant"]), []).append(r)
    out = []
    for (case, variant), rs in groups.items():
        finest = sorted(rs, key=lambda r: r["spacing"])[:FINEST]
        out.append({"case": case, "variant": variant,
                    "order": order([r["spacing"] for r in rs], [r.get("error") for r in rs]),
                    "spacings": [r["spacing"] for r in finest], "errors": [r.get("error") for r in finest]})
    return out


def lookup(conv: list[dict], case: str, variant: str) -> float | None:
    for c in conv or []:
        if c["case"] == case and c["variant"] == variant:
            return c["order"]
    return None
