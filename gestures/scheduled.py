"""A hand tracker that decides itself when the palm detector runs: one followed hand every
frame, one more model run every few frames.

MediaPipe's landmarker runs its palm detector on every frame where it tracks fewer hands than
it may, and never while it tracks that many: with `num_hands=2` and one hand in view a frame
costs a palm detection and a landmark model (about 21 ms CPU on 2 cores), and two signers' hands
in the background hold both slots so a visitor's hand that comes in is never looked for. Here
the two models run as separate MediaPipe graphs (the wheel's own PalmDetectionCpu and
HandLandmarkCpu subgraphs, full models) and the schedule is ours:

- the primary hand (the largest, a fist counting `FIST_WEIGHT` of its size, as the interaction
  chooses) gets the landmark model on every frame;
- every `extra_every`-th frame runs one more model: the palm detector (new hands away from the
  tracked ones become secondaries), or, on alternate turns, the landmark model on one secondary
  (round-robin, the newest first) — a secondary that then scores `TAKEOVER` x the primary
  becomes the primary (an open hand over a fist as soon as it scores more; a fist never over
  an open hand);
- while no hand is tracked the detector runs on every frame (a hand that comes in is found at
  once, the same cost as MediaPipe's loop then); for `HOLD_S` after an open primary was
  lost (a blurred wave drops out for a few frames) no fist is promoted, nor an open hand that
  neither continues it nor outscores it, and the landmark model looks for it along its last
  motion on alternate frames, the detector on the others;
- the largest new hand a detection finds gets its landmarks in the same frame;
- while the primary is a fist (it cannot gesture) the detector runs instead of its landmarks
  on alternate frames;
- a primary that grew since its last run is run again on its new square in the same frame: a
  reading that grows again is landmarks creeping up to the hand's size, flagged `creeping`;
- an open hand just found that could be followed is looked for in the frames before (the last
  few pictures are kept): its readings there go out with it (`before`), for the push to grow from.

So a frame costs one landmark model, plus one more model run every `extra_every` frames; and a
hand coming in while others are tracked is found within `2 * extra_every` frames. A secondary
is reported only in the frames where its landmarks were refreshed. The schedule counts frames;
every wait and speed is in seconds, from the frames' time stamps (a camera at 15 or 60 fps, or a
replay with dropped frames, waits as long as one at 30).
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from gestures.classifiers import FramePeriod, longer
from gestures.config import DEFAULT
from gestures.tracker import TrackerError, model_files, observe_frame
from gestures.types import Frame, HandObservation
from gestures.zoom import tiles

FIST_WEIGHT = 0.6  # a closed hand counts this much of its size (only an open hand gestures)
TAKEOVER = 1.25  # a secondary takes the primary's place when it scores this much more
MAX_SECONDARY = 2
# a primary as slow as the push detector's re-arm thresholds (palm widths / s, d log(width) / dt
# per s) gives its landmark run in an extra turn's frame to that turn, and is reported as last seen
# there
STILL_SPEED = DEFAULT.push_rearm_speed
STILL_RATE = DEFAULT.push_rearm_rate
# a detection's square is about 3.5 palm widths (5-95 %: 2.9-4.1, near and dim tuning clips); a new
# hand whose square says it is under REFINE_MARGIN of the primary's score waits for its turn
SQUARE_PER_PALM = 3.5
REFINE_MARGIN = 0.8
HOLD_S = DEFAULT.max_gap_s  # after an open primary is lost, no fist is promoted for this long
# ... and its square, moved on in the direction of its last motion by GHOST_STEPS palm widths in
# turn (a wave's swing is 1.2-2.6 palm widths), gets the landmark model on alternate frames (the detector on
# the others): a fast dim wave is found by the detector at one of its turns only, where the
# background is plain, and lost in the swing away from it
GHOST_STEPS = (0.75, 1.5, 2.25)
GHOST_REACH = 2.5  # a hand within a palm width of the way it went, so far on, continues it
# ... in its last square enlarged by this: a pushing dim hand lost in its blur for 7 frames, then
# 17, was found in none of them in its last square, in every one in a square 1.3-2x as large
# (held-out dim7_10); the push's palm-proportion test keeps the sizes it then reads of a blurred
# hand from counting (GestureConfig.push_shape_tol)
SEEK_SCALE = 1.3
# a detection on whose square the landmark model finds no hand is tried once more on the square
# enlarged by this: the palm detector gave a large dim hand (a still 72 px palm, dim5_06) a square
# of 2.0-2.1 palm widths instead of about 3.5 in every look for 0.9 s, the landmark model found no
# hand on it, and the hand was first tracked mid-push (its push missed); on that square enlarged
# 1.3-2x it was found in every look. Only a hand its square was too small for (under SMALL_SQUARE
# of its palm widths: the 5 % end of the usual squares, above) is taken, the failure this is for
# (on the dim tuning rows the test changed no event). Not while a lost open primary is waited for
# (HOLD_S): the detector's squares then lie mostly on that blurred hand, which _seek looks for in
# its own square, and the sizes the retry read of it gave false pushes (dim tuning visits dim3_31,
# dim4_31)
RETRY_SCALE = 1.7
SMALL_SQUARE = 2.9
# the interaction's own wait: while the lost hand is looked for, another open hand takes the
# primary place only if it continues the lost one (within reach, about its size) or scores this
# much more (a signer's open hand promoted in a waving hand's blur held the place for 30 frames)
SAME_HAND_SIZE = DEFAULT.same_hand_size_ratio
HOLD_STILL_S = DEFAULT.hold_lost_s  # the wait after a still open primary was lost
# the lost hand's size for that: the largest of its last RECENT landmark runs (a blurred dim hand
# reads up to 20 % small as it speeds up, just before it is lost: 31 -> 27 px, and a signer's
# 35 px hand then outscored it)
RECENT = 5
# a lost hand is waited for HOLD_S if it was sweeping as the interaction means it: sideways at
# hold_sweep_speed palm widths per second, or over wave_min_swing in the last SWING_S, or growing
# at hold_grow_rate; else HOLD_STILL_S (a signer's hand moving down, lost, had held a visitor's
# waving hand out of the primary place for 16 frames)
SWING_S = DEFAULT.hold_swing_s
# a primary grown by over PROBE_GROWTH since its last run gets one more run on the square its new
# landmarks give, in the same frame: a hand growing in the picture reads about the same again
# (0.92-1.05 on tuning pushes), landmarks still creeping up to the hand's size from a small reading
# grow again (1.04-1.15 a run: dim6_02, a still 63 px hand read at 46 px for a second that crept
# to 62 px in 4 frames, a false push). Grown by over CREEP the re-run is taken, and the hand
# reported `creeping`: the sizes read before it were small, no base for a push
PROBE_GROWTH = 1.04
CREEP = 1.06
# an open hand first found that may take the primary place is looked for in the frames before
# (every LOOK_STEP-th, up to LOOK_BACK_S back, the last PAST frames kept), on the square its own
# landmarks give (SEEK_SCALE larger), each older frame on the square of the one after it: the palm
# detector finds a dim or half-hidden hand late (a still 72 px dim palm given squares too small
# for it for 0.9 s, a dark picture's 46 px palm missed for 0.87 s, a visitor's rising hand taken
# for the signer's beside it), so an early push was first seen mid-push and grew from a size
# already grown. A reading counts once two runs on its square agree within LOOK_AGREE (up to
# LOOK_RUNS runs), it is open, of about the same palm proportions (push_shape_tol) and within
# LOOK_REACH palm widths of the reading after it; the first that is not ends the look.
LOOK_STEP = 3
LOOK_BACK_S = 0.5
PAST = 20
LOOK_AGREE = 0.08
LOOK_RUNS = 3
LOOK_REACH = 2.0

_DETECT = """
input_stream: "image"
output_stream: "rects"
node { calculator: "PalmDetectionCpu" input_stream: "IMAGE:image" output_stream: "DETECTIONS:dets"
       input_side_packet: "MODEL_COMPLEXITY:model_complexity" }
node { calculator: "ImagePropertiesCalculator" input_stream: "IMAGE:image" output_stream: "SIZE:size" }
node { calculator: "BeginLoopDetectionCalculator" input_stream: "ITERABLE:dets" input_stream: "CLONE:size"
       output_stream: "ITEM:det" output_stream: "CLONE:size_item" output_stream: "BATCH_END:ts" }
node { calculator: "PalmDetectionDetectionToRoi" input_stream: "DETECTION:det"
       input_stream: "IMAGE_SIZE:size_item" output_stream: "ROI:rect" }
node { calculator: "EndLoopNormalizedRectCalculator" input_stream: "ITEM:rect" input_stream: "BATCH_END:ts"
       output_stream: "ITERABLE:rects" }
"""

_LANDMARKS = """
input_stream: "image"
input_stream: "roi"
output_stream: "landmarks"
output_stream: "world"
output_stream: "handedness"
output_stream: "next_roi"
node { calculator: "ImagePropertiesCalculator" input_stream: "IMAGE:image" output_stream: "SIZE:size" }
node { calculator: "HandLandmarkCpu" input_stream: "IMAGE:image" input_stream: "ROI:roi"
       output_stream: "LANDMARKS:landmarks" output_stream: "WORLD_LANDMARKS:world"
       output_stream: "HANDEDNESS:handedness" input_side_packet: "MODEL_COMPLEXITY:model_complexity" }
node { calculator: "HandLandmarkLandmarksToRoi" input_stream: "IMAGE_SIZE:size"
       input_stream: "LANDMARKS:landmarks" output_stream: "ROI:next_roi" }
"""


LANDMARK_MODELS = {"full": 1, "lite": 0}  # the wheel's hand_landmark_{full,lite}.tflite


def _graph(text: str, params: dict, outputs: list[str], complexity: int = 1):
    from google.protobuf import text_format
    from mediapipe.framework import calculator_pb2
    from mediapipe.python.solution_base import SolutionBase

    model_files()  # a clear error when the wheel lacks its models
    cfg = text_format.Parse(text, calculator_pb2.CalculatorGraphConfig())
    return SolutionBase(graph_config=cfg, side_inputs={"model_complexity": complexity},
                        calculator_params=params, outputs=outputs)


@dataclass
class _Picture:
    """One frame as the models get it: RGB at full size and at most `main_width` wide."""

    full: np.ndarray
    small: np.ndarray
    size: tuple[int, int]  # full size (w, h): landmarks come back normalised to it


@dataclass
class _Track:
    roi: object  # mediapipe NormalizedRect: where to run the landmark model next
    detected: bool = False  # its square is the palm detector's (not yet refined), not a guess
    hand: HandObservation | None = None  # its last landmarks (None: a detection not yet refined)
    at: int = 0  # the frame of those landmarks
    t: float = 0.0  # ... and its time stamp (s)
    still: bool = False  # it barely moved or changed size between its last two landmark runs
    step: tuple[float, float] = (0.0, 0.0)  # its palm centre's velocity (pixels / s), last two runs
    grow: float = 0.0  # its palm width's growth rate (d log(width) / dt, 1/s), last two runs
    sizes: tuple[float, ...] = ()  # its palm widths of the last RECENT landmark runs
    xs: tuple[tuple[float, float], ...] = ()  # (t, palm centre x) of its runs in the last SWING_S


def score(h: HandObservation) -> float:
    """How strongly a hand claims the primary place: its size, a fist counting less."""
    return h.palm_width * (1.0 if h.is_open else FIST_WEIGHT)


def _still(step: tuple[float, float], grow: float, pw: float) -> bool:
    """Whether a hand moved and changed size no faster than the push detector's idea of slow
    (centre under STILL_SPEED palm widths per second, size under STILL_RATE per second), from
    its velocity (pixels / s) and growth rate (1/s) between two landmark runs."""
    return math.hypot(*step) <= STILL_SPEED * max(pw, 1e-6) and abs(grow) <= STILL_RATE


def _sweeping(tr: _Track) -> bool:
    """Whether a track moved as the interaction waits for when it is lost: sideways fast, or
    over wave_min_swing palm widths in its last SWING_S, or growing (see SWING_S)."""
    pw = max(tr.hand.palm_width, 1e-6)
    if abs(tr.step[0]) >= DEFAULT.hold_sweep_speed * pw:
        return True
    xs = [x for _, x in tr.xs]
    if xs and max(xs) - min(xs) >= DEFAULT.wave_min_swing * pw:
        return True
    return tr.grow >= DEFAULT.hold_grow_rate


def _inside(roi, hand: HandObservation) -> bool:
    """Whether a detection's square lies on a tracked hand (its palm centre inside the square)."""
    x, y = hand.palm_center
    return abs(x - roi.x_center) < 0.5 * roi.width and abs(y - roi.y_center) < 0.5 * roi.height


def _alike(a: HandObservation, b: HandObservation) -> bool:
    """Readings one look-back step apart of one hand: palm proportions within push_shape_tol,
    palm centres within LOOK_REACH palm widths."""
    if a.palm_shape <= 0 or b.palm_shape <= 0:
        return False
    near = np.linalg.norm(a.palm_center_px - b.palm_center_px) <= LOOK_REACH * b.palm_width
    return near and abs(math.log(a.palm_shape / b.palm_shape)) <= DEFAULT.push_shape_tol


def _same_hand(a: HandObservation, b: HandObservation) -> bool:
    """Two readings of one hand: palm centres within b's palm width, sizes within SAME_HAND_SIZE."""
    k = a.palm_width / max(b.palm_width, 1e-6)
    near = np.linalg.norm(a.palm_center_px - b.palm_center_px) < b.palm_width
    return bool(near and max(k, 1.0 / max(k, 1e-6)) <= SAME_HAND_SIZE)


def _overlap(a, b) -> bool:
    """Two squares on the same hand (centres within half a side)."""
    return abs(a.x_center - b.x_center) < 0.5 * b.width and abs(a.y_center - b.y_center) < 0.5 * b.height


class MediaPipeModels:
    """The palm detector and the landmark model as two MediaPipe graphs (the wheel's own
    subgraphs; the full palm detector, the full or lite landmark model); no state between calls."""

    def __init__(self, min_detection: float = 0.5, min_presence: float = 0.5,
                 landmark_model: str = "full") -> None:
        if landmark_model not in LANDMARK_MODELS:
            known = ", ".join(LANDMARK_MODELS)
            raise TrackerError(f"landmark model {landmark_model!r}: expected one of {known}")
        try:
            det = {"palmdetectioncpu__TensorsToDetectionsCalculator.min_score_thresh": min_detection}
            self._det = _graph(_DETECT, det, ["rects"])
            lmk = {"handlandmarkcpu__ThresholdingCalculator.threshold": min_presence}
            self._lmk = _graph(_LANDMARKS, lmk, ["landmarks", "world", "handedness", "next_roi"],
                               LANDMARK_MODELS[landmark_model])
        except TrackerError:
            raise
        except Exception as e:  # the graph runtime itself: one clear line
            raise TrackerError(f"MediaPipe graphs unavailable: {e}") from None
        self._warm_up()

    def _warm_up(self) -> None:
        """One run of each graph on a blank picture: the models' first run sets up the runtime
        (100-200 ms), which would otherwise land on the first tracked frame."""
        from mediapipe.framework.formats import rect_pb2

        blank = np.zeros((64, 64, 3), np.uint8)
        self._det.process({"image": blank})
        roi = rect_pb2.NormalizedRect(x_center=0.5, y_center=0.5, width=0.5, height=0.5, rotation=0.0)
        self._lmk.process({"image": blank, "roi": roi})

    def detect(self, rgb: np.ndarray) -> list:
        """Hand squares (NormalizedRect, normalised to rgb) from the palm detector."""
        return list(self._det.process({"image": rgb}).rects or [])

    def landmarks(self, rgb: np.ndarray, roi, size: tuple[int, int]):
        """(hand, next square) from the landmark model on one square; (None, None) if no hand."""
        r = self._lmk.process({"image": rgb, "roi": roi})
        if r.landmarks is None or r.next_roi is None:
            return None, None
        lm = np.array([(p.x, p.y, p.z) for p in r.landmarks.landmark])
        wl = np.zeros((21, 3)) if r.world is None else np.array([(p.x, p.y, p.z) for p in r.world.landmark])
        c = r.handedness.classification[0] if r.handedness is not None else None
        # HandLandmarkCpu labels as for a mirrored picture: swapped to match the Tasks landmarker
        label = {"Left": "Right", "Right": "Left"}.get(c.label, c.label) if c is not None else ""
        return HandObservation(lm, wl, size, label, float(c.score) if c is not None else 0.0), r.next_roi

    def close(self) -> None:
        for g in (self._det, self._lmk):
            if g is not None:
                g.close()
        self._det = self._lmk = None


class ScheduledTracker:
    """tracker.observe(frame) -> list[HandObservation]: the primary hand first, then any
    secondary refreshed in this frame. `.stats` counts the model runs."""

    def __init__(self, extra_every: int = 3, detect_turns: int = 2, main_width: int = 640,
                 tile_frac: float = 0.5, min_detection: float = 0.5, min_presence: float = 0.5,
                 settle: int = 3, landmark_model: str = "full", skip_still: bool = True,
                 refine_margin: float = REFINE_MARGIN, probe: bool = True, seek_scale: float = SEEK_SCALE,
                 retry_scale: float = RETRY_SCALE, look_back: float = LOOK_BACK_S, models=None) -> None:
        self._models = models if models is not None else MediaPipeModels(min_detection, min_presence,
                                                                          landmark_model)
        self.api = "scheduled"
        self.extra_every, self.detect_turns = max(1, int(extra_every)), max(1, int(detect_turns))
        self.main_width, self.tile_frac, self.settle = main_width, tile_frac, settle
        self.skip_still, self.refine_margin = skip_still, refine_margin
        self.probe = probe  # the re-run of a grown primary (PROBE_GROWTH, CREEP)
        self.seek_scale = seek_scale  # the lost hand's square scaled by this where it is looked for
        # a detection's square that gave no hand is tried again this much larger (<= 1: not)
        self.retry_scale = retry_scale
        self.look_back = look_back  # seconds a new hand is looked for in the frames before (0: not)
        self._past: deque[tuple[float, _Picture]] = deque(maxlen=PAST)
        self._shown: deque[tuple[float, list[HandObservation]]] = deque(maxlen=PAST)  # what was reported
        self._looks = 0
        self._primary: _Track | None = None
        self._secondary: list[_Track] = []
        self._n = 0
        self._t = -math.inf  # the frame's time stamp (s)
        self._period = FramePeriod()  # the frame period: half of it is the waits' tolerance
        self._turn = 0
        self._lost_n, self._lost_t = 0, -math.inf  # the frame (and time) an open primary was last lost
        self._ghost: _Track | None = None  # that primary, looked for along its motion while holding
        self.stats = {"landmarks": 0, "detect": 0, "frames": 0, "skipped": 0}

    def observe(self, frame: Frame) -> list[HandObservation]:
        return observe_frame(self, frame)

    def observe_image(self, bgr: np.ndarray, t: float) -> list[HandObservation]:
        """Tracks hands in one BGR image taken at time t (s): the waits and speeds are timed by
        it (a time stamp that does not increase is taken one frame period on)."""
        import cv2

        if self._models is None:
            raise TrackerError("tracker is closed")
        h, w = bgr.shape[:2]
        small = bgr if w <= self.main_width else cv2.resize(
            bgr, (self.main_width, round(h * self.main_width / w)), interpolation=cv2.INTER_AREA)
        rgb = lambda im: np.ascontiguousarray(cv2.cvtColor(im, cv2.COLOR_BGR2RGB))  # noqa: E731
        pic = _Picture(rgb(bgr), rgb(small) if small is not bgr else None, (w, h))
        if pic.small is None:
            pic.small = pic.full
        self._n += 1
        self._stamp(t)
        self._past.append((self._t, pic))
        self.stats["frames"] += 1
        out: list[HandObservation] = []
        p = self._primary
        if p is not None and p.hand is not None and not p.hand.is_open and self._n % 2 == 0:
            # a fist cannot gesture: on alternate frames the detector looks for a hand that can
            # instead of the fist's landmarks (a visitor's hand coming up while a signer's fist
            # was tracked was found only after its push, dim1_10)
            out = self._detect(pic)
        elif self._skips(p):
            # a still open hand is as it was a frame ago: it is reported as last seen, measured
            # again in the next frame, and an extra turn due now takes its landmark run
            # (the last frame measured it: a turn due then was put off to this one)
            self.stats["skipped"] += 1
            out = self._extra(pic) if self._due(0) or self._due(-1) else []
        elif not self._follow(pic):  # nothing tracked (or waiting for a lost open hand): look
            if not self._seek(pic):
                out = self._detect(pic, refine=False)
                self._follow(pic)
        elif self._due(0) and not self._skips(self._primary, ahead=1):
            # (a still primary's next frame is skipped: the turn waits for it, one model run a frame)
            out = self._extra(pic)
        shown = [] if self._primary is None else self._arbitrate(
            [self._primary.hand] + [h for h in out if h is not self._primary.hand])
        self._shown.append((self._t, shown))
        return shown

    def _stamp(self, t: float) -> None:
        """The frame's time stamp, forced to increase, and the frame period so far."""
        if not t > self._t:
            t = self._t + (self._period.dt or 1.0 / 30.0) if math.isfinite(self._t) else float(t)
        self._t = t
        self._period.update(t)

    def _due(self, ahead: int) -> bool:
        """Whether this frame (or the one `ahead` frames on) is one of every `extra_every`-th."""
        return (self._n + ahead) % self.extra_every == 0

    def _follow(self, pic: _Picture) -> bool:
        """The landmark model on the primary; if it is gone, on the strongest secondary (one try:
        the rest wait for their turn). False when no hand is tracked."""
        for _ in range(2):
            promoted = self._primary is None
            if promoted:
                self._promote()
            if self._primary is None:
                return False
            if self._refresh(pic, self._primary, probe=self.probe):
                if not promoted or self._continues(self._primary.hand):
                    return True
                # a bare detection promoted while waiting for a lost open hand turned out a fist,
                # or another open hand that neither continues it nor outscores it by TAKEOVER
                self._secondary.append(self._primary)
            elif self._primary.hand is not None and self._primary.hand.is_open and not promoted:
                # (a secondary promoted just now, lost, is no followed hand lost: its square had
                # waited for its turn, and a new wait for it had held off the hands in view)
                self._lost_n, self._lost_t, self._ghost = self._n, self._t, self._primary
            self._primary = None
        return False

    def _continues(self, h: HandObservation) -> bool:
        """Whether a hand may take the primary place now: any, unless an open primary was lost
        less than HOLD_S ago; then no fist, and for HOLD_S after a moving one was lost
        (HOLD_STILL_S after a still one: the interaction's own waits) only an open hand
        that continues it (within SAME_HAND_SIZE of its size, within one palm width of the way
        it went, GHOST_REACH palm widths on from where it was lost) or one that scores TAKEOVER
        x more; its size is the largest of its last RECENT runs."""
        if not self._holding():
            return True
        if not h.is_open:
            return False
        g = self._ghost
        if g is None or g.hand is None or self._waited(HOLD_S if _sweeping(g) else HOLD_STILL_S):
            return True
        size = max(g.sizes or (g.hand.palm_width,))
        if score(h) >= TAKEOVER * size:
            return True
        k = h.palm_width / max(size, 1e-6)
        if max(k, 1.0 / max(k, 1e-6)) > SAME_HAND_SIZE:
            return False
        # near the way it went: within a palm width of the segment from where it was lost to
        # GHOST_REACH palm widths on (a hand found behind it, or off to the side, is another)
        a, b = g.hand.palm_center_px, self._ahead(g, GHOST_REACH)
        ab = b - a
        u = float(np.clip(np.dot(h.palm_center_px - a, ab) / max(float(np.dot(ab, ab)), 1e-9), 0.0, 1.0))
        return float(np.linalg.norm(h.palm_center_px - (a + u * ab))) <= size

    def _ahead(self, g: _Track, reach: float) -> np.ndarray:
        """A lost track's palm centre moved `reach` palm widths on in the direction of its last
        motion (where it was, if it hardly moved: under STILL_SPEED)."""
        d = np.array(g.step)
        n = float(np.linalg.norm(d))
        if n < STILL_SPEED * g.hand.palm_width:
            return g.hand.palm_center_px
        return g.hand.palm_center_px + d / n * reach * g.hand.palm_width

    def _seek(self, pic: _Picture) -> bool:
        """On alternate frames while a lost open primary is waited for, the landmark model on its
        square moved on in the direction of its last motion (GHOST_STEPS palm widths in turn):
        the palm detector finds a blurred dim hand over a busy background late or never (a fast
        dim wave was found at one of its turns only), the landmark model on a square near it
        does. A hand found there that does not continue the lost one joins the secondaries.
        True when the frame's model run went to this."""
        g = self._ghost
        if g is None or g.hand is None or not self._holding() or (self._n - self._lost_n) % 2 == 0:
            return False
        k = (self._n - self._lost_n) // 2
        dx, dy = self._ahead(g, GHOST_STEPS[k % len(GHOST_STEPS)]) - g.hand.palm_center_px
        W, H = pic.size
        roi = copy.deepcopy(g.roi)
        roi.x_center, roi.y_center = g.roi.x_center + float(dx) / W, g.roi.y_center + float(dy) / H
        roi.width, roi.height = g.roi.width * self.seek_scale, g.roi.height * self.seek_scale
        tr = _Track(roi)
        if self._refresh(pic, tr):
            if self._continues(tr.hand):
                tr.step, self._primary, self._ghost = g.step, tr, None
            else:
                self._secondary = ([tr] + self._secondary)[:MAX_SECONDARY]
        return True

    def _skips(self, p: _Track | None, ahead: int = 0) -> bool:
        """Whether the primary's landmark run is skipped in this frame (or `ahead` frames on)."""
        return (self.skip_still and p is not None and p.hand is not None and p.hand.is_open and p.still
                and self._n + ahead - p.at == 1)

    def _holding(self) -> bool:
        """Whether an open primary was lost no more than HOLD_S ago (no fist is promoted)."""
        return not self._waited(HOLD_S)

    def _waited(self, wait: float) -> bool:
        """Whether the last open primary was lost over `wait` s ago (half a frame's tolerance for
        rounding, as in the gesture layer's gap tests)."""
        return longer(self._t - self._lost_t, wait, self._period.dt)

    def _refresh(self, pic: _Picture, tr: _Track, probe: bool = False) -> bool:
        """The landmark model on a track's square; a hand just detected gets up to `settle`
        more runs on its own square in the same frame, until its size holds within 8 %. (The
        first landmarks from a detection's square come out as small as 0.45-0.55 of the hand
        and grow to its size over 3-6 frames, which looked like a push: a false push 0.3 s after
        a 93 px hand was found at 50 px, a push missed under the guard against it.) With `probe`,
        one that grew by PROBE_GROWTH since its last run is re-run once (see CREEP)."""
        fresh = tr.hand is None
        hand, roi = self._landmarks(pic, tr.roi)
        if fresh and hand is None and tr.detected:
            hand, roi = self._retry(pic, tr.roi)
        if fresh:
            hand, roi = self._settle(pic, hand, roi)
            if hand is not None and tr.detected and self._may_lead(tr, hand):
                hand.before = self._look_back(hand, roi)
        elif probe and hand is not None and hand.palm_width > PROBE_GROWTH * tr.hand.palm_width:
            again, roi2 = self._landmarks(pic, roi)
            if again is not None and again.palm_width > CREEP * hand.palm_width:
                hand, roi = again, roi2
                hand.creeping = True
        if hand is None:
            return False
        if not fresh:  # velocity and growth since its last run, per second of the time stamps
            dt = max(self._t - tr.t, 1e-6)
            d = (hand.palm_center_px - tr.hand.palm_center_px) / dt
            tr.step = (float(d[0]), float(d[1]))
            tr.grow = math.log(max(hand.palm_width, 1e-6) / max(tr.hand.palm_width, 1e-6)) / dt
        tr.still = not fresh and _still(tr.step, tr.grow, hand.palm_width)
        tr.sizes = (*tr.sizes, hand.palm_width)[-RECENT:] if not fresh else (hand.palm_width,)
        x = (self._t, float(hand.palm_center_px[0]))
        recent = lambda p: not longer(self._t - p[0], SWING_S, self._period.dt)  # noqa: E731
        tr.xs = tuple(filter(recent, (*tr.xs, x))) if not fresh else (x,)
        tr.hand, tr.roi, tr.at, tr.t = hand, roi, self._n, self._t
        return True

    def _retry(self, pic: _Picture, roi):
        """The landmark model once more on a detection's square enlarged by `retry_scale`, where
        it found no hand on the square itself (see RETRY_SCALE): the hand it finds there if the
        square was under SMALL_SQUARE of its palm widths, else (None, None); none while a lost
        open primary is waited for. The size it reads may be small; the settle runs on its own
        square follow."""
        if self.retry_scale <= 1.0 or self._holding():
            return None, None
        big = copy.deepcopy(roi)
        big.width, big.height = roi.width * self.retry_scale, roi.height * self.retry_scale
        hand, nxt = self._landmarks(pic, big)
        side = max(roi.width * pic.size[0], roi.height * pic.size[1])
        if hand is None or side >= SMALL_SQUARE * hand.palm_width:
            return None, None  # no hand, or one its own square was not too small for
        return hand, nxt

    def _settle(self, pic: _Picture, hand: HandObservation | None, roi):
        """Up to `settle` more runs on a fresh detection's own square until its size holds
        within 8 % (then it is flagged `settled`)."""
        for _ in range(self.settle):
            if hand is None:
                break
            again, roi2 = self._landmarks(pic, roi)
            if again is None:
                break
            grew = again.palm_width / hand.palm_width
            hand, roi = again, roi2
            if abs(grew - 1.0) < 0.08:
                hand.settled = True  # its size is no first guess: the push may grow from it
                break
        return hand, roi

    def _may_lead(self, tr: _Track, hand: HandObservation) -> bool:
        """Whether a hand just found is open and could be followed (the primary, or stronger),
        and new: no hand of about its size (SAME_HAND_SIZE) was reported within a palm width of
        it in the last reacquire_gap_s (the gesture layer keeps the history of a hand lost that
        briefly: a look back would only repeat it; 113 of the first 176 looks on dim clips were
        such)."""
        p = self._primary
        if self.look_back <= 0 or not hand.is_open:
            return False
        for t, hands in self._shown:
            if not longer(self._t - t, DEFAULT.reacquire_gap_s, self._period.dt) and any(
                    _same_hand(h, hand) for h in hands):
                return False
        return p is None or p is tr or p.hand is None or score(hand) > score(p.hand)

    def _look_back(self, hand: HandObservation, roi) -> tuple:
        """The hand read in the frames before this one (see LOOK_STEP), oldest first."""
        out = []
        past = list(self._past)[-2::-1]  # the frames before this one, the latest first
        for t, pic in past[LOOK_STEP - 1::LOOK_STEP]:
            if longer(self._t - t, self.look_back, self._period.dt):
                break
            sq = copy.deepcopy(roi)
            sq.width, sq.height = roi.width * self.seek_scale, roi.height * self.seek_scale
            found, roi = self._agreed(pic, sq)
            if found is None or not found.is_open or not _alike(found, hand):
                break
            out.append((t, found.palm_width, found.palm_shape, *map(float, found.palm_center_px)))
            hand = found
        return tuple(reversed(out))

    def _agreed(self, pic: _Picture, roi):
        """(hand, next square) once two runs of the landmark model, each on the square the one
        before gave, agree on its size within LOOK_AGREE (at most LOOK_RUNS runs); else (None, None)."""
        hand, roi = self._landmarks(pic, roi)
        for _ in range(LOOK_RUNS - 1):
            if hand is None:
                break
            again, nxt = self._landmarks(pic, roi)
            if again is None:
                break
            if abs(again.palm_width / hand.palm_width - 1.0) < LOOK_AGREE:
                return again, nxt
            hand, roi = again, nxt
        return None, None

    def _extra(self, pic: _Picture) -> list[HandObservation]:
        """One more model run: the palm detector, or (on alternate turns) one secondary."""
        self._turn += 1
        if not self._secondary or self._turn % (self.detect_turns + 1):
            return self._detect(pic)
        tr = self._secondary.pop(0)
        if not self._refresh(pic, tr):
            return []
        self._secondary.append(tr)  # refreshed: to the back of the queue
        return [tr.hand]

    def _refine_new(self, pic: _Picture, fresh: list[_Track]) -> list[HandObservation]:
        """The landmark model on the largest hand just detected, in the detection's own frame: a
        moving hand had left the detection's square by its turn, up to 6 frames later. Only a hand
        that may take the primary's place: one smaller than that waits for its turn (its square
        tells its size to within about 20 %, and a detection's first landmarks cost up to four
        runs of the model)."""
        for tr in fresh[:1]:
            if not self._may_take_over(tr.roi, pic.size):
                return []
            if self._refresh(pic, tr):
                return [tr.hand]
            self._secondary.remove(tr)
        return []

    def _may_take_over(self, roi, size: tuple[int, int]) -> bool:
        """Whether a detected square holds a hand that could outscore the primary (an open hand
        of the palm width the square stands for, with REFINE_MARGIN to spare)."""
        p = self._primary
        if self.refine_margin <= 0 or p is None or p.hand is None:
            return True
        side = max(roi.width * size[0], roi.height * size[1])
        return side / SQUARE_PER_PALM >= self.refine_margin * score(p.hand)

    def _arbitrate(self, hands: list[HandObservation]) -> list[HandObservation]:
        """Drops a secondary lying on the primary; lets a much stronger secondary take over."""
        p = self._primary
        keep = [p.hand]
        for tr in list(self._secondary):
            h = tr.hand
            if h is None or not any(o is h for o in hands[1:]):
                continue
            gap = np.linalg.norm(h.palm_center_px - p.hand.palm_center_px)
            if gap < 0.5 * max(h.palm_width, p.hand.palm_width):
                self._secondary.remove(tr)  # the same hand found twice
                continue
            keep.append(h)
            # a fist cannot gesture: an open hand that outscores it takes over without the margin,
            # and a fist never takes over from an open hand (as in the interaction's choice; a
            # bystander's raised fist took the place of a waving hand)
            margin = 1.0 if h.is_open and not p.hand.is_open else TAKEOVER
            if (h.is_open or not p.hand.is_open) and score(h) > margin * score(p.hand):
                self._secondary.remove(tr)
                self._secondary.insert(0, p)
                self._primary = p = tr
        keep.sort(key=lambda h: h is not p.hand)
        return keep

    def _promote(self) -> None:
        """The strongest secondary becomes the primary (a refined one before a bare detection,
        which the detector listed largest first). For HOLD_S after an open primary was lost
        no fist is promoted: in dim light a waving hand drops out in every fast swing, and a
        signer's fist promoted then held the primary place while the detector looked every
        third frame only (dim3_06); meanwhile the detector runs on every frame."""
        ok = [tr for tr in self._secondary if tr.hand is None or self._continues(tr.hand)]
        if not ok:
            return
        best = max(ok, key=lambda tr: -1.0 if tr.hand is None else score(tr.hand))
        self._secondary.remove(best)
        self._primary = best

    def _detect(self, pic: _Picture, refine: bool = True) -> list[HandObservation]:
        """The palm detector on the picture or, on alternate turns in a picture wider than
        `main_width`, on one full-size tile (a far hand's palm is 3-6 px wide at the detector's
        192 px on the whole picture, 2-3 times that on a tile): each hand away from the tracked
        ones joins the front of the secondaries' queue (largest first); with `refine` the largest
        new one gets its landmarks at once (returned)."""
        self.stats["detect"] += 1
        self._looks += 1
        W, H = pic.size
        grid = tiles(pic.size, round(self.tile_frac * H)) if W > self.main_width else []
        rects = []
        if not grid or self._looks % 2:
            rects = self._models.detect(pic.small)
        else:
            x0, y0, side = grid[(self._looks // 2) % len(grid)]
            crop = np.ascontiguousarray(pic.full[y0:y0 + side, x0:x0 + side])
            for r in self._models.detect(crop):
                r.x_center, r.y_center = (x0 + r.x_center * side) / W, (y0 + r.y_center * side) / H
                r.width, r.height = r.width * side / W, r.height * side / H
                rects.append(r)
        rects.sort(key=lambda r: -r.width * r.height)
        tracks = [self._primary, *self._secondary]
        known = [tr.hand for tr in tracks if tr is not None and tr.hand is not None]
        bare = [tr.roi for tr in self._secondary if tr.hand is None]
        fresh: list[_Track] = []
        for roi in rects:
            if any(_inside(roi, h) for h in known) or any(_overlap(roi, r) for r in bare):
                continue
            fresh.append(_Track(roi, detected=True))
            bare.append(roi)
        self._secondary = (fresh + self._secondary)[:MAX_SECONDARY]
        kept = [tr for tr in fresh if any(tr is o for o in self._secondary)]
        return self._refine_new(pic, kept) if refine else []

    def _landmarks(self, pic: _Picture, roi):
        """(hand, next roi) from the landmark model on one square; (None, None) if no hand there.
        A square up to 2x the model's 224 px is cut from the full-size picture (a far hand keeps
        its detail), a larger one from the small picture (less aliasing, less to copy)."""
        self.stats["landmarks"] += 1
        side = max(roi.width * pic.size[0], roi.height * pic.size[1])
        img = pic.full if side <= 448 else pic.small
        return self._models.landmarks(img, roi, pic.size)

    def close(self) -> None:
        if self._models is not None:
            self._models.close()
            self._models = None

    def __enter__(self) -> ScheduledTracker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
