"""`waterdrop gestures SOURCE --json`: track and classify only.

With --json, stdout carries one JSON object per recognised gesture and nothing else:
{"t": 1.23, "frame": 37, "gesture": "wave", "state": "engaged"}; logs go to stderr.
`waterdrop gestures --report` generates the near / far / dim / noisy sets from the shared media
(gestures/tuning.py), tracks them with the signer clips as negatives and prints precision, recall,
false events and latency per set (--json: one object); `--labelled` runs the fixed labelled set.
"""

from __future__ import annotations

import json
import logging
import sys
import time

from app.errors import UserError

log = logging.getLogger("waterdrop.gestures")


def register(sub) -> None:
    p = sub.add_parser("gestures", help="track a hand and print recognised gestures",
                       description="Track and classify only: webcam:N, a video file or a .jsonl recording.")
    p.add_argument("source", nargs="?", help="webcam:N | video file | .jsonl landmark recording")
    p.add_argument("--json", action="store_true", help="one JSON object per event on stdout, nothing else")
    p.add_argument("--frames", type=int, default=None, help="stop after N frames")
    p.add_argument("--zoom", action="store_true",
                   help="add the experimental small-hand finder (pictures wider than 640)")
    p.add_argument("--report", action="store_true",
                   help="evaluate on generated near/far/dim/noisy sets and the signer clips: "
                        "precision, recall, false events and latency per set")
    p.add_argument("--sets", default="near,far,dim,noisy",
                   help="with --report: comma-separated sets (near, far, dim, noisy)")
    p.add_argument("--seed", type=int, default=3, help="with --report: the seed the sets are drawn from")
    p.add_argument("--seeds", default=None,
                   help="with --report: seeds pooled in one table: tuning | heldout | a list like 1,2 "
                        "(overrides --seed)")
    p.add_argument("--clips", type=int, default=9, help="with --report: clips per set")
    p.add_argument("--tracker", choices=("plain", "scheduled", "zoom"), default="scheduled",
                   help="with --report: scheduled (the kiosk's: one followed hand a frame, one more model "
                        "run every third, default), plain (MediaPipe's landmarker at 640 wide, "
                        "num_hands=2) or zoom (the small-hand finder)")
    p.add_argument("--no-signers", action="store_true", help="with --report: leave out the signer negatives")
    p.add_argument("--details", action="store_true", help="with --report: list every clip that went wrong")
    p.add_argument("--labelled", action="store_true",
                   help="with --report: the fixed labelled clip set instead (composites, derived, real push)")
    p.add_argument("--all", action="store_true", help="with --labelled: also list the unlabelled clips")
    p.add_argument("--workers", type=int, default=2,
                   help="with --report: clips in parallel processes (ms/frame then includes contention)")
    p.add_argument("--heldout", action="store_true",
                   help="with --labelled: add the held-out composited clips (not used for tuning)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    if args.report:
        return _report(args)
    if not args.source:
        raise UserError("gestures: give a SOURCE (webcam:N, a video or a .jsonl recording), or --report")
    if args.frames is not None and args.frames <= 0:
        raise UserError("--frames must be a positive number")
    from gestures.interaction import Interaction
    from gestures.sources import open_source

    try:
        src = open_source(args.source)
    except (ValueError, OSError) as e:
        raise UserError(str(e)) from None
    tracker = None
    try:
        if not args.source.lower().endswith(".jsonl"):
            tracker = _tracker(args.zoom)
        inter = Interaction()
        n = seen = 0
        spent = 0.0
        for fr in src:
            if args.frames is not None and n >= args.frames:
                break
            t0 = time.perf_counter()
            hands = tracker.observe(fr) if tracker is not None else (fr.hands or [])
            spent += time.perf_counter() - t0
            out = inter.update(fr.t, hands, frame=fr.index)
            n += 1
            seen += bool(hands)
            for ev in out.events:
                rec = {"t": round(ev.t, 3), "frame": ev.frame, "gesture": ev.gesture, "state": out.state}
                if args.json:
                    print(json.dumps(rec), flush=True)
                else:
                    print(f"t={ev.t:7.2f} s  frame {ev.frame:5d}  {ev.gesture:5s} -> {out.state}", flush=True)
        api = tracker.api if tracker is not None else "recording"
        log.info("%s: %d frames, hand in %d (%.0f%%), tracker %s %.1f ms/frame", args.source, n, seen,
                 100.0 * seen / max(n, 1), api, 1000.0 * spent / max(n, 1))
    except (ValueError, OSError) as e:
        raise UserError(str(e)) from None
    finally:
        if tracker is not None:
            tracker.close()
        src.close()
    return 0


def _tracker(zoom: bool = False):
    """The kiosk's tracker (app.wiring.make_tracker), or the experimental small-hand finder."""
    if not zoom:
        from app.wiring import make_tracker

        return make_tracker()
    try:
        from gestures.zoom import ZoomTracker

        return ZoomTracker()
    except Exception as e:  # noqa: BLE001 - missing model or runtime: one line
        raise UserError(f"hand tracker unavailable: {e}") from None


def _report(args) -> int:
    from gestures import evaluate

    media = evaluate.media_dir()
    if media is None:
        raise UserError("shared media not found: set WATERDROP_MEDIA or put it at ../shared/media")
    if args.labelled:
        return _labelled_report(args, media)
    from gestures import tuning_eval

    try:
        sets = tuning_eval.parse_sets(args.sets)
        seeds = tuning_eval.parse_seeds(args.seeds) if args.seeds is not None else [args.seed]
    except ValueError as e:
        raise UserError(str(e)) from None
    if args.clips <= 0:
        raise UserError("--clips must be a positive number")
    t0 = time.perf_counter()
    tracked = tuning_eval.track_sets(sets, seeds, args.clips, media, args.tracker,
                                     signers=not args.no_signers, workers=max(args.workers, 1))
    rep = tuning_eval.report(tracked)
    log.info("report: %d clips in %.0f s (tracked landmarks cached in %s)",
             sum(len(v) for v in tracked.values()), time.perf_counter() - t0, tuning_eval.cache_dir())
    if args.json:
        out = {"seed": seeds[0], "seeds": seeds, "tracker": args.tracker, "sets": {}}
        for s, row in rep.items():
            row = dict(row)
            row["per_clip"] = [r.to_dict() for r in row["per_clip"]]
            out["sets"][s] = row
        print(json.dumps(out))
    else:
        print(f"seed{'s' * (len(seeds) > 1)} {','.join(map(str, seeds))}, tracker {args.tracker}, "
              f"{args.clips} clips per set and seed")
        print(tuning_eval.format_table(rep, details=args.details))
    return 0


def _labelled_report(args, media) -> int:
    from gestures import evaluate

    results = evaluate.evaluate(media, unlabelled=args.all, heldout=args.heldout,
                                workers=max(args.workers, 1))
    if args.json:
        s = evaluate.summary(results)
        s["per_clip"] = [r.to_dict() for r in results]
        print(json.dumps(s))
    else:
        print(evaluate.format_report(results))
    bad = [r.name for r in results if not r.ok]
    if bad:
        print(f"waterdrop: {len(bad)} labelled clip(s) wrong: {', '.join(bad)}", file=sys.stderr)
    return 0
