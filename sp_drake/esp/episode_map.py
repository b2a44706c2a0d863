"""The top-down figure of an episode: what the robot mapped (explored floor, obstacles, the
SP map), where it drove, the frontiers it went to, the goal it chose, where it chose to
place and where the object ended, over the true plan (rooms, walls and doors, furniture)."""

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sp_drake.files import atomic_write_bytes
from sp_drake.sim.scene.plan_figure import draw_plan


def episode_figure(run) -> bytes:
    """PNG bytes of the episode's map (see the module docstring)."""
    result, semantic_map, memory, scene = run.result, run.semantic_map, run.memory, run.scene
    aspect = 1.0 if scene is None else (scene.room.depth + 1) / (scene.room.width + 1)
    fig = Figure(figsize=(6, max(3.0, 6 * aspect)), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    if scene is not None:
        draw_plan(ax, scene, labels=scene.is_house)
    if semantic_map is not None:
        extent = semantic_map.grid.extent()
        explored = semantic_map.explored()
        base = np.ones(semantic_map.grid.shape + (3,))
        base[explored] = (0.85, 0.92, 0.85)
        base[semantic_map.occupied()] = (0.2, 0.2, 0.2)
        # Explored cells over the plan's room colours; the unknown left clear.
        rgba = np.concatenate([base, np.where(explored, 0.75, 0.0)[..., None]], axis=-1)
        ax.imshow(rgba, origin="lower", extent=extent, interpolation="nearest", zorder=1)
        sp = semantic_map.sp_map()
        if sp.max() > 0:
            ax.imshow(np.ma.masked_where(sp <= 0, sp), origin="lower", extent=extent,
                      cmap="autumn_r", alpha=0.8, interpolation="nearest", zorder=2)
    if memory is not None:
        for path in memory.plans:
            ax.plot(path[:, 0], path[:, 1], "--", lw=0.7, color="tab:purple", zorder=5)
        if memory.trace:
            trace = np.array([p[1:3] for p in memory.trace])
            ax.plot(trace[:, 0], trace[:, 1], "-", lw=1.5, color="tab:blue", label="path",
                    zorder=5)
            ax.plot(*trace[0], "o", color="tab:green", label="start", zorder=6)
        if memory.frontiers:
            xy = np.array(memory.frontiers)
            ax.plot(xy[:, 0], xy[:, 1], "^", ms=5, color="tab:cyan", zorder=6,
                    label="frontiers visited")
        if memory.goal_pose is not None and memory.goal_region is not None:
            ax.plot(*memory.goal_pose[:2], "s", ms=6, mfc="none", color="tab:red", zorder=6,
                    label="goal pose")
        if memory.place_point is not None:
            ax.plot(*memory.place_point[:2], "*", ms=14, color="red", label="placement point",
                    zorder=6)
    if result.placement:
        ax.plot(*result.placement["position"][:2], "x", ms=9, mew=2, color="black",
                label="object at rest", zorder=6)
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
