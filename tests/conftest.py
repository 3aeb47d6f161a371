"""Fixtures shared by the test modules."""

import pytest


@pytest.fixture(scope="module")
def media():
    """The shared hand footage (../shared/media or $WATERDROP_MEDIA); skips when absent."""
    from gestures import evaluate

    m = evaluate.media_dir()
    if m is None:
        pytest.skip("shared media not found (../shared/media or $WATERDROP_MEDIA)")
    return m
