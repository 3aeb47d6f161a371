"""Tracker and classifier timing: `python -m gestures.bench [--json] [--zoom | --scheduled]`.

Times HandTracker.observe per frame on real 640x480 clips of the shared media (one and two
hands allowed) and the pure gesture layer (Interaction.update) per frame; `--scheduled` compares
MediaPipe's landmarker and the scheduled tracker's schedules on the same generated clips.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from gestures.evaluate import media_dir

CLIPS = ("derived/synth_wave_1p5hz.avi", "clips/intelsv__asl_please.mkv")


def bench_tracker(path: str, num_hands: int = 2, warmup: int = 5) -> dict:
    from gestures.sources import open_source
    from gestures.tracker import HandTracker

    ms, cpu, hands = [], [], 0
    with open_source(path) as src, HandTracker(num_hands=num_hands) as tr:
        for i, fr in enumerate(src):
            t0, c0 = time.perf_counter(), time.process_time()
            h = tr.observe(fr)
            dt, dc = time.perf_counter() - t0, time.process_time() - c0
            if i >= warmup:
                ms.append(1000.0 * dt)
                cpu.append(1000.0 * dc)
                hands += bool(h)
        size, api = src.size, tr.api
    a = np.array(ms)
    return {"clip": os.path.basename(path), "width": size[0], "height": size[1], "num_hands": num_hands,
            "api": api, "frames": len(a), "frames_with_hand": hands,
            "ms_median": round(float(np.median(a)), 2), "ms_mean": round(float(a.mean()), 2),
            "ms_p95": round(float(np.percentile(a, 95)), 2),
            # CPU time of this process per frame (all threads): less sensitive to other load
            "cpu_ms_median": round(float(np.median(cpu)), 2)}


def bench_zoom(media, num_hands: int = 1, seed: int = 3, clips: int = 3) -> list[dict]:
    """Tracker cost on the generated far clips with the smallest hands (1280x720): the main
    landmarker alone (picture scaled to 640 wide) against it with the small-hand finder
    (gestures/zoom.py); wall and CPU ms per frame, frames with a hand, frames per mode."""
    from gestures import tuning, tuning_eval

    rows = []
    for clip in sorted(tuning.clips("far", seed, 9), key=lambda c: c.palm)[:clips]:  # the smallest hands
        frames = tuning.render_clip(clip, "far", media, tuning_eval._patch(media, clip.still))
        for kind in ("plain", "zoom"):
            tr = tuning_eval.make_tracker(kind, num_hands)
            ms, cpu, seen = [], [], 0
            try:
                for k, img in enumerate(frames):
                    t0, c0 = time.perf_counter(), time.process_time()
                    seen += bool(tr.observe_image(img, k / 30.0))
                    ms.append(1000.0 * (time.perf_counter() - t0))
                    cpu.append(1000.0 * (time.process_time() - c0))
                modes = dict(getattr(tr, "stats", {}))
            finally:
                tr.close()
            a, c = np.array(ms[5:]), np.array(cpu[5:])
            rows.append({"clip": clip.name, "palm_px_at_480": round(clip.palm, 1), "tracker": kind,
                         "frames": len(frames), "frames_with_hand": seen,
                         "ms_mean": round(float(a.mean()), 1),
                         "ms_p95": round(float(np.percentile(a, 95)), 1),
                         "ms_max": round(float(a.max()), 1), "cpu_ms_mean": round(float(c.mean()), 1),
                         "cpu_ms_max": round(float(c.max()), 1), "modes": modes})
    return rows


# the scheduled tracker's schedules --scheduled can compare: the one before the still-hand skip
# and the refine margin, the one before the creeping reading's re-run, the one before the look
# back for a hand just found, and the default; "plain" is MediaPipe's landmarker (num_hands=2,
# the picture scaled to 640 wide), as the reports' --tracker plain
SCHEDULES = {"v7": {"skip_still": False, "refine_margin": 0.0}, "v13": {"probe": False},
             "v16": {"look_back": 0.0}, "now": {}}
COMPARED = ("plain", "now")  # --scheduled's default


def _tracker(name: str, models):
    from gestures import scheduled, tuning_eval

    if name == "plain":
        return tuning_eval.make_tracker("plain", 2)
    return scheduled.ScheduledTracker(models=models, **SCHEDULES[name])


def bench_scheduled(media, sets: tuple[str, ...] = ("dim", "near", "far"), seed: int = 1, clips: int = 6,
                    reps: int = 2, names: tuple[str, ...] = COMPARED) -> list[dict]:
    """Trackers (`names`: "plain" or a schedule of SCHEDULES) on the same rendered tuning clips,
    one after the other on each clip (the order alternating), so that their CPU times are side by
    side: CPU ms per frame mean / p95 / max and (scheduled) model runs per frame."""
    from gestures import scheduled, tuning, tuning_eval

    bad = [n for n in names if n != "plain" and n not in SCHEDULES]
    if bad or not names:
        raise ValueError(f"unknown tracker {', '.join(bad) or '(none)'}: plain, {', '.join(SCHEDULES)}")
    rendered = [tuning.render_clip(c, s, media, tuning_eval._patch(media, c.still))
                for s in sets for c in tuning.clips(s, seed, clips)]
    models = scheduled.MediaPipeModels()
    cpu: dict[str, list[float]] = {k: [] for k in names}
    runs: dict[str, dict] = {k: {} for k in names}
    try:
        for rep in range(reps):
            for ci, frames in enumerate(rendered):
                order = list(names) if (rep + ci) % 2 == 0 else list(names)[::-1]
                for name in order:
                    tr = _tracker(name, models)
                    try:
                        for k, img in enumerate(frames):
                            c0 = time.process_time()
                            tr.observe_image(img, k / 30.0)
                            cpu[name].append(1000.0 * (time.process_time() - c0))
                    finally:
                        if name == "plain":
                            tr.close()  # (the scheduled ones share `models`)
                    for key, v in getattr(tr, "stats", {"frames": len(frames)}).items():
                        runs[name][key] = runs[name].get(key, 0) + v
    finally:
        models.close()
    return [_bench_row(name, cpu[name], runs[name], sets, seed, len(rendered)) for name in names]


def _bench_row(name: str, cpu: list[float], runs: dict, sets, seed: int, clips: int) -> dict:
    a, n = np.array(cpu), max(runs.get("frames", 0), 1)
    row = {"schedule": name, "sets": ",".join(sets), "seed": seed, "clips": clips, "frames": n,
           "cpu_ms_mean": round(float(a.mean()), 2), "cpu_ms_p95": round(float(np.percentile(a, 95)), 1),
           "cpu_ms_max": round(float(a.max()), 1)}
    if "landmarks" in runs:
        row["landmarks_per_frame"] = round(runs["landmarks"] / n, 3)
        row["detect_per_frame"] = round(runs["detect"] / n, 3)
    return row


def bench_interaction(frames: int = 3000) -> dict:
    from gestures.interaction import Interaction
    from gestures.types import HandObservation

    rng = np.random.default_rng(0)
    base = rng.uniform(0.4, 0.6, (21, 3))
    inter = Interaction()
    t0 = time.perf_counter()
    for i in range(frames):
        lm = base + [0.05 * np.sin(i / 5), 0, 0]
        inter.update(i / 30, [HandObservation(lm, lm, (640, 480))])
    return {"interaction_us_per_frame": round(1e6 * (time.perf_counter() - t0) / frames, 1)}


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--zoom", action="store_true",
                    help="the small-hand finder against the main landmarker on generated far clips")
    ap.add_argument("--scheduled", action="store_true",
                    help="the scheduled tracker's schedules side by side on generated tuning clips")
    ap.add_argument("--seed", type=int, default=1, help="with --scheduled: the tuning seed of the clips")
    ap.add_argument("--compare", default=",".join(COMPARED),
                    help=f"with --scheduled: the trackers, plain and/or {', '.join(SCHEDULES)}")
    args = ap.parse_args()
    media = media_dir()
    if media is None:
        raise SystemExit("shared media not found: set WATERDROP_MEDIA")
    if args.scheduled:
        load = [round(v, 2) for v in os.getloadavg()]
        names = tuple(n.strip() for n in args.compare.split(",") if n.strip())
        try:
            rows = bench_scheduled(media, seed=args.seed, names=names)
        except ValueError as e:
            raise SystemExit(f"waterdrop: error: --compare: {e}") from None
        print(json.dumps({"load_avg_before": load, "load_avg": [round(v, 2) for v in os.getloadavg()],
                          "scheduled": rows}, indent=None if args.json else 1))
        return
    if args.zoom:
        rows = bench_zoom(media)
        print(json.dumps({"load_avg": [round(v, 2) for v in os.getloadavg()], "zoom": rows}, indent=None
                         if args.json else 1))
        return
    rows = [bench_tracker(str(media / c), n) for c in CLIPS for n in (1, 2)]
    out = {"cpus": os.cpu_count(), "load_avg": [round(v, 2) for v in os.getloadavg()], "tracker": rows,
           **bench_interaction()}
    if args.json:
        print(json.dumps(out))
        return
    print(f"cpus {out['cpus']}, load average {out['load_avg']}")
    for r in rows:
        print(f"{r['clip']:32s} {r['width']}x{r['height']} num_hands={r['num_hands']} ({r['api']}): "
              f"wall median {r['ms_median']} ms, mean {r['ms_mean']} ms, p95 {r['ms_p95']} ms; "
              f"CPU median {r['cpu_ms_median']} ms; {r['frames']} frames "
              f"({r['frames_with_hand']} with a hand)")
    print(f"gesture layer (filter + classifiers + state machine): {out['interaction_us_per_frame']} us/frame")


if __name__ == "__main__":
    main()
