"""Builds the parts a run needs from a scene and the command line: source, tracker, fluid,
renderer, interaction. Shared by `run` and `render`.

Order matters for bad input: everything cheap is checked (scene, source, output path) before
Taichi starts or a kernel compiles.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

from app import scene as scenes
from app.errors import UserError

log = logging.getLogger("waterdrop")

RECORDINGS = scenes.REPO_ROOT / "recordings"


def bundled_recording() -> Path | None:
    """The landmark recording that ships for demos and attract mode (the kiosk scene names it)."""
    try:
        rec = scenes.load(scenes.DEFAULT_SCENE, check_parts=False).kiosk.attract_recording
    except UserError:
        rec = None
    if rec is not None and rec.is_file():
        return rec
    found = sorted(RECORDINGS.glob("*.jsonl"))
    return found[0] if found else None


def open_source(spec: str, *, check: bool = False):
    """gestures.sources.open_source with its errors turned into one clear line.

    check: read a file source through once first (a recording's every line; a video's every
    frame, against the frame count in its header), so a malformed or truncated file fails now,
    before anything is built, not half way through a run.
    """
    from gestures.sources import open_source as _open

    try:
        src = _open(spec)
    except (ValueError, OSError) as e:
        raise UserError(str(e) or f"cannot open source {spec}") from None
    if check and not getattr(src, "is_live", False):
        try:
            check_file_source(spec)
        except (ValueError, OSError) as e:
            src.close()
            raise UserError(str(e) or f"cannot read source {spec}") from None
    return src


def check_file_source(spec: str) -> int:
    """Frames in a recording or video, reading it all; raises ValueError/OSError when it is broken."""
    p = Path(spec)
    if p.suffix.lower() == ".jsonl":
        from gestures.recording import read_recording

        _, frames = read_recording(p)
        if not frames:
            raise ValueError(f"recording {spec} has no frames")
        return len(frames)
    if not p.is_file():
        raise FileNotFoundError(f"source {spec} not found")
    import cv2

    cap = cv2.VideoCapture(str(p))
    try:
        if not cap.isOpened():
            raise ValueError(f"cannot open video {spec} (not a video, or an unsupported codec)")
        declared = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        n = 0
        while cap.grab():
            n += 1
    finally:
        cap.release()
    if n == 0:
        raise ValueError(f"video {spec} has no readable frames (corrupt or empty)")
    # Containers that store a frame count (mp4, avi, mkv) and decode fewer frames are cut short.
    if declared > 0 and p.suffix.lower() != ".gif" and n < declared - 1:
        raise ValueError(f"video {spec} is truncated or corrupt: {n} of {declared} frames readable")
    return n


def resolve_source(spec: str) -> str:
    """'auto': the first camera when one opens, else the bundled recording."""
    if spec != "auto":
        return spec
    try:
        src = open_source("webcam:0")
    except UserError as e:
        log.info("no camera (%s); playing the bundled recording", e)
    else:
        src.close()
        return "webcam:0"
    rec = bundled_recording()
    if rec is None:
        raise UserError("no camera and no recording in recordings/; give --source")
    return str(rec)


def needs_tracker(spec: str) -> bool:
    return not spec.lower().endswith(".jsonl")


def make_tracker(hands: int = 2):
    from gestures.tracker import HandTracker

    try:
        return HandTracker(num_hands=hands)
    except Exception as e:  # noqa: BLE001 - a missing model is bad set-up, said in one line
        raise UserError(f"hand tracker unavailable: {e}") from None


def pick_scene(spec: str, *, exact: bool = False):
    """Load the scene, initialise Taichi, and switch to the CPU variant when there is no GPU."""
    from sim import backend

    sc = scenes.load(spec)
    name = backend.init()
    if not exact and not backend.is_gpu() and sc.cpu_variant:
        log.info("no GPU (backend %s): using scene %s instead of %s", name, sc.cpu_variant, sc.name)
        sc = scenes.load(sc.cpu_variant)
    return sc


@dataclass
class Parts:
    scene: object
    fluid: object
    renderer: object | None
    build_s: dict


def build_parts(sc, *, render: bool = True, size: tuple[int, int] | None = None) -> Parts:
    import sim

    t0 = time.perf_counter()
    cfg = sc.physics()
    try:
        fluid = sim.build(cfg)
    except sim.ConfigError as e:
        raise UserError(f"{sc.path}: {e}") from None
    t1 = time.perf_counter()
    renderer = None
    if render:
        from render import Renderer

        rc = sc.render_config()
        if size is not None:
            rc = rc.with_size(*size)
        renderer = Renderer(rc, spacing=cfg.spacing)
    t2 = time.perf_counter()
    log.info("scene %s: %d particles, backend %s; built sim in %.2f s, renderer in %.2f s",
             sc.name, fluid.n, sim.backend.backend(), t1 - t0, t2 - t1)
    return Parts(sc, fluid, renderer, {"sim": t1 - t0, "render": t2 - t1})


def interaction_factory(sc):
    from gestures.interaction import Interaction

    mapping = sc.control_mapping()
    return lambda: Interaction(mapping=mapping)


def hud_function():
    try:
        from render.hud import draw_hud
    except ImportError:
        log.warning("render.hud not available; using a plain text overlay")
        draw_hud = plain_hud

    def hud(img, lines, skeleton, hint):
        return draw_hud(img, lines, skeleton=skeleton, hint=hint)

    return hud


def plain_hud(img, lines, skeleton=None, hint=None):
    """Text lines top left, the hint at the bottom (cv2), used when render.hud is absent."""
    import cv2

    img = img.copy()
    scale = max(img.shape[0] / 720.0, 0.3)
    for i, line in enumerate(lines):
        y = int((22 + 22 * i) * scale * 1.4)
        cv2.putText(img, line, (int(8 * scale), y), cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale * 1.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
    if hint:
        cv2.putText(img, hint, (int(8 * scale), img.shape[0] - int(12 * scale)), cv2.FONT_HERSHEY_SIMPLEX,
                    0.6 * scale * 1.4, (255, 255, 200), 1, cv2.LINE_AA)
    return img
