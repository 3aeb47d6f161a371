"""Plain data passed between the gesture stages (numpy only)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# MediaPipe hand landmark indices used here.
WRIST, THUMB_TIP = 0, 4
INDEX_MCP, MIDDLE_MCP, RING_MCP, PINKY_MCP = 5, 9, 13, 17
FINGERS = ((5, 6, 8), (9, 10, 12), (13, 14, 16), (17, 18, 20))  # (mcp, pip, tip) of the four fingers
PALM = (WRIST, INDEX_MCP, MIDDLE_MCP, RING_MCP, PINKY_MCP)
TIPS = (8, 12, 16, 20)


@dataclass
class HandObservation:
    """One hand in one frame.

    landmarks: (21, 3) MediaPipe image landmarks, x and y normalised to [0, 1] of the image
    (unmirrored), z relative depth in the same scale as x. world: (21, 3) metres about the hand's
    centre, or None. image_size: (width, height) in pixels. handedness as reported by the model.
    settled: a fresh detection whose landmarks the tracker re-ran on their own square until the
    size held (so not a first guess up to 25 % small). creeping: the tracker ran the landmark
    model again on the square these landmarks give, in the same frame, and the hand came out larger
    again: its landmarks were still growing to the hand's size from a small reading (these are the
    re-run's), so the sizes read before were small too. before: the same hand read in earlier
    frames, which the tracker looked back into when it first found it: (t, palm width px, palm
    shape, palm centre x px, y px) per frame, oldest first (empty: none).
    """

    landmarks: np.ndarray
    world: np.ndarray | None
    image_size: tuple[int, int]
    handedness: str = "Unknown"
    score: float = 1.0
    settled: bool = False
    creeping: bool = False
    before: tuple[tuple[float, float, float, float, float], ...] = ()

    def __post_init__(self) -> None:
        self.landmarks = np.asarray(self.landmarks, dtype=np.float64).reshape(21, 3)
        if self.world is not None:
            self.world = np.asarray(self.world, dtype=np.float64).reshape(21, 3)
        self.image_size = (int(self.image_size[0]), int(self.image_size[1]))

    @property
    def pixels(self) -> np.ndarray:
        """(21, 2) landmark positions in pixels."""
        return self.landmarks[:, :2] * np.array(self.image_size, dtype=np.float64)

    @property
    def palm_center(self) -> np.ndarray:
        """Palm centre (mean of wrist and the four finger bases), normalised image coords (x, y)."""
        return self.landmarks[list(PALM), :2].mean(axis=0)

    @property
    def palm_center_px(self) -> np.ndarray:
        return self.pixels[list(PALM)].mean(axis=0)

    @property
    def palm_width(self) -> float:
        """Palm size in pixels: mean edge of the wrist / index-base / pinky-base triangle.

        It is about the width of the palm, does not change when the hand turns in the image
        plane, and grows in proportion as the hand comes closer. All gesture thresholds are
        expressed in this unit so that they do not depend on the distance to the camera.
        """
        p = self.pixels
        a, b, c = p[WRIST], p[INDEX_MCP], p[PINKY_MCP]
        return float((np.linalg.norm(a - b) + np.linalg.norm(b - c) + np.linalg.norm(c - a)) / 3.0)

    @property
    def palm_shape(self) -> float:
        """The palm's proportions: wrist -> middle-finger base over palm_width (0 for a point).

        A hand that comes closer or turns in the image plane keeps it; landmarks read on a
        blurred hand do not (dim tuning, a vertical wave: 1.08-1.14 sharp, 0.72-0.82 smeared)."""
        pw = self.palm_width
        p = self.pixels
        return float(np.linalg.norm(p[MIDDLE_MCP] - p[WRIST]) / pw) if pw > 0 else 0.0

    def extended_fingers(self) -> int:
        """How many of the four long fingers are stretched out (tip far from the wrist).

        Uses the world landmarks when present (independent of the view), else image pixels.
        A finger is extended when wrist->tip is longer than 1.15 x wrist->pip and the
        finger's tip is beyond its own base.
        """
        if self.world is not None:
            pts = self.world
        else:
            pts = np.c_[self.pixels, self.landmarks[:, 2:] * self.image_size[0]]
        w = pts[WRIST]
        n = 0
        for mcp, pip, tip in FINGERS:
            d_tip = np.linalg.norm(pts[tip] - w)
            if d_tip > 1.15 * np.linalg.norm(pts[pip] - w) and d_tip > 1.1 * np.linalg.norm(pts[mcp] - w):
                n += 1
        return n

    @property
    def is_open(self) -> bool:
        """Open hand: at least three of the four long fingers extended."""
        return self.extended_fingers() >= 3

    def to_dict(self, digits: int = 5) -> dict:
        d = {
            "handedness": self.handedness,
            "score": round(float(self.score), 4),
            "landmarks": np.round(self.landmarks, digits).tolist(),
        }
        if self.world is not None:
            d["world"] = np.round(self.world, digits).tolist()
        if self.settled:
            d["settled"] = True
        if self.creeping:
            d["creeping"] = True
        if self.before:
            d["before"] = [[float(b[0])] + [round(float(v), 4) for v in b[1:]] for b in self.before]
        return d

    @classmethod
    def from_dict(cls, d: dict, image_size: tuple[int, int]) -> HandObservation:
        return cls(
            landmarks=np.asarray(d["landmarks"], dtype=np.float64),
            world=None if d.get("world") is None else np.asarray(d["world"], dtype=np.float64),
            image_size=image_size,
            handedness=str(d.get("handedness", "Unknown")),
            score=float(d.get("score", 1.0)),
            settled=bool(d.get("settled", False)),
            creeping=bool(d.get("creeping", False)),
            before=tuple(tuple(float(v) for v in b) for b in d.get("before") or ()),
        )


@dataclass
class Frame:
    """One frame from a source: index, time in seconds (from the source's clock), the BGR image
    (None for landmark recordings) and, for recordings, the hands already observed."""

    index: int
    t: float
    image: np.ndarray | None
    hands: list[HandObservation] | None = None


@dataclass
class GestureEvent:
    t: float
    gesture: str  # "wave" | "push"
    frame: int | None = None


@dataclass
class Control:
    """What the hand asks of the scene this frame, in scene units (metres, y up).

    target: where the container should be (None: leave it where it is); velocity: the target's
    velocity after speed limiting; force: body acceleration (m/s^2) for scenes driven by force.
    """

    target: tuple[float, float, float] | None = None
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    extra: dict = field(default_factory=dict)
