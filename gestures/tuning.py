"""Generated tuning sets: near, far, dim and noisy visits, made at run time from the shared media.

Each set is drawn from a seed: a real hand still (cut out along its landmarks, as in synth.py)
moves over frames of a real background clip by a random wave, push, early push (a push right
after the hand comes into the picture), a whole visit, or a negative (vertical wave, drift,
pull away, still hand, single swipe, closed-hand wave, too slow a wave). The set decides the
picture: palm size, capture size, exposure (motion blur), light, sensor noise, JPEG and focus
blur. The ASL signer clips, degraded the same way, are the real negatives of each set.

Nothing here is stored in the repository; `clips(set, seed, n)` gives the same clips for the
same arguments on every machine (numpy's seeded generator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gestures import synth

# Stills with an open hand the tracker finds (HaGRID-style "four" frames), and a closed one.
OPEN_STILLS = (
    "four__15a73593-b13e-4a1b-99bb-51775cfdfc42.jpg", "four__105f8f8e-ccd6-45a0-b22a-e314930bc13e.jpg",
    "four__0c960166-75b0-4c1b-a3cc-2ddbd5a21703.jpg", "four__07fdea90-1102-4419-a3af-b394cb29531b.jpg",
    "four__249c5023-6106-447a-84ac-17eb4713731b.jpg",
)
CLOSED_STILL = "call__044768ad-1709-44ba-b041-c2f8cbe4c166.jpg"
BACKGROUNDS = ("intelsv__asl_book.mkv", "intelsv__asl_please.mkv", "intelsv__asl_walk.mkv",
               "intelsv__asl_sister.mkv", "intelsv__asl_school.mkv", "intelsv__asl_no.mkv",
               "mps__gesture_recognizer_android_test_video.mp4")


@dataclass(frozen=True)
class Look:
    """How a set's camera sees the scene; each range is drawn per clip."""

    palm: tuple[float, float]  # palm width in pixels at 640x480 (scaled with the capture height)
    size: tuple[int, int] = (640, 480)
    exposure: tuple[float, float] = (1 / 250, 1 / 120)  # s: the hand's motion blurs over it
    light: tuple[float, float] = (1.0, 1.0)  # brightness after the camera's gain
    noise: tuple[float, float] = (1.0, 2.0)  # sensor noise, grey levels (sigma)
    jpeg: tuple[int, int] = (0, 0)  # JPEG quality (0: none)
    defocus: tuple[float, float] = (0.0, 0.0)  # Gaussian sigma in pixels at 640x480
    scene_scale: float = 1.0  # the background (signers) shrunk by this: farther away


# Seeds of the report: thresholds are set on TUNING_SEEDS only; HELDOUT_SEEDS are scored once they
# are fixed (an 18-clip seed holds 12 labelled clips: 5-7 waves and 5-7 pushes, visits counted in both).
TUNING_SEEDS = (1, 2, 3, 4, 5, 6)
HELDOUT_SEEDS = (7, 8, 9, 10)
CLIPS_PER_SEED = 18

SETS: dict[str, Look] = {
    "near": Look(palm=(40, 177)),
    "far": Look(palm=(20, 80), size=(1280, 720), scene_scale=0.6),
    # a dim hall: auto-exposure runs long (blur), gain lifts the noise, the picture stays dark
    "dim": Look(palm=(30, 120), exposure=(1 / 60, 1 / 30), light=(0.4, 0.6), noise=(2.5, 4.0)),
    "noisy": Look(palm=(30, 120), noise=(5.0, 9.0), jpeg=(25, 60), defocus=(0.6, 1.4)),
}


@dataclass
class TuningClip:
    name: str
    still: str
    background: str
    motion: synth.Motion
    seconds: float
    truth: list[tuple[str, float]]
    palm: float  # base palm width at 640x480
    centre: tuple[float, float]  # fraction of the frame
    appear_at: float = 0.0  # the hand comes into the picture (from below) at this time
    look: dict = field(default_factory=dict)  # drawn exposure, light, noise, jpeg, defocus
    seed: int = 0


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    lo, hi = lo_hi
    return float(lo if hi <= lo else rng.uniform(lo, hi))


def _positive(kind: str, rng: np.random.Generator):
    """(motion, seconds, truth, appear_at) of one labelled gesture clip."""
    if kind == "wave":
        hz = _u(rng, (0.8, 2.6))
        amp, rot = (_u(rng, (0.6, 1.3)), _u(rng, (0, 12))) if rng.random() < 0.7 else \
            (_u(rng, (0.1, 0.3)), _u(rng, (20, 32)))
        start = _u(rng, (0.3, 0.8))
        return synth.wave(hz, amp=amp, rot=rot, start=start), start + 2.6, [("wave", start)], 0.0
    if kind == "push":
        t0, dur, k = _u(rng, (0.6, 1.0)), _u(rng, (0.3, 0.8)), _u(rng, (1.5, 2.1))
        return synth.zoom(1.0, k, t0, t0 + dur), t0 + dur + 1.0, [("push", t0)], 0.0
    if kind == "early_push":  # the hand comes up into view and pushes within 0.5 s
        ta, lag, dur, k = _u(rng, (0.3, 0.6)), _u(rng, (0.2, 0.5)), _u(rng, (0.3, 0.6)), _u(rng, (1.5, 2.0))
        t0 = ta + lag
        return synth.zoom(1.0, k, t0, t0 + dur), t0 + dur + 1.0, [("push", t0)], ta
    # a whole visit: wave, drag, push
    hz, push_s = _u(rng, (1.0, 2.2)), _u(rng, (0.3, 0.6))
    m = synth.visit(wave_hz=hz, wave_s=2.0, drag=_u(rng, (1.0, 2.0)), push_at=5.4, push_s=push_s,
                    push_k=_u(rng, (1.5, 1.9)))
    return m, 6.6, [("wave", 0.3), ("push", 5.4)], 0.0


def _negative(kind: str, rng: np.random.Generator):
    w, z, s = synth.wave, synth.zoom, synth.swipe
    if kind == "vertical":
        return w(_u(rng, (1.0, 2.2)), amp=_u(rng, (0.6, 1.1)), vertical=True), 3.0
    if kind == "drift":
        return s(_u(rng, (2.0, 3.5)), 0.3, 3.0), 3.2
    if kind == "pull":
        t0 = _u(rng, (0.5, 0.9))
        return z(_u(rng, (1.6, 2.0)), 1.0, t0, t0 + _u(rng, (0.4, 0.8))), 2.5
    if kind == "still":
        return synth.still, 2.5
    if kind == "swipe":
        return s(_u(rng, (2.5, 4.0)), 0.4, 0.4 + _u(rng, (0.4, 0.7))), 2.5
    return w(_u(rng, (0.3, 0.45)), amp=_u(rng, (1.0, 1.5))), 4.5  # too slow to be a wave


# Kinds come in this order from a random start, so any 6 labelled clips in a row hold at least
# two waves and two pushes (a set drawn kind by kind at random could lack one).
POSITIVE = ("wave", "push", "wave", "early_push", "wave", "visit", "push")
NEGATIVE = ("vertical", "drift", "pull", "still", "swipe", "slow", "closed")


# Where a hand reaches around its palm centre, in palm widths (x left/right, y up to the
# fingertips and down past the wrist): the open stills' landmarks span x -1.2..1.2, y -1.7..1.0.
HAND_EXTENT = ((-1.3, 1.3), (-1.8, 1.1))


def in_view(motion: synth.Motion, seconds: float, palm: float, centre: tuple[float, float],
            size: tuple[int, int]) -> tuple[float, tuple[float, float]]:
    """The drawn palm and centre made to keep the whole hand inside the picture for the whole
    motion: the palm shrunk only as far as the motion needs, the centre moved the least. (A
    near wave 1.3 palm widths wide with a 160 px palm swung the hand half out of the frame, so
    the set measured the cut-off hand, not the tracker on a hand in view.)"""
    W, H = size
    ts = np.arange(0.0, seconds, 1 / 30.0)
    m = np.array([motion(float(t)) for t in ts])  # dx, dy, rot, scale
    (x0, x1), (y0, y1) = HAND_EXTENT
    lo_x, hi_x = (m[:, 0] + x0 * m[:, 3]).min(), (m[:, 0] + x1 * m[:, 3]).max()
    lo_y, hi_y = (m[:, 1] + y0 * m[:, 3]).min(), (m[:, 1] + y1 * m[:, 3]).max()
    px = palm * H / 480.0  # base palm width in capture pixels
    fit = min(W / (hi_x - lo_x), H / (hi_y - lo_y))
    if px > fit:
        px, palm = fit, fit * 480.0 / H

    def inside(c: float, lo: float, hi: float, n: int) -> float:  # unchanged (bit for bit) if inside
        return c if lo <= c * n <= hi else float(np.clip(c * n, lo, hi)) / n
    cx = inside(centre[0], -lo_x * px, W - hi_x * px, W)
    return palm, (cx, inside(centre[1], -lo_y * px, H - hi_y * px, H))


def clips(set_name: str, seed: int, n: int) -> list[TuningClip]:
    """n clips of one set (2/3 labelled), the same for the same (set, seed); a smaller n gives
    the first clips of a larger one."""
    look = SETS[set_name]
    rng = np.random.default_rng([seed, sorted(SETS).index(set_name)])
    start_pos, start_neg = int(rng.integers(len(POSITIVE))), int(rng.integers(len(NEGATIVE)))
    out = []
    for i in range(n):
        positive = i % 3 != 2
        kind = POSITIVE[(start_pos + i - i // 3) % len(POSITIVE)] if positive \
            else NEGATIVE[(start_neg + i // 3) % len(NEGATIVE)]
        still = OPEN_STILLS[int(rng.integers(len(OPEN_STILLS)))]
        if positive:
            motion, seconds, truth, appear = _positive(kind, rng)
        elif kind == "closed":
            motion, seconds, truth, appear = synth.wave(1.5, amp=0.8), 3.0, [], 0.0
            still = CLOSED_STILL
        else:
            (motion, seconds), truth, appear = _negative(kind, rng), [], 0.0
        palm = math.exp(_u(rng, (math.log(look.palm[0]), math.log(look.palm[1]))))
        if kind in ("push", "early_push", "visit"):
            palm = min(palm, look.palm[1] / 1.6)  # room to grow
        drawn = {"exposure": _u(rng, look.exposure), "light": _u(rng, look.light),
                 "noise": _u(rng, look.noise), "jpeg": int(_u(rng, look.jpeg)),
                 "defocus": _u(rng, look.defocus)}
        centre = (_u(rng, (0.3, 0.7)), _u(rng, (0.35, 0.6)))
        palm, centre = in_view(motion, seconds, palm, centre, look.size)
        out.append(TuningClip(f"{set_name}{seed}_{i:02d}_{kind}", still,
                              BACKGROUNDS[int(rng.integers(len(BACKGROUNDS)))], motion, seconds, truth,
                              palm, centre, appear, drawn, seed * 1000 + i))
    return out


def render_clip(clip: TuningClip, set_name: str, media: Path, patch: synth.HandPatch) -> list[np.ndarray]:
    """The clip's frames (uint8 BGR at the set's capture size, 30 fps)."""
    from gestures import camera_sim

    look = SETS[set_name]
    fps = 30.0
    n = int(round(clip.seconds * fps))
    bg = synth.read_frames(media / "clips" / clip.background, limit=n)
    bg = [camera_sim.fit_background(b, look.size, look.scene_scale) for b in bg]
    rng = np.random.default_rng(clip.seed)
    base_pw = clip.palm * look.size[1] / 480.0
    out = []
    for i in range(n):
        img = camera_sim.compose(patch, bg[i % len(bg)], clip.motion, i / fps, clip.look["exposure"],
                                 clip.centre, base_pw, clip.appear_at)
        out.append(camera_sim.develop(img, clip.look, rng))
    return out


def signer_look(set_name: str) -> dict:
    """The drawn camera of a set's signer negatives (the middle of each range)."""
    look = SETS[set_name]
    return {"exposure": 0.0, "light": sum(look.light) / 2, "noise": sum(look.noise) / 2,
            "jpeg": int(sum(look.jpeg) / 2), "defocus": sum(look.defocus) / 2}
