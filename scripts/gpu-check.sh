#!/usr/bin/env bash
# One-shot GPU check, for when a GPU machine is lent for a few minutes (all of it fits in 10):
#   1. set-up as the README says (scripts/setup.sh: a no-op when .venv is current)
#   2. `bench --json` on CUDA
#   3. the full `kiosk` scene (10k particles, 1280x720) for 300 frames of the bundled visit,
#      looped and played like a camera: the frame rate and the measured slow-motion factor
#   4. a 1920x1080 render of the bundled visit
# and writes one JSON (--out, default gpu-check.json) with each step's result, status and time.
#
#   scripts/gpu-check.sh [--out FILE.json] [--cpu]
#
# --cpu skips CUDA: the same steps on the CPU backend, sized down (the kiosk-cpu scene, fewer
# frames), to test this script on a machine without a GPU. Exit status 1 when a step failed.
set -uo pipefail
cd "$(dirname "$0")/.."

out=gpu-check.json
cpu=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:?--out needs a file}; shift 2 ;;
    --cpu) cpu=1; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "waterdrop: error: gpu-check: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
case "$out" in *.json) ;; *) echo "waterdrop: error: gpu-check: --out must end in .json" >&2; exit 2 ;; esac
if [ -e "$out" ]; then echo "waterdrop: error: gpu-check: $out exists; move it away first" >&2; exit 2; fi

budget=570  # seconds for all steps; each step gets at most what is left of it
t_start=$(date +%s)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
visit=recordings/visit_wave_drag_push.jsonl

# step NAME LIMIT CMD...: stdout -> NAME.json, stderr -> NAME.log, "rc ms" -> NAME.status
step() {
  local name=$1 limit=$2 left t0 rc
  shift 2
  left=$((budget - ($(date +%s) - t_start)))
  [ "$left" -lt "$limit" ] && limit=$left
  if [ "$limit" -le 5 ]; then echo "124 0" > "$work/$name.status"; echo "no time left" > "$work/$name.log"; return; fi
  echo "gpu-check: $name (at most ${limit} s)" >&2
  t0=$(date +%s%N)
  timeout "$limit" "$@" > "$work/$name.json" 2> "$work/$name.log"
  rc=$?
  echo "$rc $((($(date +%s%N) - t0) / 1000000))" > "$work/$name.status"
}

step setup 240 scripts/setup.sh
py=.venv/bin/python
# step limits (s): the GPU machine's minutes are few; the CPU run only tests this script (its
# bench step took 169 s on a busy 2-core machine, over the 150 s of the GPU run)
limits=(150 120 90)
if [ "$cpu" = 1 ]; then
  limits=(300 150 110)
  export WATERDROP_BACKEND=cpu
  bench=(--particles 1000 --steps 5 --no-render --no-peer --throughput-particles 1000 --sim-seconds 0.1)
  kiosk=(--scene kiosk-cpu --size 320x180 --frames 20)
  render=(--scene kiosk-cpu --size 1920x1080 --frames 2)
else
  export WATERDROP_BACKEND=cuda
  bench=(--particles 1000,5000,10000,20000 --steps 100 --no-peer --throughput-particles 10000,100000)
  kiosk=(--scene kiosk --exact-scene --frames 300)
  render=(--scene kiosk --exact-scene --size 1920x1080 --frames 60)
fi
step bench "${limits[0]}" "$py" -m app bench --json "${bench[@]}"
step kiosk "${limits[1]}" "$py" -m app run --source "$visit" --loop --realtime --no-window --json \
  --out "$work/kiosk.mp4" "${kiosk[@]}"
step render "${limits[2]}" "$py" -m app render "$visit" --json --out "$work/render.mp4" "${render[@]}"
gpu=$(nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>/dev/null | head -n1)

WORK="$work" OUT="$out" MODE=$([ "$cpu" = 1 ] && echo cpu || echo cuda) GPU="$gpu" \
TOTAL=$(($(date +%s) - t_start)) "$py" - <<'EOF'
import json, os, sys
from pathlib import Path

work = Path(os.environ["WORK"])
doc = {"format": "waterdrop-gpu-check", "mode": os.environ["MODE"], "gpu": os.environ["GPU"] or None,
       "total_s": int(os.environ["TOTAL"]), "steps": {}}
for name in ("setup", "bench", "kiosk", "render"):
    rc, ms = (work / f"{name}.status").read_text().split()
    text = (work / f"{name}.json").read_text() if (work / f"{name}.json").exists() else ""
    try:
        result = json.loads(text.strip().splitlines()[-1]) if text.strip() else None
    except json.JSONDecodeError:
        result = None
    log = (work / f"{name}.log").read_text(errors="replace").strip().splitlines()
    doc["steps"][name] = {"rc": int(rc), "seconds": round(int(ms) / 1000, 1), "result": result,
                          "log_tail": log[-5:]}
k = (doc["steps"]["kiosk"]["result"] or {})
doc["kiosk"] = {key: k.get(key) for key in ("scene", "particles", "backend", "frames", "fps", "fps_steady",
                                             "slow_motion_mean", "slow_motion_last", "dropped", "resets")}
doc["ok"] = all(s["rc"] == 0 for s in doc["steps"].values())
out = Path(os.environ["OUT"])
tmp = out.with_name(f".{out.name}.partial")
tmp.write_text(json.dumps(doc, indent=1) + "\n")
tmp.replace(out)
bad = [n for n, s in doc["steps"].items() if s["rc"] != 0]
print(f"gpu-check: {'ok' if doc['ok'] else 'FAILED: ' + ', '.join(bad)} in {doc['total_s']} s; "
      f"kiosk {k.get('fps')} fps at slow motion x{k.get('slow_motion_mean')}; wrote {out}", file=sys.stderr)
sys.exit(0 if doc["ok"] else 1)
EOF
