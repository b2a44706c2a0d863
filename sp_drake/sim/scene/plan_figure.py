"""The top-down plan of a scene or house: rooms by type, walls with their doors, the
furniture's outlines and the objects, drawn onto a matplotlib axis (the episode map draws
its layers over the same plan) or written as a PNG."""

import io
import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

from sp_drake.files import atomic_write_bytes
from sp_drake.sim.scene.scene_spec import SceneSpec, scene_rooms

ROOM_COLORS = {"living_room": "#f3e3c3", "bedroom": "#d9e4f5", "kitchen": "#e0f0d8",
               "office": "#eadcf0", "hall": "#eeeeee"}


def furniture_outline(f) -> np.ndarray:
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    w, d = f.size[0] / 2, f.size[1] / 2
    corners = np.array([[-w, -d], [w, -d], [w, d], [-w, d]])
    return corners @ np.array([[c, s], [-s, c]]) + f.xy


def _wall_pieces(scene: SceneSpec):
    """(start, end) of every solid stretch of wall, world (x, y)."""
    if not scene.is_house:
        w, d = scene.room.width, scene.room.depth
        corners = [(0, 0), (w, 0), (w, d), (0, d), (0, 0)]
        return list(zip(corners[:-1], corners[1:]))
    pieces = []
    for wall in scene.walls:
        start = np.asarray(wall.start, float)
        direction = (np.asarray(wall.end, float) - start) / wall.length
        cursor = 0.0
        for a, b in sorted(wall.doors) + [(wall.length, wall.length)]:
            if a > cursor:
                pieces.append((start + direction * cursor, start + direction * a))
            cursor = b
    return pieces


def draw_plan(ax, scene: SceneSpec, *, rooms: bool = True, labels: bool = True) -> None:
    """Rooms (filled, named), walls, furniture outlines and objects on `ax`, metres."""
    if rooms:
        for r in scene_rooms(scene):
            x0, y0, x1, y1 = r.bounds
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, lw=0, zorder=0,
                                   fc=ROOM_COLORS.get(r.room_type, "#ffffff")))
            if labels:
                ax.text(x0 + 0.1, y1 - 0.1, r.name, fontsize=7, ha="left", va="top",
                        color="0.3", zorder=5)
    lw = 3.0 if scene.is_house else 2.0
    for a, b in _wall_pieces(scene):
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="0.15", lw=lw, solid_capstyle="butt",
                zorder=4)
    for f in scene.furniture:
        ax.add_patch(Polygon(furniture_outline(f), fill=False, lw=0.8, ec="tab:brown",
                             zorder=3))
        if labels:
            ax.text(*f.xy, f.kind, fontsize=5, ha="center", va="center", color="tab:brown",
                    zorder=5)
    if scene.objects:
        xy = np.array([o.xyz[:2] for o in scene.objects])
        ax.plot(xy[:, 0], xy[:, 1], ".", ms=3, color="tab:gray", zorder=4)
    t = scene.room.wall_thickness
    ax.set_xlim(-t - 0.3, scene.room.width + t + 0.3)
    ax.set_ylim(-t - 0.3, scene.room.depth + t + 0.3)
    ax.set_aspect("equal")


def plan_figure(scene: SceneSpec, *, title: str = "") -> bytes:
    """PNG bytes of the scene's plan."""
    aspect = (scene.room.depth + 1) / (scene.room.width + 1)
    fig = Figure(figsize=(7, max(2.5, 7 * aspect)), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    draw_plan(ax, scene)
    ax.set_title(title or f"{len(scene_rooms(scene))} room(s), seed {scene.seed}", fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    return buffer.getvalue()


def write_plan_figure(scene: SceneSpec, path, *, title: str = ""):
    return atomic_write_bytes(path, plan_figure(scene, title=title))
