"""The top-down figure of an episode: what the robot mapped (explored floor, obstacles, the
SP map), where it drove, where it chose to place and where the object ended, over the
outline of the real furniture."""

import io
import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from sp_drake.files import atomic_write_bytes


def _furniture_outline(f) -> np.ndarray:
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    w, d = f.size[0] / 2, f.size[1] / 2
    corners = np.array([[-w, -d], [w, -d], [w, d], [-w, d]])
    return corners @ np.array([[c, s], [-s, c]]) + f.xy


def episode_figure(run) -> bytes:
    """PNG bytes of the episode's map (see the module docstring)."""
    result, semantic_map, memory, scene = run.result, run.semantic_map, run.memory, run.scene
    fig = Figure(figsize=(6, 6), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    if semantic_map is not None:
        extent = semantic_map.grid.extent()
        base = np.ones(semantic_map.grid.shape + (3,))
        base[semantic_map.explored()] = (0.85, 0.92, 0.85)
        base[semantic_map.occupied()] = (0.2, 0.2, 0.2)
        ax.imshow(base, origin="lower", extent=extent, interpolation="nearest")
        sp = semantic_map.sp_map()
        if sp.max() > 0:
            ax.imshow(np.ma.masked_where(sp <= 0, sp), origin="lower", extent=extent,
                      cmap="autumn_r", alpha=0.8, interpolation="nearest")
    if scene is not None:
        for f in scene.furniture:
            ax.add_patch(Polygon(_furniture_outline(f), fill=False, lw=0.8, ec="tab:brown"))
            ax.text(*f.xy, f.kind, fontsize=6, ha="center", va="center", color="tab:brown")
        ax.set_xlim(-0.3, scene.room.width + 0.3)
        ax.set_ylim(-0.3, scene.room.depth + 0.3)
    if memory is not None:
        for path in memory.plans:
            ax.plot(path[:, 0], path[:, 1], "--", lw=0.7, color="tab:purple")
        if memory.trace:
            trace = np.array([p[1:3] for p in memory.trace])
            ax.plot(trace[:, 0], trace[:, 1], "-", lw=1.5, color="tab:blue", label="path")
            ax.plot(*trace[0], "o", color="tab:green", label="start")
        if memory.place_point is not None:
            ax.plot(*memory.place_point[:2], "*", ms=14, color="red", label="placement point")
    if result.placement:
        ax.plot(*result.placement["position"][:2], "x", ms=9, mew=2, color="black",
                label="object at rest")
    outcome = "success" if result.success else f"{result.failure}: {result.reason}"[:70]
    ax.set_title(f"{result.episode_id} | {result.category} | {result.method}\n{outcome}",
                 fontsize=8)
    ax.set_aspect("equal")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6, loc="upper right")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    return buffer.getvalue()


def write_episode_figure(run, path):
    return atomic_write_bytes(path, episode_figure(run))
