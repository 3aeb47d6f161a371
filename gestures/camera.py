"""Camera settings a kiosk can fix: capture size, manual exposure, gain; and what the camera reports.

In a dim hall a webcam's auto-exposure lengthens the exposure to 1/30 s and raises the gain:
a waving hand then smears into a blur the hand tracker loses, and the noise grows. A short
manual exposure (4-10 ms) keeps the hand sharp; the picture is darker and noisier, which the
tracker tolerates far better than blur (see gestures/README.md). Scene keys, in [gestures]:

    camera_exposure_ms = 8        # manual exposure in milliseconds ("auto", the default, leaves it)
    camera_gain = 40              # the camera's own gain units ("auto" leaves it)
    camera_size = [1280, 720]     # capture size asked for (default 640x480)

OpenCV's V4L2 backend takes CAP_PROP_EXPOSURE in units of 100 us and CAP_PROP_AUTO_EXPOSURE as
the V4L2 menu value (1 = manual, 3 = aperture priority); some builds use 0.25 / 0.75 instead, so
both are tried and the value read back decides what the camera accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

V4L2_EXPOSURE_UNIT_MS = 0.1
MANUAL_VALUES = (1.0, 0.25)  # V4L2 "manual" in raw and in OpenCV's mapped convention
KEYS = ("camera_exposure_ms", "camera_gain", "camera_size")


class CameraSettingsError(ValueError):
    """A bad camera key in a scene's [gestures] table (the message names it)."""


def _num(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class CameraSettings:
    exposure_ms: float | None = None  # None: the camera's auto-exposure
    gain: float | None = None  # None: leave the gain to the camera
    size: tuple[int, int] = (640, 480)

    @classmethod
    def from_dict(cls, d: dict | None) -> CameraSettings:
        """The camera keys of a [gestures] table (other keys are ignored here)."""
        d = d or {}
        kw = {}
        e = d.get("camera_exposure_ms", "auto")
        if e != "auto":
            if not _num(e) or not 0.05 <= e <= 1000.0:
                raise CameraSettingsError(f"gestures.camera_exposure_ms must be \"auto\" or a number "
                                          f"of milliseconds in [0.05, 1000], got {e!r}")
            kw["exposure_ms"] = float(e)
        g = d.get("camera_gain", "auto")
        if g != "auto":
            if not _num(g) or g < 0:
                raise CameraSettingsError(f"gestures.camera_gain must be \"auto\" or a number >= 0, "
                                          f"got {g!r}")
            kw["gain"] = float(g)
        if "camera_size" in d:
            s = d["camera_size"]
            if not (isinstance(s, list | tuple) and len(s) == 2 and all(isinstance(v, int) and
                                                                    not isinstance(v, bool) for v in s)
                    and 160 <= s[0] <= 7680 and 120 <= s[1] <= 4320):
                raise CameraSettingsError(f"gestures.camera_size must be [width, height] in pixels, "
                                          f"got {s!r}")
            kw["size"] = (int(s[0]), int(s[1]))
        return cls(**kw)


def apply(cap, settings: CameraSettings) -> list[str]:
    """Sets size, exposure and gain on an opened cv2.VideoCapture-like object; returns one line
    per setting saying what the camera took (a camera may refuse any of them)."""
    import cv2

    out = []
    cap.set(cv2.CAP_PROP_FRAME_WIDTH, settings.size[0])
    cap.set(cv2.CAP_PROP_FRAME_HEIGHT, settings.size[1])
    if settings.exposure_ms is not None:
        want = settings.exposure_ms / V4L2_EXPOSURE_UNIT_MS
        manual = False
        for v in MANUAL_VALUES:
            if cap.set(cv2.CAP_PROP_AUTO_EXPOSURE, v) and cap.get(cv2.CAP_PROP_AUTO_EXPOSURE) == v:
                manual = True
                break
        took = cap.set(cv2.CAP_PROP_EXPOSURE, want)
        got = cap.get(cv2.CAP_PROP_EXPOSURE)
        ok = manual and took and abs(got - want) <= max(0.05 * want, 1.0)
        out.append(f"exposure {settings.exposure_ms:g} ms: " + (
            "set" if ok else f"refused (the camera reports {report(cap)['exposure']})"))
    if settings.gain is not None:
        took = cap.set(cv2.CAP_PROP_GAIN, settings.gain)
        ok = took and abs(cap.get(cv2.CAP_PROP_GAIN) - settings.gain) < 1.0
        out.append(f"gain {settings.gain:g}: " + ("set" if ok else "refused"))
    return out


def report(cap) -> dict:
    """Exposure and gain as an opened camera reports them (strings, for doctor)."""
    import cv2

    auto = cap.get(cv2.CAP_PROP_AUTO_EXPOSURE)
    exp = cap.get(cv2.CAP_PROP_EXPOSURE)
    gain = cap.get(cv2.CAP_PROP_GAIN)
    mode = {1.0: "manual", 0.25: "manual", 3.0: "auto", 0.75: "auto"}.get(auto, f"mode {auto:g}")
    # V4L2 reports 100 us units; a value <= 0 (or a tiny one) is a driver's own log2 scale
    ms = f"{exp * V4L2_EXPOSURE_UNIT_MS:g} ms" if exp >= 1 else f"{exp:g} (driver units)"
    return {"auto_exposure": mode, "exposure": ms, "gain": f"{gain:g}" if gain >= 0 else "n/a"}
