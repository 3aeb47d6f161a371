"""Tracks the generated tuning sets (tuning.py) and scores the classifiers on them, per set.

Tracking is the slow part (MediaPipe on a loaded CPU), so the landmarks of each clip are cached
outside the repository ($WATERDROP_GESTURE_CACHE, default /tmp/waterdrop-gesture-cache), keyed
by the clip's parameters and the tracker; classifying a cached set takes a second, so thresholds
can be tried on many seeds. Needs cv2 and MediaPipe for clips not yet cached.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from gestures import tuning
from gestures.config import DEFAULT, GestureConfig
from gestures.evaluate import ClipResult
from gestures.interaction import ControlMapping, Interaction
from gestures.types import HandObservation

log = logging.getLogger(__name__)

CACHE_VERSION = "3"  # 3: the generated hands cut out along their outline
FPS = 30.0
# plain: MediaPipe's landmarker on a 640-wide picture; scheduled: our own detection schedule
# (gestures.scheduled) on the same picture; zoom: the plain one plus the small-hand finder
# scheduled-lite: the same schedule with the lite landmark model
# scheduled-v14: the schedule of version 14 (a lost hand looked for in its last square as it was)
# scheduled-v15: that of version 15 (no second try on a detection's square enlarged)
# scheduled-v16: that of version 16 (no look back for a hand just found)
TRACKERS = ("plain", "scheduled", "scheduled-lite", "scheduled-v14", "scheduled-v15", "scheduled-v16", "zoom")
# part of the cache key: a changed tracker tracks again (15: the lost hand's square 1.3x; 16: a
# detection's square that gave no hand tried again 1.7x as large, for a hand it was too small for;
# 21: a hand just found looked for in the frames before; 17-20 were tries, their tags taken)
VERSIONS = {"zoom": "4", "scheduled": "21", "scheduled-lite": "21"}
TAGS = {"scheduled-v14": "scheduled14", "scheduled-v15": "scheduled15",  # the cache tags of their runs
        "scheduled-v16": "scheduled16"}


def _tag(tracker_kind: str) -> str:
    return TAGS.get(tracker_kind, f"{tracker_kind}{VERSIONS.get(tracker_kind, '')}")


@dataclass
class Tracked:
    """Hands per frame of one clip, and the tracker's wall time per frame (ms)."""

    name: str
    kind: str  # "labelled" | "negative"
    truth: list[tuple[str, float]]
    hands: list[list[HandObservation]]
    ms: list[float]
    cpu_ms: list[float] | None = None  # CPU time of the tracking process per frame (all threads)


def cache_dir() -> Path:
    p = Path(os.environ.get("WATERDROP_GESTURE_CACHE", "/tmp/waterdrop-gesture-cache"))
    p.mkdir(parents=True, exist_ok=True)
    return p


def _key(*parts) -> str:
    return hashlib.sha1(repr((CACHE_VERSION,) + parts).encode()).hexdigest()[:16]


def _load(path: Path, name: str, kind: str, truth) -> Tracked | None:
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    size = tuple(d["size"])
    hands = [[HandObservation.from_dict(h, size) for h in fr] for fr in d["hands"]]
    return Tracked(name, kind, truth, hands, d["ms"], d.get("cpu_ms"))


def _save(path: Path, tr: Tracked, size: tuple[int, int]) -> None:
    d = {"size": list(size), "ms": [round(m, 2) for m in tr.ms],
         "cpu_ms": None if tr.cpu_ms is None else [round(m, 2) for m in tr.cpu_ms],
         "hands": [[h.to_dict() for h in fr] for fr in tr.hands]}
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(d))
    tmp.replace(path)


def make_tracker(kind: str, num_hands: int):
    """The tracker of a report: 'plain' (MediaPipe's landmarker, pictures scaled to 640 wide) or
    'zoom' (the same plus the small-hand finder on the full picture)."""
    from gestures.tracker import HandTracker

    if kind == "plain":
        return ScaledTracker(HandTracker(num_hands=num_hands))
    if kind.startswith("scheduled"):
        from gestures.scheduled import LOOK_BACK_S, RETRY_SCALE, SEEK_SCALE, ScheduledTracker

        # it scales the picture for the detector itself
        old = kind in ("scheduled-v14", "scheduled-v15")
        return ScheduledTracker(landmark_model="lite" if kind == "scheduled-lite" else "full",
                                seek_scale=1.0 if kind == "scheduled-v14" else SEEK_SCALE,
                                retry_scale=1.0 if old else RETRY_SCALE,
                                look_back=0.0 if old or kind == "scheduled-v16" else LOOK_BACK_S)
    from gestures.zoom import ZoomTracker

    return ZoomTracker(num_hands=num_hands)


class ScaledTracker:
    """A tracker fed the picture scaled down to max_width (a camera set to 640x480)."""

    def __init__(self, tracker, max_width: int = 640) -> None:
        self.tracker, self.max_width = tracker, max_width

    def observe_image(self, bgr: np.ndarray, t: float) -> list[HandObservation]:
        import cv2

        h, w = bgr.shape[:2]
        if w > self.max_width:
            bgr = cv2.resize(bgr, (self.max_width, int(round(h * self.max_width / w))),
                             interpolation=cv2.INTER_AREA)
        return self.tracker.observe_image(bgr, t)

    def close(self) -> None:
        self.tracker.close()


def _track(frames: list[np.ndarray], tracker_kind: str, num_hands: int) -> tuple[list, list, list]:
    tr = make_tracker(tracker_kind, num_hands)
    hands, ms, cpu = [], [], []
    try:
        for i, img in enumerate(frames):
            t0, c0 = time.perf_counter(), time.process_time()
            hands.append(tr.observe_image(img, i / FPS))
            ms.append(1000.0 * (time.perf_counter() - t0))
            cpu.append(1000.0 * (time.process_time() - c0))
    finally:
        tr.close()
    # landmarks are stored in the full picture's normalised coordinates
    size = (frames[0].shape[1], frames[0].shape[0])
    hands = [[replace(h, image_size=size) for h in fr] for fr in hands]
    return hands, ms, cpu


def _patch(media: Path, still: str):
    """The hand cut out of a still (its landmarks found once and cached)."""
    import cv2

    from gestures import synth

    img = cv2.imread(str(media / "stills" / still))
    if img is None:
        raise OSError(f"cannot read still {still}")
    path = cache_dir() / f"still-{_key(still)}.json"
    size = (img.shape[1], img.shape[0])
    if path.is_file():
        h = HandObservation.from_dict(json.loads(path.read_text()), size)
    else:
        from gestures.tracker import HandTracker

        with HandTracker() as tr:
            found = tr.observe_image(img, 0.0)
        if not found:
            raise RuntimeError(f"no hand found in still {still}")
        h = max(found, key=lambda o: o.palm_width)
        path.write_text(json.dumps(h.to_dict()))
    return synth.cut_hand(img, h, outline=True)


def _kinds(tracker_kind: str) -> list[str]:
    """'scheduled,plain': the first is reported, the others tracked on the same rendered frames
    (rendering a far clip costs more than tracking it) and cached for a later report."""
    kinds = [k.strip() for k in tracker_kind.split(",") if k.strip()]
    bad = [k for k in kinds if k not in TRACKERS]
    if bad or not kinds:
        known = ", ".join(TRACKERS)
        raise ValueError(f"--tracker: unknown tracker {', '.join(bad) or '(none)'} (known: {known})")
    return kinds


def _cached_or_tracked(paths: dict[str, Path], name: str, kind: str, truth, render,
                       num_hands: int) -> Tracked:
    """The first kind's Tracked; every kind not cached is tracked on one rendering and saved."""
    got = {k: _load(p, name, kind, truth) for k, p in paths.items()}
    first = next(iter(paths))
    if all(v is not None for v in got.values()):
        return got[first]
    frames = render()
    size = (frames[0].shape[1], frames[0].shape[0])
    for k, path in paths.items():
        if got[k] is None:
            hands, ms, cpu = _track(frames, k, num_hands)
            got[k] = Tracked(name, kind, truth, hands, ms, cpu)
            _save(path, got[k], size)
    return got[first]


def track_clip(set_name: str, seed: int, index: int, media: Path, tracker_kind: str,
               num_hands: int) -> Tracked:
    """One generated clip of a set, tracked (or read from the cache); `tracker_kind` may name
    several trackers (see _kinds)."""
    clip = tuning.clips(set_name, seed, index + 1)[index]
    paths = {}
    for k in _kinds(tracker_kind):
        parts = (set_name, clip.name, clip.still, clip.background, clip.palm, clip.centre, clip.appear_at,
                 sorted(clip.look.items()), clip.seconds, _tag(k), num_hands)
        paths[k] = cache_dir() / f"clip-{clip.name}-{_key(*parts)}.json"
    render = lambda: tuning.render_clip(clip, set_name, media, _patch(media, clip.still))  # noqa: E731
    return _cached_or_tracked(paths, clip.name, "labelled", clip.truth, render, num_hands)


def signer_files(media: Path) -> list[Path]:
    """The ASL signer clips used as negatives (all but `thanks`, whose sign is a forward push)."""
    found = sorted((media / "clips").glob("intelsv__asl_*.mkv"))
    return [p for p in found if p.stem != "intelsv__asl_thanks"]


def track_signer(set_name: str, path: Path, tracker_kind: str, num_hands: int) -> Tracked:
    """A real signer clip as the set's camera sees it, tracked (or read from the cache)."""
    from gestures import camera_sim, synth

    look = tuning.SETS[set_name]
    drawn = tuning.signer_look(set_name)
    name = f"{set_name}_{path.stem.replace('intelsv__', '')}"
    paths = {}
    for k in _kinds(tracker_kind):
        parts = (set_name, path.name, sorted(drawn.items()), look.size, look.scene_scale, _tag(k), num_hands)
        paths[k] = cache_dir() / f"signer-{name}-{_key(*parts)}.json"

    def render() -> list[np.ndarray]:
        frames = synth.read_frames(path, size=(640, 480))
        return camera_sim.degrade_clip(frames, look.size, drawn, look.scene_scale, seed=len(name))
    return _cached_or_tracked(paths, name, "negative", [], render, num_hands)


def _job(job: tuple) -> Tracked:
    what, set_name, a, b, media, tracker_kind, num_hands = job
    if what == "clip":
        return track_clip(set_name, a, b, Path(media), tracker_kind, num_hands)
    return track_signer(set_name, Path(a), tracker_kind, num_hands)


def track_sets(sets: list[str], seeds: list[int], n: int, media: Path, tracker_kind: str = "plain",
               num_hands: int = 2, signers: bool = True, workers: int = 1) -> dict[str, list[Tracked]]:
    """Every clip of every set (n per seed) and, with signers, the set's signer negatives."""
    jobs = [("clip", s, seed, i, str(media), tracker_kind, num_hands)
            for s in sets for seed in seeds for i in range(n)]
    if signers:
        jobs += [("signer", s, str(p), None, str(media), tracker_kind, num_hands)
                 for s in sets if s != "noisy" for p in signer_files(media)]
    if workers <= 1:
        done = [_job(j) for j in jobs]
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            done = list(pool.map(_job, jobs))
    out: dict[str, list[Tracked]] = {s: [] for s in sets}
    for j, tr in zip(jobs, done, strict=True):
        out[j[1]].append(tr)
    return out


def classify(tr: Tracked, cfg: GestureConfig = DEFAULT) -> ClipResult:
    """Runs the gesture layer on a tracked clip and scores it against its truth."""
    inter = Interaction(ControlMapping(), cfg)
    events = []
    for i, hands in enumerate(tr.hands):
        out = inter.update(i / FPS, hands, frame=i)
        events += [(round(e.t, 3), e.gesture) for e in out.events]
    r = ClipResult(tr.name, tr.kind, len(tr.hands), sum(1 for h in tr.hands if h), events, tr.truth,
                   float(np.mean(tr.ms)) if tr.ms else 0.0)
    r.score()
    return r


def set_summary(results: list[ClipResult], ms: list[float], cpu_ms: list[float] | None = None) -> dict:
    """Precision, recall, false events and latency of one set; tracker cost over its frames."""
    from gestures.evaluate import summary

    s = summary(results)
    neg = [r for r in results if r.kind == "negative"]
    neg_min = sum(r.frames for r in neg) / FPS / 60.0
    neg_false = sum(len(r.events) for r in neg)
    gen_false = sum(len(r.false) for r in results if r.kind == "labelled")
    row = {"clips": sum(1 for r in results if r.kind == "labelled"), "signer_clips": len(neg),
           "false_events": gen_false, "signer_false": neg_false,
           "signer_minutes": round(neg_min, 2),
           "signer_false_per_min": round(neg_false / neg_min, 2) if neg_min else None}
    for g in ("wave", "push"):
        lat = [m[2] for r in results for m in r.matched if m[0] == g]
        row[g] = {k: s[g][k] for k in ("tp", "fp", "fn", "precision", "recall")}
        row[g]["latency_median_s"] = round(float(np.median(lat)), 3) if lat else None
    a = np.array(ms) if ms else np.zeros(1)
    c = np.array(cpu_ms) if cpu_ms else None
    row["tracker_ms"] = {"mean": round(float(a.mean()), 1), "p95": round(float(np.percentile(a, 95)), 1),
                         "max": round(float(a.max()), 1),
                         "cpu_mean": round(float(c.mean()), 1) if c is not None else None,
                         "cpu_p95": round(float(np.percentile(c, 95)), 1) if c is not None else None,
                         "cpu_max": round(float(c.max()), 1) if c is not None else None}
    return row


def report(tracked: dict[str, list[Tracked]], cfg: GestureConfig = DEFAULT) -> dict:
    out = {}
    for s, trs in tracked.items():
        results = [classify(t, cfg) for t in trs]
        cpu = [m for t in trs if t.cpu_ms for m in t.cpu_ms]
        row = set_summary(results, [m for t in trs for m in t.ms], cpu)
        row["per_clip"] = results
        out[s] = row
    return out


def format_table(rep: dict, details: bool = False) -> str:
    f = lambda v: "  n/a" if v is None else f"{v:5.2f}"  # noqa: E731
    lines = ["| set | clips | wave P / R | push P / R | false events | signers: false (per min) "
             "| wave / push latency s (median) | tracker wall ms mean / p95 / max "
             "| CPU ms mean / p95 / max |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s, r in rep.items():
        w, p, ms = r["wave"], r["push"], r["tracker_ms"]
        sig = f"{r['signer_false']} in {r['signer_minutes']:.1f} min ({r['signer_false_per_min']})" \
            if r["signer_clips"] else "-"
        lines.append(f"| {s} | {r['clips']} | {f(w['precision'])} / {f(w['recall'])} | "
                     f"{f(p['precision'])} / {f(p['recall'])} | {r['false_events']} | {sig} | "
                     f"{f(w['latency_median_s'])} / {f(p['latency_median_s'])} | "
                     f"{ms['mean']} / {ms['p95']} / {ms['max']} | "
                     f"{ms['cpu_mean'] or 'n/a'} / {ms['cpu_p95'] or 'n/a'} / {ms['cpu_max'] or 'n/a'} |")
    if details:
        for s, r in rep.items():
            for c in r["per_clip"]:
                if not c.ok:
                    ev = " ".join(f"{g}@{t:.2f}" for t, g in c.events) or "-"
                    exp = " ".join(f"{g}@{o:.2f}" for g, o in c.truth) or "none"
                    lines.append(f"  {s}: {c.name}: hand {c.frames_with_hand}/{c.frames}, "
                                 f"events {ev}, expected {exp}")
    return "\n".join(lines)


def parse_sets(text: str) -> list[str]:
    """A comma-separated list of the generated sets' names (gestures.tuning.SETS)."""
    sets = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in sets if s not in tuning.SETS]
    if bad or not sets:
        known = ", ".join(tuning.SETS)
        raise ValueError(f"--sets: unknown set {', '.join(bad) or '(none)'} (known: {known})")
    return sets


def parse_seeds(text: str) -> list[int]:
    """'tuning', 'heldout' or a comma-separated list of seeds."""
    named = {"tuning": tuning.TUNING_SEEDS, "heldout": tuning.HELDOUT_SEEDS}
    if text in named:
        return list(named[text])
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        seeds = []
    if not seeds:
        raise ValueError(f"--seeds: expected 'tuning', 'heldout' or seeds like 1,2, got {text!r}")
    return seeds


def main(argv: list[str] | None = None) -> int:
    """`python -m gestures.tuning_eval [--seeds tuning|heldout|1,2] [--clips 18] [--sets near,far,dim]`:
    the per-set table over several seeds (the app's `gestures --report` takes one seed)."""
    import argparse
    import sys

    from gestures.evaluate import media_dir

    ap = argparse.ArgumentParser(prog="python -m gestures.tuning_eval")
    ap.add_argument("--seeds", default="tuning", help="tuning | heldout | comma-separated seeds")
    ap.add_argument("--clips", type=int, default=tuning.CLIPS_PER_SEED, help="clips per set and seed")
    ap.add_argument("--sets", default="near,far,dim")
    ap.add_argument("--tracker", default="scheduled",
                    help="scheduled (the kiosk's, default) | plain | zoom; a list (scheduled,plain) also "
                         "tracks the others on the same frames, for their own report later")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-signers", action="store_true")
    ap.add_argument("--details", action="store_true", help="list every clip that went wrong")
    args = ap.parse_args(argv)
    media = media_dir()
    try:
        sets = parse_sets(args.sets)
        seeds = parse_seeds(args.seeds)
        _kinds(args.tracker)
        if args.clips <= 0:
            raise ValueError("--clips must be a positive number")
        if media is None:
            raise ValueError("shared media not found: set WATERDROP_MEDIA or put it at ../shared/media")
    except ValueError as e:
        print(f"waterdrop: error: {e}", file=sys.stderr)
        return 2
    tracked = track_sets(sets, seeds, args.clips, media, args.tracker, signers=not args.no_signers,
                         workers=max(args.workers, 1))
    print(f"seeds {','.join(map(str, seeds))}, tracker {_kinds(args.tracker)[0]}, {args.clips} clips per set "
          "and seed")
    print(format_table(report(tracked), details=args.details))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
