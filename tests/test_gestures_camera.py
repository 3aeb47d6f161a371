"""Camera settings from a scene's [gestures] table, applied to a fake camera (no device needed)."""

import cv2
import pytest

from gestures import camera
from gestures.camera import CameraSettings, CameraSettingsError


class FakeCap:
    """A cv2.VideoCapture stand-in; `manual` is the auto-exposure value it understands."""

    def __init__(self, manual=1.0, exposure_range=(1, 5000), gain=True):
        self.props = {cv2.CAP_PROP_AUTO_EXPOSURE: 3.0, cv2.CAP_PROP_EXPOSURE: 333.0, cv2.CAP_PROP_GAIN: 10.0}
        self.manual, self.range, self.gain = manual, exposure_range, gain

    def set(self, prop, v):
        if prop == cv2.CAP_PROP_AUTO_EXPOSURE and v != self.manual:
            return False
        if prop == cv2.CAP_PROP_EXPOSURE and (self.props[cv2.CAP_PROP_AUTO_EXPOSURE] != self.manual
                                              or not self.range[0] <= v <= self.range[1]):
            return False
        if prop == cv2.CAP_PROP_GAIN and not self.gain:
            return False
        self.props[prop] = float(v)
        return True

    def get(self, prop):
        return self.props.get(prop, 0.0)


def test_defaults_leave_the_camera_alone():
    s = CameraSettings.from_dict({"x_range": [0, 1]})
    assert s == CameraSettings() and s.exposure_ms is None and s.size == (640, 480)
    cap = FakeCap()
    assert camera.apply(cap, s) == []
    assert cap.get(cv2.CAP_PROP_AUTO_EXPOSURE) == 3.0


@pytest.mark.parametrize("manual", [1.0, 0.25])
def test_manual_exposure_is_set_in_either_convention(manual):
    cap = FakeCap(manual=manual)
    lines = camera.apply(cap, CameraSettings.from_dict({"camera_exposure_ms": 8, "camera_gain": 40}))
    assert lines == ["exposure 8 ms: set", "gain 40: set"]
    assert cap.get(cv2.CAP_PROP_EXPOSURE) == 80.0  # V4L2 units of 100 us
    assert camera.report(cap) == {"auto_exposure": "manual", "exposure": "8 ms", "gain": "40"}


def test_a_camera_that_refuses_says_so():
    cap = FakeCap(exposure_range=(100, 5000), gain=False)
    lines = camera.apply(cap, CameraSettings(exposure_ms=2.0, gain=5.0))
    assert lines[0].startswith("exposure 2 ms: refused") and lines[1] == "gain 5: refused"


@pytest.mark.parametrize("table, key", [
    ({"camera_exposure_ms": 0}, "camera_exposure_ms"),
    ({"camera_exposure_ms": "short"}, "camera_exposure_ms"),
    ({"camera_gain": -1}, "camera_gain"),
    ({"camera_size": [1280]}, "camera_size"),
    ({"camera_size": [1280.5, 720]}, "camera_size"),
])
def test_bad_keys_name_themselves(table, key):
    with pytest.raises(CameraSettingsError, match=f"gestures.{key}"):
        CameraSettings.from_dict(table)


def test_scene_table_with_camera_keys():
    from gestures.interaction import ControlMapping, MappingError

    table = {"x_range": [-0.2, 0.2], "camera_exposure_ms": 6, "camera_size": [1280, 720]}
    assert ControlMapping.from_dict(table).x_range == (-0.2, 0.2)
    assert CameraSettings.from_dict(table) == CameraSettings(exposure_ms=6.0, size=(1280, 720))
    with pytest.raises(MappingError, match="gestures.camera_gain"):
        ControlMapping.from_dict({"camera_gain": "loud"})


class Cam(FakeCap):
    def isOpened(self):
        return True

    def read(self):
        import time

        import numpy as np

        time.sleep(0.005)
        return True, np.zeros((48, 64, 3), np.uint8)

    def release(self):
        pass


def test_webcam_applies_the_configured_settings_when_it_opens():
    from gestures import sources

    opened = []
    sources.configure_cameras(CameraSettings(exposure_ms=5.0))
    try:
        src = sources.WebcamSource(0, capture=lambda i: opened.append(Cam()) or opened[-1])
        src.close()
    finally:
        sources.configure_cameras(CameraSettings())
    assert opened[0].get(cv2.CAP_PROP_EXPOSURE) == 50.0
    assert opened[0].get(cv2.CAP_PROP_AUTO_EXPOSURE) == 1.0


def test_doctor_line_says_exposure_gain_and_what_the_scene_got():
    from app.cmd_doctor import _exposure_line

    assert _exposure_line(FakeCap(), CameraSettings()) == "exposure auto 33.3 ms, gain 10"
    line = _exposure_line(FakeCap(), CameraSettings(exposure_ms=8.0))
    assert line == "exposure auto 33.3 ms, gain 10; scene exposure 8 ms: set"
    refused = _exposure_line(FakeCap(manual=-1.0), CameraSettings(exposure_ms=8.0))
    assert "scene exposure 8 ms: refused" in refused
