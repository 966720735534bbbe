"""Where an arena point lies in a frame, as docs/pettingzoo.md gives it."""

from __future__ import annotations

import numpy as np

from conevo.task.animation import ARENA_PIXELS, FRAME_HEIGHT, MARGIN


def pixel(x: float, y: float) -> tuple[int, int]:
    """Row and column of the pixel that holds arena point (x, y)."""
    return int(FRAME_HEIGHT - MARGIN - ARENA_PIXELS * y), int(MARGIN + ARENA_PIXELS * x)


def window(img: np.ndarray, x: float, y: float, r: int = 1) -> np.ndarray:
    """The pixels within ``r`` of arena point (x, y), one RGB row each (as int)."""
    i, j = pixel(x, y)
    return img[i - r:i + r + 1, j - r:j + r + 1].reshape(-1, 3).astype(int)
