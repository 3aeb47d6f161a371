"""Soak test arithmetic: samples of a long kiosk run, their trends, and the verdict.

A sample is taken every `every` seconds of the run: resident memory (RSS), the mean frame time
over the frames since the previous sample, and the counters (frames, resets, passes over the
source). After the warm-up (kernels compiling, caches filling) the trends are straight-line
fits over time, stated per hour:

- memory: RSS slope, MB per hour. Goal: at most 20 MB/h (60 minutes: at most 20 MB of growth
  after the first minute).
- frame time: slope as a share of the mean frame time, % per hour. Goal: at most 10 %/h.

A run passes when neither slope is above its limit with confidence: the verdict uses the lower
end of the slope's 95 % interval (widened for samples that follow each other, see `fit`), so a
short run (CI: 4 minutes) fails on a clear leak or slowdown but not on the noise of a few
samples, and a long run judges a small drift precisely.
Pure Python (the plot uses matplotlib, imported when asked for).
"""

from __future__ import annotations

import math
import os
import resource
from dataclasses import asdict, dataclass

LIMITS = {"rss_mb_per_h": 20.0, "frame_ms_drift_pct_per_h": 10.0}
T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23,
       15: 2.13, 20: 2.09, 30: 2.04, 60: 2.00}


@dataclass
class Sample:
    t_s: float  # seconds since the run started
    rss_mb: float
    frame_ms: float  # mean over the frames since the previous sample
    frames: int
    resets: int
    passes: int


def rss_mb() -> float:
    """This process's resident memory now (Linux /proc), else its peak so far."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Sampler:
    """Called once per frame with the run's counters; keeps one Sample every `every` seconds."""

    def __init__(self, every: float, clock, *, memory=rss_mb) -> None:
        self.every, self._clock, self._memory = float(every), clock, memory
        self.samples: list[Sample] = []
        self._t0 = clock()
        self._next = self._t0 + self.every
        self._last_t, self._last_frames = self._t0, 0

    def __call__(self, frames: int, resets: int = 0, passes: int = 0) -> None:
        now = self._clock()
        if now < self._next:
            return
        n = frames - self._last_frames
        ms = (now - self._last_t) / n * 1e3 if n > 0 else float("nan")
        self.samples.append(Sample(round(now - self._t0, 3), round(self._memory(), 2), round(ms, 3), frames,
                                   resets, passes))
        self._last_t, self._last_frames = now, frames
        self._next += self.every * max(1, math.ceil((now - self._next) / self.every))  # a fixed grid


def fit(xs: list[float], ys: list[float]) -> tuple[float, float, float]:
    """Least-squares line y = a + b x: (b, a, standard error of b); nan where too few points."""
    n = len(xs)
    if n < 2:
        return math.nan, (ys[0] if ys else math.nan), math.nan
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return math.nan, my, math.nan
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx
    a = my - b * mx
    if n < 3:
        return b, a, math.inf
    r = [y - a - b * x for x, y in zip(xs, ys, strict=True)]
    ss = sum(e * e for e in r)
    se = math.sqrt(ss / (n - 2) / sxx)
    # neighbouring samples are not independent: the frame time wanders with the run's state for
    # tens of seconds. With lag-1 correlation rho of the residuals the slope's
    # error grows by sqrt((1 + rho) / (1 - rho)) (an AR(1) series); a kiosk run's 2-minute CI soak
    # read a +1342 %/h "trend" (31 -> 45 -> 39 ms) at rho 0.49.
    if n >= 4 and ss > 0:
        rho = min(0.9, sum(r[i] * r[i + 1] for i in range(n - 1)) / ss)
        if rho > 0:
            se *= math.sqrt((1 + rho) / (1 - rho))
    return b, a, se


def t95(dof: int) -> float:
    """Two-sided 95 % Student t for `dof` degrees of freedom (table, rounded up between rows)."""
    if dof <= 0:
        return math.inf
    keys = sorted(T95)
    return next((T95[k] for k in keys if k >= dof), 1.96)


def analyse(samples: list[Sample], warmup_s: float, limits: dict | None = None) -> dict:
    """Trends after the warm-up, per hour, with their 95 % intervals and the verdict."""
    lim = dict(LIMITS, **(limits or {}))
    use = [s for s in samples if s.t_s > warmup_s and math.isfinite(s.frame_ms)]
    hours = [s.t_s / 3600.0 for s in use]
    rss_b, _, rss_se = fit(hours, [s.rss_mb for s in use])
    ft_b, _, ft_se = fit(hours, [s.frame_ms for s in use])
    mean_ms = sum(s.frame_ms for s in use) / len(use) if use else math.nan
    k = t95(len(use) - 2)
    drift = 100.0 * ft_b / mean_ms if mean_ms and mean_ms > 0 else math.nan
    drift_lo = 100.0 * (ft_b - k * ft_se) / mean_ms if mean_ms and mean_ms > 0 else math.nan
    rss_lo = rss_b - k * rss_se
    enough = len(use) >= 3
    out = {
        "samples_used": len(use),
        "rss_mb_first": use[0].rss_mb if use else None, "rss_mb_last": use[-1].rss_mb if use else None,
        "rss_slope_mb_per_h": _num(rss_b), "rss_slope_low_mb_per_h": _num(rss_lo),
        "frame_ms_mean": _num(mean_ms), "frame_ms_drift_pct_per_h": _num(drift),
        "frame_ms_drift_low_pct_per_h": _num(drift_lo),
        "resets": samples[-1].resets if samples else 0,
        "limits": lim,
    }
    failures = []
    if not enough:
        failures.append(f"only {len(use)} samples after the warm-up (need 3)")
    else:
        if rss_lo > lim["rss_mb_per_h"]:
            failures.append(f"memory grows {rss_b:.1f} MB/h (limit {lim['rss_mb_per_h']:g})")
        if drift_lo > lim["frame_ms_drift_pct_per_h"]:
            failures.append(f"frame time drifts {drift:.1f} %/h (limit {lim['frame_ms_drift_pct_per_h']:g})")
    out["pass"] = not failures
    out["failures"] = failures
    return out


def _num(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else round(v, 4)


def report(samples: list[Sample], warmup_s: float, **info) -> dict:
    """The JSON document a soak run writes."""
    return {"format": "waterdrop-soak", "version": 1, **info, "warmup_s": warmup_s,
            **analyse(samples, warmup_s), "samples": [asdict(s) for s in samples]}


def plot(doc: dict, path: str) -> None:
    """Two panels against minutes: RSS and mean frame time, the warm-up shaded, the trend drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = doc["samples"]
    t = [x["t_s"] / 60.0 for x in s]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for ax, key, label, slope in ((axes[0], "rss_mb", "RSS (MB)", doc["rss_slope_mb_per_h"]),
                                  (axes[1], "frame_ms", "frame time (ms)", doc["frame_ms_drift_pct_per_h"])):
        ax.plot(t, [x[key] for x in s], "o-", ms=3)
        ax.axvspan(0, doc["warmup_s"] / 60.0, color="0.9", label="warm-up")
        ax.set_ylabel(label)
        unit = "MB/h" if key == "rss_mb" else "%/h"
        ax.set_title(f"{label}: trend {slope if slope is not None else 'n/a'} {unit}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("minutes")
    verdict = "PASS" if doc["pass"] else "FAIL: " + "; ".join(doc["failures"])
    fig.suptitle(f"soak {doc.get('source', '')}: {verdict}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
