"""The one arena drawing: held and co-held blocks are marked as docs/pettingzoo.md says."""

import numpy as np
import pytest

from conevo.task.animation import FRAME_HEIGHT, ArenaPainter, ArenaState, Recorder, render_gif
from tests.task.frames import pixel, window
from tests.task.scenes import GRIP, STAY, act, world

A_RED = (0xE4, 0x57, 0x2E)
B_BLUE = (0x2E, 0x86, 0xAB)


def ring_darkness(img, x, y, radius=0.028):
    """Darkest channel near each of 24 points on a circle around (x, y)."""
    return np.array([window(img, x + radius * np.cos(a), y + radius * np.sin(a)).min()
                     for a in np.linspace(0, 2 * np.pi, 24, endpoint=False)])


@pytest.fixture
def scene():
    """Robot 0 holds block A0 alone, robots 1 and 2 co-hold block B5, block A2 lies free."""
    w = world([[0.2, 0.2], [0.7, 0.3], [0.7, 0.331], [0.8, 0.8]],
              [[0.2, 0.2155], [0.1, 0.9], [0.3, 0.7], [0.4, 0.9], [0.9, 0.1], [0.7, 0.3155]])
    act(w, GRIP, GRIP, GRIP, STAY)
    assert w.holding[0].tolist() == [0, 5, 5, -1]
    return w


def test_holders_counts_robots_per_block(scene):
    assert ArenaState.of(scene).holders().tolist() == [1, 0, 0, 0, 0, 2, 0, 0, 0, 0]


def test_free_held_and_coheld_blocks_look_different(scene):
    img = ArenaPainter(scene.p, scene.env).frame(ArenaState.of(scene))
    free, held, coheld = scene.bpos[0, 2], scene.bpos[0, 0], scene.bpos[0, 5]
    for (x, y), colour in ((free, A_RED), (held, A_RED), (coheld, B_BLUE)):
        assert tuple(img[pixel(x, y)]) == colour                 # filled in its type's colour
    def outlined(x, y):
        return bool((window(img, x, y, 2).sum(axis=1) < 120).any())
    assert outlined(*held) and outlined(*coheld) and not outlined(*free)
    assert (ring_darkness(img, *coheld) < 50).all()              # the ring round the crew
    assert not (ring_darkness(img, *held) < 50).any()
    assert not (ring_darkness(img, *free) < 50).any()


def test_a_connected_block_is_not_drawn(scene):
    state = ArenaState.of(scene)
    gone = ArenaState(state.robots, state.blocks, state.holding,
                      np.eye(1, 10, 2, dtype=bool)[0], 0, 1, state.t)
    img = ArenaPainter(scene.p, scene.env).frame(gone)
    assert (window(img, *scene.bpos[0, 2]) == 255).all()


def test_gif_frames_come_from_the_painter(scene, tmp_path):
    from PIL import Image

    rec = Recorder()
    rec.record(scene)
    act(scene, STAY, STAY, STAY, STAY)
    rec.record(scene)
    path = render_gif(rec, tmp_path / "two.gif", fps=10)
    with Image.open(path) as gif:
        assert gif.n_frames == 2 and gif.size == (336, 368)
        gif.seek(1)
        second = np.asarray(gif.convert("RGB"))
    assert second.shape == (FRAME_HEIGHT, 336, 3)
    assert tuple(second[pixel(*scene.bpos[0, 5])]) == B_BLUE
