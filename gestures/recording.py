"""Landmark recordings: JSON Lines, one header line then one line per frame.

Header: {"format": "waterdrop-landmarks", "version": 1, "fps": 30.0, "source": "...",
         "image_size": [640, 480], ...extra keys allowed}
Frame:  {"frame": 0, "t": 0.0, "hands": [{"handedness": "Right", "score": 0.98,
         "landmarks": [[x, y, z] * 21], "world": [[x, y, z] * 21]}]}
landmarks are MediaPipe's normalised image coordinates of the unmirrored image, world in metres;
optional per hand: "settled", "creeping" (true) and "before" (rows [t, palm width px, palm shape,
palm centre x px, y px]: the hand read in earlier frames when it was first found).
Files are written to a temporary name next to the target and renamed when complete, so a reader
never sees half a file; an existing file is replaced only with force=True. Numpy/stdlib only.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from gestures.types import Frame, HandObservation

FORMAT = "waterdrop-landmarks"
VERSION = 1


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


class RecordingError(ValueError):
    """A malformed or truncated recording; the message names the file and line."""


class RecordingExists(FileExistsError):
    pass


class RecordingWriter:
    """Writes a recording atomically. Use as a context manager; an exception discards the file."""

    def __init__(self, path: str | os.PathLike, fps: float, image_size: tuple[int, int], source: str = "",
                 force: bool = False, **extra) -> None:
        self.path = Path(path)
        if self.path.exists() and not force:
            raise RecordingExists(f"{self.path} exists; use --force to overwrite it")
        if not self.path.parent.is_dir():
            raise FileNotFoundError(f"folder {self.path.parent} does not exist")
        if not (fps > 0 and math.isfinite(fps)):
            raise ValueError(f"recording fps must be > 0, got {fps}")
        self.header = {"format": FORMAT, "version": VERSION, "fps": float(fps), "source": str(source),
                       "image_size": [int(image_size[0]), int(image_size[1])], **extra}
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        self._tmp = Path(tmp)
        self._f = os.fdopen(fd, "w", encoding="utf-8")
        self._f.write(json.dumps(self.header) + "\n")
        self._last_t = -math.inf
        self.frames = 0

    def write(self, index: int, t: float, hands: list[HandObservation]) -> None:
        if not t > self._last_t:
            raise ValueError(f"recording times must increase (frame {index}: {t} after {self._last_t})")
        self._last_t = t
        line = {"frame": int(index), "t": float(t), "hands": [h.to_dict() for h in hands]}
        self._f.write(json.dumps(line, separators=(",", ":")) + "\n")
        self.frames += 1

    def close(self) -> None:
        """Finishes the file and moves it into place."""
        if self._f.closed:
            return
        self._f.close()
        os.chmod(self._tmp, 0o666 & ~_umask())  # mkstemp makes it private; give it normal rights
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        if not self._f.closed:
            self._f.close()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def _landmarks(v, where: str, key: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise RecordingError(f"{where}: {key} is not a 21x3 array of numbers") from None
    if a.shape != (21, 3) or not np.isfinite(a).all():
        raise RecordingError(f"{where}: {key} must be 21x3 finite numbers, got shape {a.shape}")
    return a


def parse_header(line: str, name: str = "recording") -> dict:
    where = f"{name}: line 1"
    try:
        h = json.loads(line)
    except json.JSONDecodeError as e:
        raise RecordingError(f"{where}: not JSON ({e.msg})") from None
    if not isinstance(h, dict) or h.get("format") != FORMAT:
        raise RecordingError(f"{where}: not a {FORMAT} header")
    if h.get("version") != VERSION:
        raise RecordingError(f"{where}: unsupported version {h.get('version')!r} (this reads {VERSION})")
    fps, size = h.get("fps"), h.get("image_size")
    if not (isinstance(fps, int | float) and fps > 0):
        raise RecordingError(f"{where}: fps must be a positive number")
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and v > 0 for v in size)):
        raise RecordingError(f"{where}: image_size must be [width, height]")
    return h


def parse_frame(line: str, lineno: int, image_size: tuple[int, int], name: str = "recording") -> Frame:
    where = f"{name}: line {lineno}"
    try:
        d = json.loads(line)
    except json.JSONDecodeError as e:
        raise RecordingError(f"{where}: not JSON ({e.msg}; truncated file?)") from None
    if not isinstance(d, dict):
        raise RecordingError(f"{where}: a frame must be a JSON object")
    idx, t, hands = d.get("frame"), d.get("t"), d.get("hands")
    if not isinstance(idx, int) or isinstance(idx, bool) or idx < 0:
        raise RecordingError(f"{where}: frame must be a non-negative integer")
    if not isinstance(t, int | float) or isinstance(t, bool) or not math.isfinite(t):
        raise RecordingError(f"{where}: t must be a number")
    if not isinstance(hands, list):
        raise RecordingError(f"{where}: hands must be a list")
    obs = []
    for k, h in enumerate(hands):
        if not isinstance(h, dict) or "landmarks" not in h:
            raise RecordingError(f"{where}: hands[{k}] needs landmarks")
        lm = _landmarks(h["landmarks"], where, f"hands[{k}].landmarks")
        w = None if h.get("world") is None else _landmarks(h["world"], where, f"hands[{k}].world")
        score = h.get("score", 1.0)
        if not isinstance(score, int | float):
            raise RecordingError(f"{where}: hands[{k}].score must be a number")
        obs.append(HandObservation(lm, w, image_size, str(h.get("handedness", "Unknown")), float(score),
                                   settled=h.get("settled") is True, creeping=h.get("creeping") is True,
                                   before=_before(h.get("before", []), where, k)))
    return Frame(index=idx, t=float(t), image=None, hands=obs)


def _before(v, where: str, k: int) -> tuple[tuple[float, ...], ...]:
    """A hand's look-back readings: rows of five finite numbers (t, width, shape, x, y)."""
    try:
        if not isinstance(v, list):
            raise TypeError
        a = np.asarray(v, dtype=np.float64).reshape(-1, 5) if v else np.zeros((0, 5))
    except (TypeError, ValueError):
        raise RecordingError(f"{where}: hands[{k}].before must be rows of 5 numbers") from None
    if not np.isfinite(a).all():
        raise RecordingError(f"{where}: hands[{k}].before must be finite numbers")
    return tuple(tuple(float(x) for x in row) for row in a)


def iter_recording(path: str | os.PathLike) -> tuple[dict, Iterator[Frame]]:
    """Opens a recording; returns its header and an iterator over its frames.

    Errors (RecordingError, naming the line) come from the header at once and from each frame as
    it is read, so a truncated file fails at the line where it breaks.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording {path} not found")
    f = path.open("r", encoding="utf-8")
    first = f.readline()
    if not first.strip():
        f.close()
        raise RecordingError(f"{path.name}: line 1: empty file, no header")
    try:
        header = parse_header(first, path.name)
    except RecordingError:
        f.close()
        raise
    size = (header["image_size"][0], header["image_size"][1])

    def frames() -> Iterator[Frame]:
        last = -math.inf
        with f:
            for lineno, line in enumerate(f, start=2):
                if not line.strip():
                    continue
                if not line.endswith("\n"):
                    raise RecordingError(f"{path.name}: line {lineno}: truncated (no line end)")
                fr = parse_frame(line, lineno, size, path.name)
                if not fr.t > last:
                    raise RecordingError(f"{path.name}: line {lineno}: t={fr.t} does not increase")
                last = fr.t
                yield fr

    return header, frames()


def read_recording(path: str | os.PathLike) -> tuple[dict, list[Frame]]:
    """Reads a whole recording (validating every line)."""
    header, it = iter_recording(path)
    return header, list(it)
