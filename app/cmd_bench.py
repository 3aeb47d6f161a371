"""`waterdrop bench [--json]`: ms per step / per frame against particle count and backend."""

from __future__ import annotations

import json
import sys

from app.errors import UserError


def register(sub) -> None:
    p = sub.add_parser("bench", help="performance: SPH ms/step, renderer ms/frame, peer ratio")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--particles", default="1000,5000,10000,20000", help="comma-separated counts")
    p.add_argument("--steps", type=int, default=100, help="timed substeps per row")
    p.add_argument("--no-render", action="store_true", help="skip the renderer rows")
    p.add_argument("--no-peer", action="store_true", help="skip SPlisHSPlasH")
    p.add_argument("--throughput-particles", default="5000,10000,20000",
                   help="comma-separated counts for the simulated-seconds rows (empty: none)")
    p.add_argument("--sim-seconds", type=float, default=0.5,
                   help="simulated time per simulated-seconds row")
    p.add_argument("--solvers", default="wcsph,dfsph",
                   help="comma-separated time-step schemes for the simulated-seconds rows")
    p.set_defaults(func=_run)


def _solvers(text: str) -> tuple[str, ...]:
    from sim.config import SOLVERS

    names = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [x for x in names if x not in SOLVERS]
    if not names or bad:
        raise UserError(f"--solvers: expected some of {', '.join(SOLVERS)}, got {text!r}")
    return names


def _run(args) -> int:
    from app import bench

    try:
        counts = [int(x) for x in args.particles.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--particles: expected comma-separated integers, got {args.particles!r}") from None
    try:
        tcounts = [int(x) for x in args.throughput_particles.split(",") if x.strip()]
    except ValueError:
        raise UserError("--throughput-particles: expected comma-separated integers, got "
                        f"{args.throughput_particles!r}") from None
    if not counts or min(counts) < 1 or args.steps < 1 or (tcounts and min(tcounts) < 1):
        raise UserError("--particles, --throughput-particles and --steps must be positive")
    if not (args.sim_seconds > 0 and args.sim_seconds < 1e4):
        raise UserError(f"--sim-seconds: expected a time > 0, got {args.sim_seconds}")
    result = bench.run(counts, args.steps, render=not args.no_render, peer=not args.no_peer,
                       throughput_counts=tcounts, sim_seconds=args.sim_seconds,
                       solvers=_solvers(args.solvers))
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"backend {result['backend']} ({result['device']})")
    for r in result["throughput"]:
        print(f"  {r['scene']:<16} {r['solver']:<6} {r['particles']:>6} particles  "
              f"{r['sim_s_per_wall_s']:7.3f} simulated s per wall s ({r['substeps']} substeps)")
    pd = result["peer_dfsph"]
    if pd:
        print(f"  peer {pd['name']} {pd['particles']} particles {pd['sim_s_per_wall_s']} simulated s per "
              f"wall s, ratio ours/peer {pd.get('ratio_ours_over_peer')}")
    for r in result["sim"]:
        print(f"  sim  {r['scene']:<28} {r['particles']:>6} particles  {r['ms_per_step']:8.2f} ms/step")
    for r in result["render"]:
        size = f"{r['width']}x{r['height']}"
        print(f"  render {size:<26} {r['particles']:>6} particles  {r['ms_per_frame']:8.2f} ms/frame")
    peer = result["peer"]
    if peer:
        print(f"  peer {peer['name']} {peer['particles']} particles {peer['ms_per_step']:.2f} ms/step, "
              f"ratio ours/peer {peer.get('ratio')}")
    else:
        print("  peer: not run (pysplishsplash not installed or --no-peer)", file=sys.stderr)
    return 0
