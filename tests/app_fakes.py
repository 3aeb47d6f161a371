"""Stand-ins shared by the app tests."""


class Clock:
    """A manual clock: `sleep` advances it, nothing waits."""

    def __init__(self, start: float = 0.0) -> None:
        self.t = start

    def __call__(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        self.t += max(s, 0.0)
