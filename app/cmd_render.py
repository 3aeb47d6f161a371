"""`waterdrop render SOURCE --scene S --out FILE.mp4`: offline render of a recording or video.

Every source frame becomes one output frame at the source's rate (a fixed slow-motion factor,
1 unless --slow-motion says otherwise), so the same input gives the same video. Progress goes to
stderr: a bar on a terminal, a line every few seconds elsewhere. A source that turns out
truncated or malformed half way leaves no output file.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from app import scene as scenes
from app import sinks, wiring
from app.cmd_run import _Fmt, _positive_int, add_common, pacer_for, run_loop, use_thread
from app.errors import UserError


def register(sub) -> None:
    p = sub.add_parser("render", help="offline render of a recording or video to an mp4",
                       description=__doc__, formatter_class=_Fmt)
    p.add_argument("source", help="FILE.jsonl (landmark recording) or a video file")
    add_common(p)
    p.add_argument("--out", required=True, help="the mp4 to write")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--frames", type=_positive_int, help="only the first N frames")
    p.add_argument("--json", action="store_true", help="print a summary object on stdout")
    p.set_defaults(func=_run, realtime=False)


def frame_count(spec: str) -> int | None:
    """Frames in a recording (lines after the header) or a video (container metadata)."""
    p = Path(spec)
    if p.suffix.lower() == ".jsonl":
        with open(p, "rb") as f:
            return max(sum(1 for line in f if line.strip()) - 1, 0)
    import cv2

    cap = cv2.VideoCapture(str(p))
    try:
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    finally:
        cap.release()
    return n if n > 0 else None


class Progress:
    """A progress bar redrawn in place on a terminal; elsewhere (a log file, a pipe, CI) a plain
    line every `every` seconds, so logs hold no carriage-return frames."""

    def __init__(self, total: int | None, stream=None, *, every: float = 5.0,
                 tty: bool | None = None) -> None:
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else tty
        self.every = 0.2 if self.tty else every
        self.t0 = time.perf_counter()
        self._last = self.t0 if not self.tty else -1.0
        self._drawn = False

    def __call__(self, done: int) -> None:
        now = time.perf_counter()
        if now - self._last < self.every and not (self.tty and done == self.total):
            return
        self._last = now
        rate = done / max(now - self.t0, 1e-9)
        of = f"{done}/{self.total}" if self.total else f"{done}"
        eta = f"  eta {(self.total - done) / rate:4.0f} s" if self.total and rate > 0 else ""
        if not self.tty:
            self.stream.write(f"render: {of} frames, {rate:.1f} fps{eta}\n")
        else:
            bar = f"[{'#' * int(min(done / self.total, 1.0) * 30):<30}] " if self.total else ""
            self.stream.write(f"\rrender {bar}{of} frames  {rate:4.1f} fps{eta}")
            self._drawn = True
        self.stream.flush()

    def end(self) -> None:
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()


class _Deferred:
    """Passes frames to the video sink but leaves closing to the caller (so a bad source can
    still abort the output)."""

    def __init__(self, sink) -> None:
        self.sink = sink

    def write(self, img):
        return self.sink.write(img)

    def close(self) -> None:
        pass


def _run(args) -> int:
    sinks.check_output_path(args.out, force=args.force)
    scenes.load(args.scene)
    src = wiring.open_source(args.source, check=True)
    if getattr(src, "is_live", False):
        src.close()
        raise UserError(f"{args.source}: render takes a recording or a video file, not a camera")
    expected = frame_count(args.source)
    total = min(expected, args.frames) if (expected and args.frames) else (args.frames or expected)
    sc = wiring.pick_scene(args.scene, exact=args.exact_scene)
    tracker = wiring.make_tracker(sc.kiosk.hands) if wiring.needs_tracker(args.source) else None
    parts = wiring.build_parts(sc, size=args.size)
    from app.feed import Feed

    feed = Feed(lambda: src, tracker=tracker, live=False, threaded=use_thread(args))
    video = sinks.VideoSink(args.out, feed.fps, force=args.force)
    progress = Progress(total)
    kiosk = wiring.build_kiosk(sc, parts, feed, pacer_for(sc, args, False, feed.fps), sink=_Deferred(video),
                               hud=not args.no_hud, keep_records=args.json, on_frame=progress)
    summary = run_loop(kiosk, video, tracker, args.frames)
    progress.end()
    if expected and not args.frames and summary.frames < expected - 1:
        video.abort()
        raise UserError(f"{args.source}: ended after {summary.frames} of {expected} frames "
                        "(truncated or corrupt); nothing written")
    video.close()
    if args.json:
        out = summary.as_dict()
        out.update(scene=sc.name, source=args.source, out=str(video.path), particles=parts.fluid.n)
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
    return 0
