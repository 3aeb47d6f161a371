"""Builds the parts a run needs from a scene and the command line: source, tracker, fluid,
renderer, interaction, and the kiosk loop itself. Shared by `run`, `render` and `soak`.

Order matters for bad input: everything cheap is checked (scene, source, output path) before
Taichi starts or a kernel compiles.
"""

from __future__ import annotations

import logging
import sys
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

    idx = camera_index(spec)
    if idx is not None and not camera_device_present(idx):
        # Asking OpenCV for a camera that is not plugged in prints two warnings each time;
        # the kiosk asks every few seconds, so look for the device file first.
        raise UserError(f"cannot open camera {idx} (no /dev/video{idx}: none attached)")
    try:
        src = _open(spec)
    except (ValueError, OSError) as e:
        raise UserError(source_error(spec, e)) from None
    if check and not getattr(src, "is_live", False):
        try:
            check_file_source(spec)
        except (ValueError, OSError) as e:
            src.close()
            raise UserError(source_error(spec, e)) from None
    return src


def source_error(spec: str, e: BaseException) -> str:
    """One line for a source that failed, naming the source when the error itself does not."""
    if isinstance(e, UnicodeDecodeError):
        return f"{spec}: not a landmark recording (not UTF-8 text at byte {e.start})"
    msg = " ".join(str(e).split()) or type(e).__name__
    return msg if Path(spec).name in msg or spec in msg else f"{spec}: {msg}"


def camera_index(spec: str) -> int | None:
    """N for "webcam:N"; None for other sources; UserError for a malformed camera spec."""
    if not spec.startswith("webcam:"):
        return None
    try:
        idx = int(spec.split(":", 1)[1])
    except ValueError:
        raise UserError(f"bad camera spec {spec!r}: use webcam:N, e.g. webcam:0") from None
    if idx < 0:
        raise UserError(f"bad camera spec {spec!r}: N must be >= 0")
    return idx


def camera_device_present(index: int) -> bool:
    """False only where Linux device files show that camera N is not there."""
    dev = Path("/dev")
    if not sys.platform.startswith("linux") or not dev.is_dir():
        return True
    return (dev / f"video{index}").exists()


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


def configure_camera(scene) -> None:
    """Capture size, exposure and gain from the scene's [gestures] camera keys, for every camera
    opened from now on (see gestures/camera.py)."""
    from gestures.camera import CameraSettings
    from gestures.sources import configure_cameras

    configure_cameras(CameraSettings.from_dict(scene.data.get("gestures")))


def make_tracker(hands: int = 2, kind: str = "scheduled"):
    """The kiosk's hand tracker (also `record`'s, `doctor`'s and `gestures SOURCE`'s).

    "scheduled" (the default, gestures/scheduled.py): one followed hand every frame and one more
    model run every third frame, the hands reported as it tracks them; on the generated sets it
    scores better than MediaPipe's landmarker on dim and far (near: one event behind on two of
    three seed sets) at 0.6-0.7x its CPU time (see gestures/README.md). `hands` does not change
    it: it already costs about what the landmarker with `num_hands=1` does, and still looks for a
    second hand (a visitor's while a bystander's is followed). "plain": MediaPipe's landmarker
    with `num_hands=hands`; it is also the fallback when the scheduled tracker's graphs cannot be
    built (a MediaPipe without the legacy runtime).
    """
    from gestures.tracker import HandTracker

    if kind not in ("scheduled", "plain"):
        raise UserError(f"unknown tracker {kind!r}: scheduled or plain")
    if kind == "scheduled":
        try:
            from gestures.scheduled import ScheduledTracker

            tracker = ScheduledTracker()
            log.info("hand tracker: scheduled (gestures/scheduled.py)")
            return tracker
        except Exception as e:  # noqa: BLE001 - fall back to the landmarker, said once
            log.warning("scheduled hand tracker unavailable (%s: %s); using MediaPipe's landmarker",
                        type(e).__name__, e)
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
        try:
            renderer = Renderer(rc, spacing=cfg.spacing)
        except (ValueError, OSError) as e:  # an environment image that is not one, and the like
            raise UserError(f"{sc.path}: {e}") from None
    t2 = time.perf_counter()
    log.info("scene %s: %d particles, backend %s; built sim in %.2f s, renderer in %.2f s",
             sc.name, fluid.n, sim.backend.backend(), t1 - t0, t2 - t1)
    return Parts(sc, fluid, renderer, {"sim": t1 - t0, "render": t2 - t1})


def interaction_factory(sc):
    from gestures.interaction import Interaction

    mapping = sc.control_mapping()
    return lambda: Interaction(mapping=mapping)


def hud_function():
    from render.hud import draw_hud

    def hud(img, lines, skeleton, hint, **inset):
        return draw_hud(img, lines, skeleton=skeleton, hint=hint, **inset)

    return hud


def build_kiosk(sc, parts: Parts, feed, pacer, *, sink=None, hud: bool = True, keep_records: bool = False,
                **loop_options):
    """The kiosk loop of a scene, for `run`, `render` and `soak` alike: the scene's interaction,
    HUD (unless `hud` is False or the scene turns it off), container drive and density limit.
    loop_options go to app.loop.Kiosk as they are (pace_wall, present_size, on_frame)."""
    from app.loop import ContainerDrive, Kiosk

    k = sc.kiosk
    return Kiosk(fluid=parts.fluid, feed=feed, make_interaction=interaction_factory(sc), pacer=pacer,
                 renderer=parts.renderer, sink=sink, hud=hud_function() if (hud and k.hud) else None,
                 hint=k.hint, keep_records=keep_records, accepted_density_error=sc.accepted_density_error,
                 drive=ContainerDrive(k.container_max_speed, k.container_max_accel), **loop_options)
