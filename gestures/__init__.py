"""Hand tracking and gestures: frame sources, MediaPipe tracker, filters, wave/push, interaction.

Importing this package loads only numpy-level code; `gestures.sources` needs cv2 and
`gestures.tracker` needs MediaPipe, each imported when used.
"""

from gestures.types import Control, Frame, GestureEvent, HandObservation

__all__ = ["Control", "Frame", "GestureEvent", "HandObservation"]
