"""Where frames go: an mp4 file (OpenCV) or a window (Taichi's GUI); with no sink the loop renders
and shows nothing (the soak test).

Every sink has `write(img) -> list of commands` ("quit", "reset", "hud") and `close()`.
Images are (H, W, 3) uint8 RGB, as the renderer makes them.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from app.errors import UserError

log = logging.getLogger("waterdrop.sinks")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def check_output_path(path: str | Path, *, force: bool = False, suffixes=(".mp4",)) -> Path:
    """Fail before any work when an output cannot be written (or would replace a file)."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UserError(f"{p}: output must end in {' or '.join(suffixes)}")
    if p.exists() and not force:
        raise UserError(f"{p}: exists; use --force to replace it")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise UserError(f"{p}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise UserError(f"{p}: folder {parent} is not writable")
    return p


class VideoSink:
    """mp4 (mp4v) through cv2.VideoWriter. Written to a hidden temporary file beside the target and
    renamed on close, so an interrupted run leaves no half-written video under the asked name."""

    def __init__(self, path: str | Path, fps: float, *, force: bool = False) -> None:
        self.path = check_output_path(path, force=force)
        self.fps = float(fps)
        self.tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix}")
        self._writer = None
        self._size: tuple[int, int] | None = None
        self.frames = 0

    def write(self, img: np.ndarray) -> list[str]:
        import cv2

        h, w = img.shape[:2]
        if self._writer is None:
            self._size = (w, h)
            self._writer = cv2.VideoWriter(str(self.tmp), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self._writer.isOpened():
                self._writer = None
                raise UserError(f"{self.path}: cannot open a video writer (mp4v)")
        elif (w, h) != self._size:
            raise ValueError(f"frame size changed from {self._size} to {(w, h)}")
        self._writer.write(np.ascontiguousarray(img[:, :, ::-1]))
        self.frames += 1
        return []

    def close(self) -> None:
        if self._writer is None:
            return
        self._writer.release()
        self._writer = None
        if self.frames:
            os.replace(self.tmp, self.path)
            log.info("wrote %s (%d frames, %.0f fps)", self.path, self.frames, self.fps)
        else:
            self.tmp.unlink(missing_ok=True)

    def abort(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        self.tmp.unlink(missing_ok=True)


class WindowSink:
    """A Taichi GUI window; the picture is scaled to the window. Keys: q / Esc quit, r reset, f HUD.

    `fullscreen` opens the window borderless at the screen's size (at 0, 0)."""

    def __init__(self, size: tuple[int, int] = (960, 540), *, fullscreen: bool = False,
                 title: str = "waterdrop") -> None:
        if not has_display():
            raise UserError("no display here (DISPLAY is not set); use --out FILE.mp4")
        from sim import backend  # first: it sets Taichi's quiet/offline environment

        backend.init()  # ti.GUI needs Taichi up; the one init lives in sim.backend
        import taichi as ti
        self._ti = ti
        if fullscreen:
            size = screen_size() or size
        self.size = (int(size[0]), int(size[1]))
        try:
            self.gui = ti.GUI(title, res=self.size, fullscreen=fullscreen, fast_gui=False)
        except Exception as e:  # noqa: BLE001 - X errors come as RuntimeError and friends
            raise UserError(f"cannot open a window on {os.environ.get('DISPLAY')}: {e}") from None
        self.frames = 0
        self._cursor = hide_cursor() if fullscreen else None

    def write(self, img: np.ndarray) -> list[str]:
        ti = self._ti
        cmds: list[str] = []
        if not self.gui.running:
            return ["quit"]
        img = fit(img, self.size)
        # ti.GUI wants (W, H, 3) with the origin at the bottom left.
        self.gui.set_image(np.ascontiguousarray(np.flip(img, 0).transpose(1, 0, 2)))
        self.gui.show()
        self.frames += 1
        for e in self.gui.get_events(ti.GUI.PRESS):
            if e.key in ("q", ti.GUI.ESCAPE, ti.GUI.EXIT):
                cmds.append("quit")
            elif e.key == "r":
                cmds.append("reset")
            elif e.key == "f":
                cmds.append("hud")
        return cmds

    def close(self) -> None:
        try:
            self.gui.close()
        except Exception:  # noqa: BLE001
            pass
        if self._cursor is not None:
            self._cursor.close()
            self._cursor = None


class _HiddenCursor:
    """Keeps the X pointer hidden (XFixes) for as long as this display connection is open."""

    def __init__(self, x11, dpy) -> None:
        self._x11, self._dpy = x11, dpy

    def close(self) -> None:
        self._x11.XCloseDisplay(self._dpy)


def hide_cursor() -> _HiddenCursor | None:
    """Hide the mouse pointer over the whole screen (kiosk); None where X or XFixes is missing."""
    import ctypes
    import ctypes.util

    try:
        x11 = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
        xfixes = ctypes.CDLL(ctypes.util.find_library("Xfixes") or "libXfixes.so.3")
    except OSError:
        log.info("libXfixes not found: the pointer stays visible (install libxfixes3 or unclutter)")
        return None
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XDefaultRootWindow.restype = ctypes.c_ulong
    x11.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x11.XFlush.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    xfixes.XFixesHideCursor.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
    dpy = x11.XOpenDisplay(None)
    if not dpy:
        return None
    xfixes.XFixesHideCursor(dpy, x11.XDefaultRootWindow(dpy))
    x11.XFlush(dpy)
    return _HiddenCursor(x11, dpy)


def fit(img: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Scale an image to fit (width, height) keeping its aspect ratio; black bars fill the rest."""
    import cv2

    w, h = int(size[0]), int(size[1])
    ih, iw = img.shape[:2]
    if (iw, ih) == (w, h):
        return img
    s = min(w / iw, h / ih)
    nw, nh = max(1, round(iw * s)), max(1, round(ih * s))
    scaled = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_LINEAR)
    if (nw, nh) == (w, h):
        return scaled
    out = np.zeros((h, w, 3), np.uint8)
    x0, y0 = (w - nw) // 2, (h - nh) // 2
    out[y0:y0 + nh, x0:x0 + nw] = scaled
    return out


def screen_size() -> tuple[int, int] | None:
    """The X screen's size via xdpyinfo or xrandr, when either is installed."""
    import re
    import subprocess

    probes = ((["xdpyinfo"], r"dimensions:\s+(\d+)x(\d+)"),
              (["xrandr", "--current"], r"current (\d+) x (\d+)"))
    for cmd, pat in probes:
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=5).stdout
        except (OSError, subprocess.SubprocessError):
            continue
        m = re.search(pat, out)
        if m:
            return int(m.group(1)), int(m.group(2))
    return None


class TeeSink:
    """Several sinks at once (a window and an mp4); commands from any of them count."""

    def __init__(self, sinks: list) -> None:
        self.sinks = sinks

    def write(self, img: np.ndarray) -> list[str]:
        cmds: list[str] = []
        for s in self.sinks:
            cmds.extend(s.write(img) or [])
        return cmds

    def close(self) -> None:
        for s in self.sinks:
            s.close()

    def abort(self) -> None:
        for s in self.sinks:
            (getattr(s, "abort", None) or s.close)()
