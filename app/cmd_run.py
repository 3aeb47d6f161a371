"""`waterdrop run`: the kiosk loop.

Source: a camera (webcam:N), a video file or a landmark recording; `auto` (the default) takes the
first camera when one opens, else the bundled recording. Output: a window where there is a
display, else --out FILE.mp4 (both with --window --out). A file source replays deterministically
(fixed slow-motion factor, every frame); --realtime plays it like a camera instead (wall-clock
pacing, stale frames dropped, measured slow-motion factor).
"""

from __future__ import annotations

import argparse
import json
import logging
import logging.handlers
import sys
from pathlib import Path

from app import scene as scenes
from app import sinks, wiring
from app.errors import UserError

log = logging.getLogger("waterdrop")


def register(sub) -> None:
    p = sub.add_parser("run", help="the kiosk loop (camera, video or recording -> water -> window/mp4)",
                       description=__doc__, formatter_class=_Fmt)
    add_common(p)
    p.add_argument("--source", default="auto", help="webcam:N | FILE.mp4 | FILE.jsonl | auto (default)")
    p.add_argument("--out", help="write the frames to FILE.mp4")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--frames", type=_positive_int, help="stop after N frames")
    p.add_argument("--window", dest="window", action="store_true", default=None,
                   help="show a window (default: when there is a display and no --out)")
    p.add_argument("--no-window", dest="window", action="store_false", help="never open a window")
    p.add_argument("--fullscreen", action="store_true", help="window at screen size at (0, 0)")
    p.add_argument("--window-size", type=_size, default=(960, 540), metavar="WxH")
    p.add_argument("--realtime", action="store_true",
                   help="play a file source like a camera (wall clock, drops, measured slow motion)")
    p.add_argument("--loop", action="store_true",
                   help="play a file source over and over (a demo screen; with --frames, a longer run)")
    p.add_argument("--log", metavar="FILE", help="also log to FILE (rotated at 5 MB, 3 kept)")
    p.add_argument("--json", action="store_true", help="print a summary object on stdout at the end")
    p.add_argument("--save-state", metavar="FILE.npz",
                   help="write the final fluid state (positions, velocities, time, container) to FILE")
    p.set_defaults(func=_run)


class _Fmt(argparse.RawDescriptionHelpFormatter):
    pass


def add_common(p) -> None:
    p.add_argument("--scene", default=scenes.DEFAULT_SCENE,
                   help=f"scene name or .toml path (bundled: {', '.join(scenes.available())})")
    p.add_argument("--exact-scene", action="store_true",
                   help="use the scene as named even without a GPU (no automatic CPU variant)")
    p.add_argument("--slow-motion", type=_factor, default=None, metavar="F|auto",
                   help="simulated seconds per source second (default: the scene's; files: 1)")
    p.add_argument("--size", type=_size, default=None, metavar="WxH", help="render resolution")
    p.add_argument("--no-hud", action="store_true", help="no overlay")
    p.add_argument("--thread", dest="thread", action="store_true", default=None,
                   help="track the next frame in a thread while this one simulates (default: on a GPU; "
                        "on 2 CPU cores it measured no faster)")
    p.add_argument("--no-thread", dest="thread", action="store_false", help="track in the loop's thread")


def _positive_int(s: str) -> int:
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {s!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, got {v}")
    return v


def _size(s: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in s.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 320x180, got {s!r}") from None
    if not (16 <= w <= 7680 and 16 <= h <= 4320):
        raise argparse.ArgumentTypeError(f"size {w}x{h} out of range")
    return w, h


def _factor(s: str):
    if s == "auto":
        return "auto"
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1] or auto, got {s!r}") from None
    if not 0.0 < v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1] or auto, got {s!r}")
    return v


def use_thread(args) -> bool:
    from sim import backend

    return backend.is_gpu() if args.thread is None else bool(args.thread)


def setup_log_file(path: str | None) -> None:
    if not path:
        return
    p = Path(path)
    if not p.parent.is_dir():
        raise UserError(f"--log {path}: folder {p.parent} does not exist")
    try:
        h = logging.handlers.RotatingFileHandler(p, maxBytes=5_000_000, backupCount=3)
    except OSError as e:
        raise UserError(f"--log {path}: {e.strerror}") from None
    h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logging.getLogger().addHandler(h)


def pacer_for(sc, args, live: bool, fps: float):
    from app.pacing import Pacer

    k = sc.kiosk
    wanted = args.slow_motion if args.slow_motion is not None else ("auto" if k.slow_motion is None
                                                                      else k.slow_motion)
    if not live and not getattr(args, "realtime", False) and wanted == "auto":
        wanted = 1.0  # a file replays the same way every time: no measured factor
    fixed = None if wanted == "auto" else float(wanted)
    return Pacer(fps=fps, fixed=fixed, min_factor=k.min_slow_motion)


def _run(args) -> int:
    setup_log_file(args.log)
    window = _check_outputs(args)
    wiring.configure_camera(scenes.load(args.scene))  # a bad scene fails before anything starts
    spec, wait = camera_plan(args.source, window=window, fullscreen=args.fullscreen)
    first = None if wait else wiring.open_source(spec, check=True)
    live = wait or bool(getattr(first, "is_live", False))
    if args.realtime and live:
        raise UserError("--realtime is for file sources; a camera is real time already")
    sc = wiring.pick_scene(args.scene, exact=args.exact_scene)
    tracker = wiring.make_tracker(sc.kiosk.hands) if wiring.needs_tracker(spec) else None
    parts = wiring.build_parts(sc, size=args.size)
    feed = _feed(args, sc, spec, first, tracker, live=live, wait=wait)
    sink, present = _sinks(args, window, feed.fps)
    pacer = pacer_for(sc, args, live, feed.fps)
    kiosk = wiring.build_kiosk(sc, parts, feed, pacer, sink=sink, hud=not args.no_hud,
                               keep_records=args.json, present_size=present,
                               pace_wall=window and not live and not args.realtime)
    log.info("running scene %s on %s (%s, %.0f fps), slow motion %s", sc.name, spec,
             "live" if live else ("realtime" if args.realtime else "file"), feed.fps,
             "auto" if pacer.fixed is None else f"x{pacer.fixed:g}")
    summary = run_loop(kiosk, sink, tracker, args.frames)
    _report(args, summary, sc, spec, parts)
    return 0


def _check_outputs(args) -> bool:
    """Whether a window shows; every output problem fails here, before anything starts."""
    window = True if args.fullscreen else args.window
    if window is None:
        window = sinks.has_display() and not args.out
    if window and not sinks.has_display():
        raise UserError("--window: no display here (DISPLAY is not set); use --out FILE.mp4")
    if not window and not args.out:
        raise UserError("no display here; give --out FILE.mp4 (or run where there is a display)")
    if args.out:
        sinks.check_output_path(args.out, force=args.force)
    if args.save_state:
        sinks.check_output_path(args.save_state, force=True, suffixes=(".npz",))
    return window


def camera_plan(source: str, *, window: bool, fullscreen: bool) -> tuple[str, bool]:
    """(source spec, wait for the camera?). A kiosk waits for its camera: `auto` with a window, and
    a named camera under --fullscreen, play attract mode until it opens. Elsewhere `auto` takes the
    camera when one opens now, else the bundled visit (once), and a named camera must open."""
    if source == "auto":
        return ("webcam:0", True) if window else (wiring.resolve_source("auto"), False)
    wiring.camera_index(source)  # a malformed camera spec is an error even in the kiosk
    return source, fullscreen and source.startswith("webcam:")


def _feed(args, sc, spec: str, first, tracker, *, live: bool, wait: bool):
    from app.feed import Feed, LoopingSource, RealtimeSource

    k = sc.kiosk
    if first is not None and args.loop and not live:
        first.close()
        first = LoopingSource(lambda: wiring.open_source(spec))
    pending = [] if first is None else [RealtimeSource(first) if args.realtime else first]

    def reopen():
        if pending:
            return pending.pop()
        s = wiring.open_source(spec)
        return RealtimeSource(s) if args.realtime else s

    return Feed(reopen, tracker=tracker, live=live, retry=k.camera_retry, poll=k.camera_poll,
                wait_for_camera=wait, open_attract=_attract_opener(sc) if live else None,
                attract_after=k.attract_after, threaded=use_thread(args))


def _attract_opener(sc):
    rec = sc.kiosk.attract_recording or wiring.bundled_recording()
    if rec is None or not rec.is_file():
        log.warning("attract recording %s missing; attract mode off", rec)
        return None
    return lambda: wiring.open_source(str(rec))


def _sinks(args, window: bool, fps: float):
    outs = []
    if args.out:
        outs.append(sinks.VideoSink(args.out, fps, force=args.force))
    present = None
    if window:
        win = sinks.WindowSink(args.window_size, fullscreen=args.fullscreen)
        outs.append(win)
        present = win.size
    return sinks.TeeSink(outs), present


def run_loop(kiosk, sink, tracker, frames: int | None):
    """Runs the loop; a source that breaks half way is one error line and no half-written output."""
    try:
        return kiosk.run(frames)
    except (ValueError, OSError) as e:  # a recording or video that breaks mid-way
        sink.abort()
        raise UserError(str(e)) from None
    except BaseException:
        sink.abort()
        raise
    finally:
        if tracker is not None:
            tracker.close()


def _report(args, summary, sc, spec: str, parts) -> None:
    from sim import backend as sim_backend

    out = summary.as_dict()
    out.update(scene=sc.name, source=spec, particles=parts.fluid.n, backend=sim_backend.backend(),
               startup_to_first_frame_s=summary.first_frame_age_s,
               build_s={k: round(v, 3) for k, v in parts.build_s.items()})
    if args.save_state:
        save_state(parts.fluid.state(), args.save_state)
    out["density_error_max"] = parts.fluid.stats().get("density_error_max")
    out["accepted_density_error"] = sc.accepted_density_error
    log.info("done: %d frames in %.1f s (%.1f fps), slow motion mean x%s, dropped %d, resets %d",
             summary.frames, summary.wall_s, summary.fps, out["slow_motion_mean"], summary.dropped,
             summary.resets)
    if args.json:
        if summary.records:
            out["states"] = _state_runs(summary.records)
            out["events"] = [{"t": round(r.t, 4), "frame": r.index, "gesture": g, "state": r.state}
                             for r in summary.records for g in r.events]
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")


def save_state(state, path: str) -> None:
    import numpy as np

    c = state.container or {}
    tmp = Path(path).with_name(f".{Path(path).stem}.partial.npz")
    np.savez(tmp, positions=state.positions, velocities=state.velocities, densities=state.densities,
             time=np.float64(state.time), container_position=np.asarray(c.get("position", (0, 0, 0)), float))
    tmp.replace(path)


def _state_runs(records) -> list[dict]:
    """The state timeline as runs: [{"state", "from_t", "to_t", "frames", "container_travel"}]
    (container_travel: the farthest the container got from where it was when the run began, m)."""
    runs: list[dict] = []
    for r in records:
        if runs and runs[-1]["state"] == r.state:
            runs[-1]["to_t"] = round(r.t, 3)
            runs[-1]["frames"] += 1
        else:
            runs.append({"state": r.state, "from_t": round(r.t, 3), "to_t": round(r.t, 3), "frames": 1,
                         "container_start": r.container, "container_travel": 0.0})
        if r.container is not None and runs[-1]["container_start"] is not None:
            c0 = runs[-1]["container_start"]
            d = sum((a - b) ** 2 for a, b in zip(r.container, c0, strict=True)) ** 0.5
            runs[-1]["container_travel"] = round(max(runs[-1]["container_travel"], d), 5)
    return runs
