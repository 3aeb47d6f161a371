"""`waterdrop record --source SRC --out FILE.jsonl [--video FILE.mp4] [--force] [--frames N]`.

Tracks the hands of a visitor (camera or video) and writes a landmark recording (JSON Lines,
gestures.recording); the video is saved too only when asked. Both files are written under a
temporary name and moved into place at the end, and an existing file is kept unless --force.
On a camera, Ctrl-C ends the recording and keeps what was recorded.
"""

from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path

from app.errors import UserError

log = logging.getLogger("waterdrop.record")


def register(sub) -> None:
    p = sub.add_parser("record", help="record a visitor's hand landmarks (and, when asked, the video)",
                       description="Track hands from a camera or video; write a .jsonl landmark recording.")
    p.add_argument("--source", required=True, help="webcam:N | video file")
    p.add_argument("--out", required=True, help="landmark recording to write (.jsonl)")
    p.add_argument("--video", default=None, help="also save the camera frames to this video (.mp4 or .avi)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--frames", type=int, default=None, help="stop after N frames")
    p.set_defaults(func=_run)


def _check_out(path: str, exts: tuple[str, ...], force: bool, what: str) -> Path:
    p = Path(path)
    if p.suffix.lower() not in exts:
        raise UserError(f"{what} {path} must end in {' or '.join(exts)}")
    if p.exists() and not force:
        raise UserError(f"{path} exists; use --force to overwrite it")
    if p.is_dir():
        raise UserError(f"{path} is a folder")
    if not p.parent.resolve().is_dir():
        raise UserError(f"folder {p.parent} does not exist")
    return p


class _VideoOut:
    """cv2.VideoWriter to a temporary file, renamed into place by finish()."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        import cv2

        self.path = path
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        self.tmp = Path(tmp)
        fourcc = cv2.VideoWriter_fourcc(*("MJPG" if path.suffix.lower() == ".avi" else "mp4v"))
        self.w = cv2.VideoWriter(str(self.tmp), fourcc, fps, size)
        if not self.w.isOpened():
            self.tmp.unlink(missing_ok=True)
            raise UserError(f"cannot write video {path}")

    def write(self, img) -> None:
        self.w.write(img)

    def finish(self) -> None:
        self.w.release()
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(self.tmp, 0o666 & ~mask)
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        self.w.release()
        self.tmp.unlink(missing_ok=True)


def _outputs(args):
    """The checked recording and video paths."""
    if args.frames is not None and args.frames <= 0:
        raise UserError("--frames must be a positive number")
    out = _check_out(args.out, (".jsonl",), args.force, "recording")
    video = _check_out(args.video, (".mp4", ".avi"), args.force, "video") if args.video else None
    if video is not None and video.resolve() == out.resolve():
        raise UserError("--video and --out must be different files")
    if args.source.lower().endswith(".jsonl"):
        raise UserError("record needs a camera or a video as --source, not a recording")
    return out, video


def _record_frames(src, tracker, writer, vout, frames: int | None) -> tuple[int, int]:
    """Track, write and log gestures frame by frame; (frames written, frames with a hand)."""
    from gestures.interaction import Interaction

    inter = Interaction()
    n = seen = 0
    try:
        for fr in src:
            if frames is not None and n >= frames:
                break
            hands = tracker.observe(fr)
            writer.write(fr.index, fr.t, hands)
            if vout is not None:
                vout.write(fr.image)
            o = inter.update(fr.t, hands, frame=fr.index)
            for ev in o.events:
                log.info("t=%.2f frame %d: %s -> %s", ev.t, fr.index, ev.gesture, o.state)
            n += 1
            seen += bool(hands)
    except KeyboardInterrupt:
        if not src.is_live:
            raise
        log.info("stopped by Ctrl-C")
    return n, seen


def _run(args) -> int:
    from gestures.recording import RecordingWriter
    from gestures.sources import open_source

    out, video = _outputs(args)
    try:
        src = open_source(args.source)
    except (ValueError, OSError) as e:
        raise UserError(str(e)) from None
    tracker = vout = writer = None
    try:
        from app.wiring import make_tracker

        tracker = make_tracker()  # the kiosk's own, so a replay gives the events the kiosk saw
        writer = RecordingWriter(out, fps=src.fps, image_size=src.size, source=args.source, force=args.force,
                                 tracker=f"mediapipe {tracker.api}")
        vout = _VideoOut(video, src.fps, src.size) if video else None
        n, seen = _record_frames(src, tracker, writer, vout, args.frames)
        if n == 0:
            raise UserError(f"{args.source}: no frames recorded")
        writer.close()
        if vout is not None:
            vout.finish()
        log.info("wrote %s: %d frames, hand in %d (%.0f%%)%s", out, n, seen, 100.0 * seen / n,
                 f"; video {video}" if video else "")
    except BaseException as e:
        if writer is not None:
            writer.abort()
        if vout is not None:
            vout.abort()
        if isinstance(e, (ValueError, OSError)):
            raise UserError(str(e)) from None
        raise
    finally:
        if tracker is not None:
            tracker.close()
        src.close()
    return 0
