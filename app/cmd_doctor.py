"""`waterdrop doctor`: what works on this machine, one line per check with OK/FAIL and a hint.

Exit status 0 when everything the kiosk needs to run is there (Python, packages, a Taichi
backend, the hand model, the scenes, a bundled recording, a writable output folder); a missing
camera or display is reported but is not fatal (the kiosk then plays the bundled recording to
an mp4). --json prints the checks as one object on stdout.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

from app import scene as scenes
from app import sinks, wiring

PACKAGES = ("taichi", "numpy", "opencv-python-headless", "mediapipe", "protobuf")


def register(sub) -> None:
    p = sub.add_parser("doctor", help="camera, backend, GPU, display, model files: what works here",
                       description=__doc__)
    p.add_argument("--json", action="store_true", help="print the checks as JSON on stdout")
    p.add_argument("--out-dir", default=".", help="folder the kiosk writes to (default: here)")
    p.add_argument("--cameras", type=int, default=2, help="camera indexes to try (default 2)")
    p.set_defaults(func=_run)


class Checks:
    def __init__(self) -> None:
        self.rows: list[dict] = []

    def add(self, name: str, ok: bool, detail: str, hint: str = "", essential: bool = True) -> None:
        self.rows.append({"check": name, "ok": bool(ok), "detail": detail, "hint": hint if not ok else "",
                          "essential": essential})
        line = f"{'OK  ' if ok else 'FAIL'}  {name:<12} {detail}"
        if not ok and hint:
            line += f"  -> {hint}"
        print(line, file=sys.stderr)

    @property
    def essential_ok(self) -> bool:
        return all(r["ok"] for r in self.rows if r["essential"])


def _version(pkg: str) -> str | None:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


def check_python(c: Checks) -> None:
    v = sys.version_info
    c.add("python", v[:2] == (3, 11), f"{sys.version.split()[0]} at {sys.executable}",
          "use Python 3.11 (make run creates .venv with it)")
    for pkg in PACKAGES:
        ver = _version(pkg)
        c.add(pkg, ver is not None, ver or "not installed", "run scripts/setup.sh (or make run)")


def check_backend(c: Checks) -> None:
    from sim import backend

    t0 = time.perf_counter()
    try:
        name = backend.init()
    except Exception as e:  # noqa: BLE001 - the check reports whatever went wrong
        c.add("backend", False, f"Taichi could not start: {e}", "reinstall taichi==1.7.4")
        return
    ms = (time.perf_counter() - t0) * 1e3
    gpu = backend.is_gpu()
    c.add("backend", True, f"{name} on {backend.device()} ({ms:.0f} ms to start)")
    if gpu:
        c.add("gpu", True, f"{name}: scenes run as written (kiosk: 10k particles)", essential=False)
    else:
        c.add("gpu", False, "no CUDA or real Vulkan GPU: scenes switch to their CPU variants "
              f"({', '.join(f'{n} -> {scenes.load(n).cpu_variant}' for n in ('kiosk', 'glass'))})",
              "for the full scenes install an NVIDIA driver (CUDA) or a Vulkan GPU driver", essential=False)
    cache = os.environ.get("WATERDROP_TI_CACHE", os.path.expanduser("~/.cache/taichi"))
    n = sum(1 for _ in Path(cache).rglob("*")) if Path(cache).is_dir() else 0
    c.add("kernel cache", True, f"{cache} ({n} files; empty means the first start compiles)", essential=False)


def check_cameras(c: Checks, count: int) -> None:
    import cv2

    settings = _camera_settings()
    found = []
    for i in range(max(count, 0)):
        if not os.path.exists(f"/dev/video{i}") and sys.platform.startswith("linux"):
            continue
        cap = cv2.VideoCapture(i)
        try:
            ok, img = cap.read() if cap.isOpened() else (False, None)
            if ok and img is not None:
                found.append(f"webcam:{i} {img.shape[1]}x{img.shape[0]} ({_exposure_line(cap, settings)})")
        finally:
            cap.release()
    c.add("camera", bool(found), ", ".join(found) if found else "none opened",
          "plug in a USB camera; without one `run` plays the bundled recording", essential=False)


def _camera_settings():
    """The default scene's camera keys ([gestures] camera_exposure_ms, camera_gain, camera_size)."""
    from gestures.camera import CameraSettings, CameraSettingsError

    try:
        table = scenes.load(scenes.DEFAULT_SCENE, check_parts=False).data.get("gestures")
        return CameraSettings.from_dict(table)
    except (CameraSettingsError, Exception):  # noqa: BLE001 - a bad scene is reported by check_scenes
        return CameraSettings()


def _exposure_line(cap, settings) -> str:
    """What the camera reports for exposure and gain, and what it made of the scene's settings:
    a long auto-exposure in a dim hall blurs a waving hand (README, kiosk set-up)."""
    from gestures import camera

    before = camera.report(cap)
    line = f"exposure {before['auto_exposure']} {before['exposure']}, gain {before['gain']}"
    fixed = settings.exposure_ms is not None or settings.gain is not None
    applied = camera.apply(cap, settings) if fixed else []
    return line + "".join(f"; scene {a}" for a in applied)


def check_display(c: Checks) -> None:
    disp = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ok = sinks.has_display()
    detail = f"DISPLAY={disp}" if ok else "no DISPLAY"
    if ok and disp and disp.startswith(":"):
        sock = Path(f"/tmp/.X11-unix/X{disp[1:].split('.')[0]}")
        ok = sock.exists()
        detail += "" if ok else f" but {sock} is missing"
    size = sinks.screen_size() if ok else None
    if size:
        detail += f" ({size[0]}x{size[1]})"
    c.add("display", ok, detail, "without a display `run` writes an mp4 (--out); on a kiosk start X "
          "first (see README, autostart)", essential=False)


def check_model(c: Checks) -> None:
    t0 = time.perf_counter()
    try:
        from app.wiring import make_tracker

        tr = make_tracker()  # the kiosk's own tracker (the scheduled one, else the landmarker)
        api = tr.api
        tr.close()
    except Exception as e:  # noqa: BLE001
        c.add("hand model", False, f"{type(e).__name__}: {e}", "install mediapipe==0.10.21 --no-deps "
              "(scripts/setup.sh)")
        return
    what = "scheduled hand tracker" if api == "scheduled" else f"MediaPipe hand landmarker ({api})"
    c.add("hand model", True, f"{what} built in {(time.perf_counter() - t0):.2f} s")
    # the kiosk still runs on the fallback, but slower (about 1.5x the CPU) and with fewer events
    c.add("tracker", api == "scheduled", "the scheduled tracker" if api == "scheduled" else
          "fell back to MediaPipe's landmarker: the scheduled tracker could not be built",
          "reinstall mediapipe==0.10.21 --no-deps (scripts/setup.sh); the log of `run` says why",
          essential=False)


def check_scenes(c: Checks) -> None:
    bad = []
    for n in scenes.available():
        try:
            scenes.load(n)
        except Exception as e:  # noqa: BLE001
            bad.append(f"{n}: {e}")
    c.add("scenes", not bad, "; ".join(bad) if bad else ", ".join(scenes.available()),
          "fix the named key in app/scenes")
    rec = wiring.bundled_recording()
    ok, detail = rec is not None, str(rec) if rec else "none in recordings/"
    if rec is not None:
        try:
            from gestures.recording import read_recording

            header, frames = read_recording(rec)
            detail = f"{rec.name}: {len(frames)} frames at {header.get('fps')} fps"
        except Exception as e:  # noqa: BLE001
            ok, detail = False, f"{rec.name}: {e}"
    c.add("recording", ok, detail, "the attract mode and camera-less runs need one "
          "(waterdrop record --source ... --out recordings/NAME.jsonl)")


def check_output(c: Checks, folder: str) -> None:
    p = Path(folder)
    try:
        with tempfile.NamedTemporaryFile(dir=p, prefix=".waterdrop-doctor-"):
            pass
        c.add("output", True, f"{p.resolve()} is writable")
    except OSError as e:
        c.add("output", False, f"{p}: {e.strerror}", "run from a writable folder or give --out-dir")


def plan(c: Checks) -> None:
    """What `make run` would do here, from the checks above."""
    from sim import backend

    rows = {r["check"]: r for r in c.rows}
    cam = rows.get("camera", {}).get("ok")
    sc = scenes.load(scenes.DEFAULT_SCENE)
    name = sc.name if backend.is_gpu() or not sc.cpu_variant else sc.cpu_variant
    src = "webcam:0" if cam else (str(wiring.bundled_recording() or "no recording"))
    out = "a window" if rows.get("display", {}).get("ok") else "waterdrop-run.mp4 (no display)"
    c.add("kiosk", c.essential_ok, f"make run: scene {name}, source {src}, to {out}",
          "fix the FAIL lines marked essential above", essential=False)


def _run(args) -> int:
    c = Checks()
    check_python(c)
    check_scenes(c)
    check_output(c, args.out_dir)
    check_display(c)
    check_cameras(c, args.cameras)
    check_model(c)
    check_backend(c)
    plan(c)
    if args.json:
        json.dump({"ok": c.essential_ok, "checks": c.rows}, sys.stdout)
        sys.stdout.write("\n")
    return 0 if c.essential_ok else 1
