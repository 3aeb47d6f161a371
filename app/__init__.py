"""waterdrop: the kiosk app (CLI, scenes, paced main loop, sinks, reports)."""

import os

# Before cv2 / mediapipe load: their native logs would break the one-line error contract
# (ffmpeg's "moov atom not found" and friends) and clutter the kiosk's log.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
os.environ.setdefault("OPENCV_LOG_LEVEL", "FATAL")  # failures are reported by the caller
os.environ.setdefault("GLOG_minloglevel", "2")
os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
