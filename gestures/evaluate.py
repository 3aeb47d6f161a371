"""Labelled clips and the precision / recall / latency report (`python -m app gestures --report`).

Labelled set: composited clips made at run time from real stills over real backgrounds (exact
onsets known), the two derived clips of the shared media, one real clip of a hand reaching toward
the camera (push, onset read off the video), and the ASL signer clips (except `thanks`, which
looks like a push) as real negatives. Other shared clips are run and listed
without labels. Needs cv2 and MediaPipe.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gestures import synth
from gestures.interaction import ControlMapping, Interaction
from gestures.synth import ClipSpec

log = logging.getLogger(__name__)

# an event matches an expected gesture when it comes this soon after the onset
MATCH_BEFORE_S, MATCH_AFTER_S = 0.1, 2.5

OPEN_A = "four__15a73593-b13e-4a1b-99bb-51775cfdfc42.jpg"
OPEN_B = "four__105f8f8e-ccd6-45a0-b22a-e314930bc13e.jpg"
OPEN_C = "four__0c960166-75b0-4c1b-a3cc-2ddbd5a21703.jpg"
OPEN_D = "four__07fdea90-1102-4419-a3af-b394cb29531b.jpg"
CLOSED = "call__044768ad-1709-44ba-b041-c2f8cbe4c166.jpg"  # only the little finger out
BG_BOOK, BG_PLEASE = "intelsv__asl_book.mkv", "intelsv__asl_please.mkv"
BG_WALK, BG_SISTER = "intelsv__asl_walk.mkv", "intelsv__asl_sister.mkv"
BG_DARK = "mps__gesture_recognizer_android_test_video.mp4"


def media_dir() -> Path | None:
    """The shared media folder: $WATERDROP_MEDIA, else ../shared/media next to the repository."""
    env = os.environ.get("WATERDROP_MEDIA")
    p = Path(env) if env else Path(__file__).resolve().parents[2] / "shared" / "media"
    return p if (p / "MANIFEST.md").is_file() else None


def visit_motion() -> tuple[synth.Motion, float, float]:
    """The wave -> drag -> push visit used for the shipped recording: motion, push onset, length."""
    push_at = 5.6
    m = synth.visit(wave_hz=1.5, wave_s=2.0, drag=2.0, push_at=push_at, push_s=0.5, push_k=1.8)
    return m, push_at, 6.8


def synthetic_specs() -> list[ClipSpec]:
    w, z, s = synth.wave, synth.zoom, synth.swipe
    vm, push_at, vlen = visit_motion()
    return [
        ClipSpec("wave_1.5hz_shift", OPEN_A, BG_BOOK, w(1.5, amp=0.8, rot=10), 3.0, [("wave", 0.3)], 80),
        ClipSpec("wave_1hz_wide", OPEN_B, BG_PLEASE, w(1.0, amp=1.2), 3.5, [("wave", 0.3)], 60),
        ClipSpec("wave_2.5hz_pivot", OPEN_C, BG_DARK, w(2.5, amp=0.2, rot=30), 2.5, [("wave", 0.3)], 70),
        ClipSpec("wave_2hz_small_hand", OPEN_D, BG_WALK, w(2.0, amp=1.0), 3.0, [("wave", 0.3)], 45),
        ClipSpec("wave_0.8hz_large", OPEN_A, BG_SISTER, w(0.8, amp=1.2), 4.0, [("wave", 0.3)], 75),
        ClipSpec("push_fast", OPEN_A, BG_BOOK, z(1.0, 1.8, 0.8, 1.3), 2.5, [("push", 0.8)], 60),
        ClipSpec("push_long", OPEN_B, BG_PLEASE, z(1.0, 2.2, 0.6, 1.8), 2.5, [("push", 0.6)], 50),
        ClipSpec("push_small_hand", OPEN_C, BG_DARK, z(1.0, 1.6, 0.6, 1.0), 2.0, [("push", 0.6)], 45),
        ClipSpec("visit_wave_drag_push", OPEN_A, BG_BOOK, vm, vlen, [("wave", 0.3), ("push", push_at)], 70),
        ClipSpec("wave_off_the_edge", OPEN_B, BG_WALK, w(1.2, amp=1.5), 4.0, [("wave", 0.3)], 100,
                 centre=(420, 260)),
        ClipSpec("neg_pull_away", OPEN_A, BG_BOOK, z(1.8, 1.0, 0.6, 1.2), 2.5, [], 60),
        ClipSpec("neg_vertical_wave", OPEN_B, BG_PLEASE, w(1.5, amp=1.0, vertical=True), 3.0, [], 60),
        ClipSpec("neg_two_swipes", OPEN_A, BG_WALK, s(4.0, 0.3, 0.9, back=(2.1, 2.7)), 3.0, [], 55),
        ClipSpec("neg_slow_drift", OPEN_C, BG_SISTER, s(3.0, 0.0, 3.0), 3.0, [], 60),
        ClipSpec("neg_too_slow_wave", OPEN_D, BG_BOOK, w(0.4, amp=1.5), 5.0, [], 60),
        ClipSpec("neg_still_hand", OPEN_D, BG_DARK, synth.still, 2.5, [], 70),
        ClipSpec("neg_closed_hand_wave", CLOSED, BG_PLEASE, w(1.5, amp=0.8), 3.0, [], 70),
    ]


def heldout_specs() -> list[ClipSpec]:
    """Clips made after the thresholds were fixed, from other stills and backgrounds, to check
    that the numbers carry over (not used for tuning; `--heldout` in the report)."""
    w, z, s = synth.wave, synth.zoom, synth.swipe
    a = "four__249c5023-6106-447a-84ac-17eb4713731b.jpg"
    b = "four__06aa70cc-a12a-4b1e-85cf-e54d44c19a3a.jpg"
    c = "tfjs__hands.jpg"  # backs of two hands
    small = "four__116292ef-5947-4d6c-a479-630ebb8a1050.jpg"
    school, no, yes = "intelsv__asl_school.mkv", "intelsv__asl_no.mkv", "intelsv__asl_yes.mkv"
    dnd = "aifdg__dndv1.gif"
    visit = synth.visit(wave_hz=1.8, wave_s=1.5, drag=1.5, push_at=4.8, push_s=0.4, push_k=1.6)
    return [
        ClipSpec("ho_wave_1.2hz", a, school, w(1.2, amp=0.7, rot=5), 3.5, [("wave", 0.3)], 70),
        ClipSpec("ho_wave_2.8hz_pivot", b, no, w(2.8, amp=0.1, rot=25), 2.5, [("wave", 0.3)], 75),
        ClipSpec("ho_wave_back_of_hand", c, yes, w(1.8, amp=0.9), 3.0, [("wave", 0.3)], 60),
        ClipSpec("ho_push_0.7s", a, yes, z(1.0, 2.0, 0.7, 1.4), 2.5, [("push", 0.7)], 55),
        ClipSpec("ho_push_small_blurry", small, school, z(1.0, 1.7, 0.6, 1.1), 2.0, [("push", 0.6)], 40),
        ClipSpec("ho_visit", b, yes, visit, 5.8, [("wave", 0.3), ("push", 4.8)], 65),
        ClipSpec("ho_neg_pull", b, dnd, z(2.0, 1.0, 0.5, 1.0), 2.0, [], 50),
        ClipSpec("ho_neg_vertical_2hz", a, no, w(2.0, amp=0.8, vertical=True), 3.0, [], 65),
        ClipSpec("ho_neg_drift", c, school, s(2.0, 0.8, 2.8), 3.0, [], 60),
    ]


@dataclass
class ClipResult:
    name: str
    kind: str  # "synthetic" | "derived" | "real" | "negative" | "unlabelled"
    frames: int
    frames_with_hand: int
    events: list[tuple[float, str]]
    truth: list[tuple[str, float]] | None
    ms_per_frame: float
    matched: list[tuple[str, float, float]] = field(default_factory=list)  # (gesture, onset, latency)
    false: list[tuple[float, str]] = field(default_factory=list)
    missed: list[tuple[str, float]] = field(default_factory=list)

    def score(self) -> None:
        if self.truth is None:
            return
        used = set()
        for g, onset in self.truth:
            hit = next((k for k, (t, e) in enumerate(self.events) if k not in used and e == g
                        and onset - MATCH_BEFORE_S <= t <= onset + MATCH_AFTER_S), None)
            if hit is None:
                self.missed.append((g, onset))
            else:
                used.add(hit)
                self.matched.append((g, onset, self.events[hit][0] - onset))
        self.false = [ev for k, ev in enumerate(self.events) if k not in used]

    def to_dict(self) -> dict:
        truth = None if self.truth is None else [{"gesture": g, "onset": o} for g, o in self.truth]
        return {"clip": self.name, "kind": self.kind, "frames": self.frames,
                "frames_with_hand": self.frames_with_hand, "ms_per_frame": round(self.ms_per_frame, 2),
                "events": [{"t": t, "gesture": g} for t, g in self.events],
                "expected": truth,
                "latency_s": [{"gesture": g, "latency": round(lat, 3)} for g, _, lat in self.matched],
                "ok": self.ok}

    @property
    def ok(self) -> bool:
        return self.truth is None or (not self.false and not self.missed)


def run_frames(frames: Iterable, tracker, name: str, kind: str, truth) -> ClipResult:
    """Tracks and classifies a sequence of Frame objects."""
    inter = Interaction(ControlMapping())
    events, n, seen, spent = [], 0, 0, 0.0
    for fr in frames:
        t0 = time.perf_counter()
        hands = tracker.observe(fr)
        spent += time.perf_counter() - t0
        out = inter.update(fr.t, hands, frame=fr.index)
        events += [(round(e.t, 3), e.gesture) for e in out.events]
        n += 1
        seen += bool(hands)
    r = ClipResult(name, kind, n, seen, events, truth, 1000.0 * spent / max(n, 1))
    r.score()
    return r


def _tracker():
    from gestures.tracker import HandTracker

    return HandTracker()


def make_synthetic(spec: ClipSpec, media: Path, fps: float = 30.0) -> list[np.ndarray]:
    """Renders one composited clip (BGR frames, 640x480)."""
    import cv2

    still = cv2.imread(str(media / "stills" / spec.still))
    if still is None:
        raise OSError(f"cannot read still {spec.still}")
    with _tracker() as tr:
        hands = tr.observe_image(still, 0.0)
    if not hands:
        raise RuntimeError(f"no hand found in still {spec.still}")
    patch = synth.cut_hand(still, max(hands, key=lambda h: h.palm_width))
    bg = synth.read_frames(media / "clips" / spec.background, limit=int(spec.seconds * fps))
    return synth.render(patch, bg, spec.motion, spec.seconds, fps, spec.centre, spec.base_pw)


def run_synthetic(spec: ClipSpec, media: Path) -> ClipResult:
    from gestures.sources import ArraySource

    src = ArraySource(make_synthetic(spec, media), 30.0, spec.name)
    kind = "heldout" if spec.name.startswith("ho_") else "synthetic"
    with _tracker() as tr:
        return run_frames(src, tr, spec.name, kind, spec.truth)


def run_file(path: Path, kind: str, truth) -> ClipResult:
    from gestures.sources import open_source

    with open_source(str(path)) as src, _tracker() as tr:
        return run_frames(src, tr, path.name, kind, truth)


def labelled_files(media: Path) -> list[tuple[Path, str, list]]:
    out = [(media / "derived" / "synth_wave_1p5hz.avi", "derived", [("wave", 0.0)]),
           (media / "derived" / "synth_push_zoom1to2.2.avi", "derived", [("push", 0.5)]),
           # a real hand reaching toward the camera; onset = frame 19, where its palm starts to grow
           (media / "clips" / "mps__hand_landmarker_android_test_video.mp4", "real", [("push", 0.76)])]
    for p in sorted((media / "clips").glob("intelsv__asl_*.mkv")):
        if p.stem != "intelsv__asl_thanks":
            out.append((p, "negative", []))
    return out


def unlabelled_files(media: Path) -> list[Path]:
    labelled = {p for p, _, _ in labelled_files(media)}
    return [p for p in sorted((media / "clips").iterdir())
            if p.suffix in (".mp4", ".gif", ".mkv") and p not in labelled]


def _job(job: tuple) -> ClipResult:
    """One clip, by name or path (picklable, for worker processes)."""
    what, media, a, b, c = job
    if what == "spec":
        spec = {s.name: s for s in synthetic_specs() + heldout_specs()}[a]
        r = run_synthetic(spec, Path(media))
    else:
        r = run_file(Path(a), b, c)
    log.info("%s: %s", r.name, r.events)
    return r


def evaluate(media: Path, synthetic: bool = True, files: bool = True, unlabelled: bool = False,
             heldout: bool = False, workers: int = 1) -> list[ClipResult]:
    """Runs the chosen clips (each with its own tracker) and scores them, in a fixed order.

    workers > 1 spreads the clips over that many fresh processes; results are the same, only the
    per-clip ms/frame then includes the contention between them.
    """
    specs = (synthetic_specs() if synthetic else []) + (heldout_specs() if heldout else [])
    jobs = [("spec", str(media), s.name, None, None) for s in specs]
    if files:
        jobs += [("file", str(media), str(p), kind, truth) for p, kind, truth in labelled_files(media)]
    if unlabelled:
        jobs += [("file", str(media), str(p), "unlabelled", None) for p in unlabelled_files(media)]
    if workers <= 1:
        return [_job(j) for j in jobs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawn: fresh interpreters, never a fork of a process that already runs MediaPipe threads
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        return list(pool.map(_job, jobs))


def summary(results: list[ClipResult]) -> dict:
    out = {}
    for g in ("wave", "push"):
        tp = sum(1 for r in results for m in r.matched if m[0] == g)
        fp = sum(1 for r in results if r.truth is not None for e in r.false if e[1] == g)
        fn = sum(1 for r in results for m in r.missed if m[0] == g)
        lat = [m[2] for r in results for m in r.matched if m[0] == g]
        out[g] = {"tp": tp, "fp": fp, "fn": fn,
                  "precision": tp / (tp + fp) if tp + fp else None,
                  "recall": tp / (tp + fn) if tp + fn else None,
                  "latency_mean_s": float(np.mean(lat)) if lat else None,
                  "latency_max_s": float(np.max(lat)) if lat else None}
    ms = [r.ms_per_frame for r in results if r.frames]
    out["clips"] = len(results)
    out["ms_per_frame_median"] = float(np.median(ms)) if ms else None
    return out


def write_clip(name: str, out: str | Path, media: Path | None = None) -> Path:
    """Writes one labelled composited clip as a 30 fps MJPG .avi (every frame intra-coded)."""
    import cv2

    media = media or media_dir()
    if media is None:
        raise OSError("shared media not found: set WATERDROP_MEDIA")
    specs = {s.name: s for s in synthetic_specs() + heldout_specs()}
    if name not in specs:
        raise ValueError(f"unknown clip {name!r}; known: {', '.join(specs)}")
    frames = make_synthetic(specs[name], media)
    out = Path(out)
    size = (frames[0].shape[1], frames[0].shape[0])
    w = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, size)
    for f in frames:
        w.write(f)
    w.release()
    return out


def format_report(results: list[ClipResult]) -> str:
    lines = [f"{'clip':32s} {'kind':10s} {'hand':>9s} {'ms/f':>5s}  events -> verdict"]
    for r in results:
        ev = " ".join(f"{g}@{t:.2f}" for t, g in r.events) or "-"
        if r.truth is None:
            verdict = "(unlabelled)"
        else:
            exp = " ".join(f"{g}@{o:.2f}" for g, o in r.truth) or "none"
            verdict = ("ok" if r.ok else "WRONG") + f" (expected {exp})"
        lines.append(f"{r.name[:32]:32s} {r.kind:10s} {r.frames_with_hand:4d}/{r.frames:<4d} "
                     f"{r.ms_per_frame:5.1f}  {ev} -> {verdict}")
    s = summary(results)
    for g in ("wave", "push"):
        d = s[g]
        f = lambda v, fmt: "n/a" if v is None else format(v, fmt)  # noqa: E731
        lines.append(f"{g}: precision {f(d['precision'], '.3f')} recall {f(d['recall'], '.3f')} "
                     f"(tp {d['tp']} fp {d['fp']} fn {d['fn']}); latency onset->event mean "
                     f"{f(d['latency_mean_s'], '.2f')} s max {f(d['latency_max_s'], '.2f')} s")
    return "\n".join(lines)


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description="Write one of the labelled composited clips to a video file.")
    ap.add_argument("clip", help="clip name, e.g. visit_wave_drag_push")
    ap.add_argument("out", help="output .avi")
    a = ap.parse_args()
    print(write_clip(a.clip, a.out))
