"""The README gallery: one still per scene and a short clip of the bundled visit.

    .venv/bin/python scripts/gallery.py [--out docs/gallery] [--scenes kiosk glass cube drops]

Each scene is rendered at 640x360 from the bundled visit with `python -m app render` (on a machine
without a GPU that is the scene's -cpu variant, as a visitor would see it there; the log says which), one
frame of it is kept as a JPEG still, and the kiosk's render also becomes an animated GIF at a
third of the frame rate and half the size. Existing gallery files are replaced.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
VISIT = ROOT / "recordings" / "visit_wave_drag_push.jsonl"
# The frame of the visit each still shows: the kiosk and the glass mid-drag, the cube rounded
# into a drop, the drops after the hand has flung them.
STILL_FRAME = {"kiosk": 110, "glass": 110, "cube": 60, "drops": 150}
CLIP_EVERY = 3  # keep every third frame: 10 frames/s from the 30 of the visit
CLIP_WIDTH = 320
SIZE = "640x360"  # every still at the CPU kiosk's size (the other -cpu scenes run at 320x180)


def render(scene: str, out: Path) -> None:
    cmd = [sys.executable, "-m", "app", "render", str(VISIT), "--scene", scene, "--size", SIZE,
           "--out", str(out), "--force"]
    subprocess.run(cmd, cwd=ROOT, check=True)


def read_frames(video: Path) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(video))
    frames = []
    try:
        while True:
            ok, f = cap.read()
            if not ok:
                break
            frames.append(f)
    finally:
        cap.release()
    if not frames:
        raise SystemExit(f"gallery: error: no frames in {video}")
    return frames


def write_still(frames: list[np.ndarray], index: int, path: Path) -> None:
    img = frames[min(index, len(frames) - 1)]
    cv2.imwrite(str(path), img, [cv2.IMWRITE_JPEG_QUALITY, 85])


def write_clip(frames: list[np.ndarray], path: Path) -> None:
    h, w = frames[0].shape[:2]
    size = (CLIP_WIDTH, round(h * CLIP_WIDTH / w))
    small = [cv2.resize(f, size, interpolation=cv2.INTER_AREA) for f in frames[::CLIP_EVERY]]
    pics = [Image.fromarray(cv2.cvtColor(f, cv2.COLOR_BGR2RGB)) for f in small]
    # one palette for the whole clip, so the table's squares do not flicker from frame to frame
    palette = pics[len(pics) // 2].quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    quant = [p.quantize(palette=palette, dither=Image.Dither.NONE) for p in pics]
    quant[0].save(path, save_all=True, append_images=quant[1:], duration=1000 * CLIP_EVERY // 30, loop=0,
                  optimize=True)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=str(ROOT / "docs" / "gallery"), help="folder for the images")
    p.add_argument("--scenes", nargs="+", default=list(STILL_FRAME), choices=list(STILL_FRAME))
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for scene in args.scenes:
            video = Path(tmp) / f"{scene}.mp4"
            render(scene, video)
            frames = read_frames(video)
            write_still(frames, STILL_FRAME[scene], out / f"{scene}.jpg")
            if scene == "kiosk":
                write_clip(frames, out / "visit.gif")
    for f in sorted(out.iterdir()):
        print(f"{f.relative_to(ROOT) if f.is_relative_to(ROOT) else f}: {f.stat().st_size // 1024} KiB")


if __name__ == "__main__":
    main()
