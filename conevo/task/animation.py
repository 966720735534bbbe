"""Pictures of a team at work: record one arena of a world, render it as a GIF.

The recorder copies the state of arena 0 after every step; :func:`render_gif` draws the zone,
free blocks coloured by type, carried blocks outlined, robots (coloured by whatever label the
caller gives, e.g. their specialisation), and the structure's progress.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from conevo.storage import atomic_write

TYPE_COLORS = {0: "#e4572e", 1: "#2e86ab", 2: "#f3a712"}  # A, B, C
ROBOT_COLORS = {"A": "#e4572e", "B": "#2e86ab", "C": "#f3a712", "none": "#555555"}


@dataclass
class Recorder:
    """State of arena 0 of a :class:`~conevo.task.reference.World`, step by step."""

    robots: list[np.ndarray] = field(default_factory=list)
    blocks: list[np.ndarray] = field(default_factory=list)
    holding: list[np.ndarray] = field(default_factory=list)
    connected: list[np.ndarray] = field(default_factory=list)
    built: list[int] = field(default_factory=list)

    def record(self, world) -> None:
        n = int(world.present[0].sum())
        self.robots.append(world.rpos[0, :n].copy())
        self.blocks.append(world.bpos[0].copy())
        self.holding.append(world.holding[0, :n].copy())
        self.connected.append(world.connected[0].copy())
        self.built.append(int(world.hi[0] - world.lo[0]))
        self.params = world.p
        self.env = world.env
        self.btype = world.btype

    def __len__(self) -> int:
        return len(self.robots)


def check_gif_path(path: str | Path) -> Path:
    """``path`` if an animation can be written there (a ``.gif`` name that is not a folder),
    else a ``ValueError`` naming it; called before a simulation, not after."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"--gif {path} is a folder: name a .gif file")
    if path.suffix.lower() != ".gif":
        raise ValueError(f"--gif {path}: the animation's name must end in .gif")
    return path


def render_gif(rec: Recorder, path: str | Path, robot_labels: list[str] | None = None,
               frames: int = 200, fps: int = 20, title: str = "") -> Path:
    """Write the recording as an animated GIF of at most ``frames`` frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle
    from PIL import Image

    if len(rec) == 0:
        raise ValueError("nothing was recorded")
    path = check_gif_path(path)
    p = rec.params
    n_robots = rec.robots[0].shape[0]
    labels = robot_labels or ["none"] * n_robots
    steps = np.unique(np.linspace(0, len(rec) - 1, min(frames, len(rec))).astype(int))
    fig, ax = plt.subplots(figsize=(4.2, 4.6), dpi=80)
    images = []
    for s in steps:
        ax.clear()
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.add_patch(Circle(p.zone_center, p.zone_radius, color="#c8e6c9", zorder=0))
        held = set(rec.holding[s][rec.holding[s] >= 0].tolist())
        for j, (x, y) in enumerate(rec.blocks[s]):
            if rec.connected[s][j]:
                continue
            h = p.block_size
            ax.add_patch(Rectangle((x - h / 2, y - h / 2), h, h, zorder=2,
                                   color=TYPE_COLORS[int(rec.btype[j])],
                                   ec="black" if j in held else "none", lw=0.8))
        for i, (x, y) in enumerate(rec.robots[s]):
            ax.add_patch(Circle((x, y), p.robot_radius, zorder=3, alpha=0.85,
                                color=ROBOT_COLORS.get(labels[i], "#555555")))
        schema = rec.env.schema
        ax.set_title(f"{title}  t={s}  built {rec.built[s]}/{len(schema)}: "
                     f"{schema[:rec.built[s]]}", fontsize=8)
        fig.canvas.draw()
        images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]))
    plt.close(fig)
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=1000 // fps, loop=0, optimize=True)
    return atomic_write(path, buf.getvalue())
