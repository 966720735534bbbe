"""Pictures of a team at work: one drawing of an arena, shared by the replay GIFs and the
PettingZoo frames.

:class:`ArenaState` is arena 0 of a world at one moment; :class:`ArenaPainter` draws a state as
an RGB frame; :class:`Recorder` keeps the states of a lifetime and :func:`render_gif` writes
them as an animated GIF. Every frame, GIF or PettingZoo, is drawn by :meth:`ArenaPainter.frame`.

What a frame shows (``FRAME_HEIGHT`` x ``FRAME_WIDTH`` pixels, white background):

* the arena, the ``ARENA_PIXELS`` square whose lower-left corner is ``MARGIN`` pixels from the
  frame's left and bottom edges (arena point (x, y) is pixel column ``MARGIN + ARENA_PIXELS*x``,
  row ``FRAME_HEIGHT - MARGIN - ARENA_PIXELS*y``), with a thin black border;
* the construction zone, a light green disc (``ZONE_COLOR``);
* every block not yet connected, a square of its true size in its type's colour
  (``TYPE_COLORS``: A red, B blue, C yellow); connected blocks have left the arena, except
  with the ``structure_visible`` reading, where they stay where they joined, drawn in their
  colour with a dark grey border;
* a *held* block (one robot holds it) has a black outline; a *co-held* block (two or more
  robots hold it at once, the cooperation some joins need) also has a black ring around the
  block and its whole crew, of radius grip reach + robot radius (0.028 at Table III sizes);
* every robot, a disc at ``ROBOT_ALPHA`` opacity (blocks under it stay visible) in the colour
  of its label (``ROBOT_COLORS``: a specialist in its block type's colour, grey otherwise);
* the title: the caller's text, the iteration t and the structure built so far.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from conevo.storage import atomic_write
from conevo.task.environments import Environment
from conevo.task.params import TaskParams
from conevo.validation import InputError

STRUCTURE_EDGE = "#444444"  # the border of a joined block (structure_visible)
TYPE_COLORS = {0: "#e4572e", 1: "#2e86ab", 2: "#f3a712"}  # A, B, C
ROBOT_COLORS = {"A": "#e4572e", "B": "#2e86ab", "C": "#f3a712", "none": "#555555"}
ZONE_COLOR = "#c8e6c9"
ROBOT_ALPHA = 0.85
FRAME_WIDTH, FRAME_HEIGHT = 336, 368
ARENA_PIXELS = 324
MARGIN = 6
_DPI = 80


@dataclass(frozen=True)
class ArenaState:
    """One arena at one moment: what a frame shows."""

    robots: np.ndarray     # [n, 2] positions of the robots present
    blocks: np.ndarray     # [NB, 2] block positions
    holding: np.ndarray    # [n] block each robot holds, -1 for none
    connected: np.ndarray  # [NB] blocks already in the structure
    lo: int                # the structure built so far is schema[lo:hi]
    hi: int
    t: int                 # iterations done

    @classmethod
    def of(cls, world, arena: int = 0) -> ArenaState:
        """A copy of arena ``arena`` of a :class:`~conevo.task.reference.World`."""
        n = int(world.present[arena].sum())
        return cls(world.rpos[arena, :n].copy(), world.bpos[arena].copy(),
                   world.holding[arena, :n].copy(), world.connected[arena].copy(),
                   int(world.lo[arena]), int(world.hi[arena]), int(world.t))

    def holders(self) -> np.ndarray:
        """Number of robots holding each block ``[NB]``."""
        return np.bincount(self.holding[self.holding >= 0], minlength=len(self.blocks))


class ArenaPainter:
    """Draws arena states of one task and environment as RGB frames, reusing one figure.

    ``robot_labels`` colour the robots (see ``ROBOT_COLORS``); without them every robot is grey.
    Matplotlib is imported here, not with the module, and draws off screen (Agg).
    """

    def __init__(self, params: TaskParams, env: Environment,
                 robot_labels: list[str] | None = None) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.params = params
        self.env = env
        self.robot_labels = robot_labels
        self.block_types = env.block_types()
        self.fig = Figure(figsize=(FRAME_WIDTH / _DPI, FRAME_HEIGHT / _DPI), dpi=_DPI)
        FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((MARGIN / FRAME_WIDTH, MARGIN / FRAME_HEIGHT,
                                     ARENA_PIXELS / FRAME_WIDTH, ARENA_PIXELS / FRAME_HEIGHT))
        self.ax.set_xlim(0, 1)
        self.ax.set_ylim(0, 1)
        self.ax.set_xticks([])
        self.ax.set_yticks([])

    def frame(self, state: ArenaState, title: str = "") -> np.ndarray:
        """The picture of ``state``: ``uint8 [FRAME_HEIGHT, FRAME_WIDTH, 3]``."""
        from matplotlib.patches import Circle, Rectangle

        p = self.params
        ax = self.ax
        for patch in list(ax.patches):
            patch.remove()
        ax.add_patch(Circle(p.zone_center, p.zone_radius, color=ZONE_COLOR, zorder=0))
        crew = state.holders()
        h = p.block_size
        for j, (x, y) in enumerate(state.blocks):
            if state.connected[j]:
                if p.structure_visible:
                    ax.add_patch(Rectangle((x - h / 2, y - h / 2), h, h, zorder=1,
                                           color=TYPE_COLORS[int(self.block_types[j])],
                                           ec=STRUCTURE_EDGE, lw=1.0))
                continue
            ax.add_patch(Rectangle((x - h / 2, y - h / 2), h, h, zorder=2,
                                   color=TYPE_COLORS[int(self.block_types[j])],
                                   ec="black" if crew[j] else "none", lw=0.8))
            if crew[j] >= 2:
                ax.add_patch(Circle((x, y), p.grip_reach + p.robot_radius, fill=False,
                                    ec="black", lw=1.2, zorder=4))
        labels = self.robot_labels or ["none"] * len(state.robots)
        for i, (x, y) in enumerate(state.robots):
            ax.add_patch(Circle((x, y), p.robot_radius, zorder=3, alpha=ROBOT_ALPHA,
                                color=ROBOT_COLORS.get(labels[i], ROBOT_COLORS["none"])))
        schema = self.env.schema
        ax.set_title(f"{title}  t={state.t}  built {state.hi - state.lo}/{len(schema)}: "
                     f"{schema[state.lo:state.hi]}", fontsize=8)
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()


@dataclass
class Recorder:
    """States of arena 0 of a :class:`~conevo.task.reference.World`, step by step."""

    states: list[ArenaState] = field(default_factory=list)

    def record(self, world) -> None:
        self.states.append(ArenaState.of(world))
        self.params = world.p
        self.env = world.env

    def __len__(self) -> int:
        return len(self.states)


def check_gif_path(path: str | Path) -> Path:
    """``path`` if an animation can be written there (a ``.gif`` name that is not a folder),
    else a ``ValueError`` naming it; called before a simulation, not after."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"--gif {path} is a folder: name a .gif file")
    if path.suffix.lower() != ".gif":
        raise InputError(f"--gif {path}: the animation's name must end in .gif")
    return path


def render_gif(rec: Recorder, path: str | Path, robot_labels: list[str] | None = None,
               frames: int = 200, fps: int = 20, title: str = "") -> Path:
    """Write the recording as an animated GIF of at most ``frames`` frames."""
    from PIL import Image

    if len(rec) == 0:
        raise InputError("nothing was recorded")
    path = check_gif_path(path)
    painter = ArenaPainter(rec.params, rec.env, robot_labels)
    steps = np.unique(np.linspace(0, len(rec) - 1, min(frames, len(rec))).astype(int))
    images = [Image.fromarray(painter.frame(rec.states[s], title)) for s in steps]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=1000 // fps, loop=0, optimize=True)
    return atomic_write(path, buf.getvalue())
