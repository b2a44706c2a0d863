"""A Drake-ready copy of the real Stretch description, built once into a per-user cache.

Drake 1.51 rejects the package's STL (and COLLADA) meshes, and the VTK renderer rejects OBJ
files without normals, so every mesh the URDF uses is converted with trimesh to an OBJ with
vertex normals. The rewritten URDF beside the meshes also makes the edits the plant needs:

* the wheels are welded (the base is carried by actuated planar joints, not by its wheels)
  and lose their collision geometry, as does the caster, and the base's collision box (its
  mesh is a box from z = 0) becomes a box primitive starting `BASE_CLEARANCE` above the
  floor: touching the floor, it would drag the base against its actuators;
* meshes heavier than `MAX_FACES` triangles are decimated (renders get faster);
* the SG3 finger joints, locked at 0 in the package, get a real range so the gripper can
  open and close (0 = fingertips touching, see `FINGER_LIMITS`).

The cache lives under ``$SP_DRAKE_CACHE`` (else ``$XDG_CACHE_HOME/sp_drake``, else
``~/.cache/sp_drake``), one folder per package version, variant and rewrite revision. A build
goes to a temporary folder that is renamed into place atomically; when two processes race,
the loser discards its copy and uses the winner's.
"""

import importlib.metadata
import logging
import os
import pathlib
import shutil
import tempfile
import time
import xml.etree.ElementTree as ET

from sp_drake.errors import ConfigError
from sp_drake.files import cache_root

log = logging.getLogger(__name__)

# The SE3 descriptions with a gripper (the task grasps and places; the others have no
# `link_grasp_center`).
VARIANTS = {
    "sg3": "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf",
    "sg3_pro": "stretch_description_SE3_eoa_wrist_dw3_tool_sg3_pro.urdf",
}
FINGER_JOINTS = ("joint_gripper_finger_left", "joint_gripper_finger_right")
# Finger angle range (rad). At 0 the fingertip pads touch; positive opens (checked against the
# geometry: the pads are 0.2 m apart at 0.6 rad; below 0 they press into each other).
FINGER_LIMITS = (-0.05, 0.6)
FINGER_EFFORT = 10.0  # N m; the package's SG3 joints declare 0
BASE_CLEARANCE = 0.01  # m, between the floor and the bottom of the base's collision box
_UNGROUNDED_LINKS = ("link_left_wheel", "link_right_wheel", "caster_link")
_WELDED_JOINTS = ("joint_left_wheel", "joint_right_wheel")
# The visual meshes total ~460k triangles (the D435 alone 231k); renders with the robot in
# view cost several times the room alone. Heavier meshes are decimated to about this many
# triangles (~97k in all; see benchmarks/render.py for what it buys). Collision uses convex
# hulls, so only the looks change, and only a little.
MAX_FACES = 3000
_REWRITE_REVISION = 4  # bump whenever the rewrite changes, so old caches are not reused


def package_urdf(variant: str = "sg3") -> pathlib.Path:
    """The unmodified URDF of `variant` inside the installed package."""
    if variant not in VARIANTS:
        raise ConfigError(
            f"unknown Stretch variant {variant!r}; expected one of {sorted(VARIANTS)}"
        )
    import stretch_urdf

    return pathlib.Path(stretch_urdf.__file__).parent / "SE3" / VARIANTS[variant]


def stretch_urdf(variant: str = "sg3") -> pathlib.Path:
    """Path of the Drake-ready URDF of `variant`, building the cache on first use."""
    source = package_urdf(variant)
    version = importlib.metadata.version("hello-robot-stretch-urdf")
    final = cache_root() / f"stretch-{version}-{variant}-r{_REWRITE_REVISION}"
    urdf = final / source.name
    if urdf.is_file():
        return urdf
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{final.name}-", dir=final.parent))
    try:
        start = time.perf_counter()
        _build(source, tmp)
        try:
            os.rename(tmp, final)
        except OSError:
            if not urdf.is_file():
                raise
            log.info("another process built %s first; using its copy", final)
        else:
            log.info("built %s in %.1f s", final, time.perf_counter() - start)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return urdf


def _build(source: pathlib.Path, out: pathlib.Path) -> None:
    """Convert the meshes `source` uses and write the rewritten URDF, all inside `out`."""
    tree = ET.parse(source)
    robot = tree.getroot()
    (out / "meshes").mkdir()
    converted: dict[str, str] = {}
    for mesh in robot.iter("mesh"):
        name = mesh.get("filename")
        if name not in converted:
            obj = f"meshes/{pathlib.Path(name).stem}.obj"
            _to_obj(source.parent / name, out / obj)
            converted[name] = obj
        mesh.set("filename", converted[name])
    for link in robot.iter("link"):
        if link.get("name") in _UNGROUNDED_LINKS:
            for collision in link.findall("collision"):
                link.remove(collision)
        elif link.get("name") == "base_link":
            _raise_base_box(link.find("collision"), out)
    for joint in robot.iter("joint"):
        name = joint.get("name")
        if name in _WELDED_JOINTS:
            joint.set("type", "fixed")
            for child in joint.findall("axis") + joint.findall("dynamics"):
                joint.remove(child)
        elif name in FINGER_JOINTS:
            limit = joint.find("limit")
            limit.set("lower", str(FINGER_LIMITS[0]))
            limit.set("upper", str(FINGER_LIMITS[1]))
            limit.set("effort", str(FINGER_EFFORT))
            limit.set("velocity", "2.0")
    tree.write(out / source.name, encoding="utf-8", xml_declaration=True)


def _raise_base_box(collision: ET.Element, out: pathlib.Path) -> None:
    """Replace the base's box-shaped collision mesh by a box primitive, bottom raised."""
    import trimesh

    geometry = collision.find("geometry")
    mesh = geometry.find("mesh")
    lower, upper = trimesh.load(out / mesh.get("filename")).bounds.copy()
    lower[2] += BASE_CLEARANCE
    geometry.remove(mesh)
    ET.SubElement(geometry, "box", size=" ".join(f"{v:.6f}" for v in upper - lower))
    origin = collision.find("origin")
    if origin is None:
        origin = ET.SubElement(collision, "origin", rpy="0 0 0")
    offset = [float(v) for v in origin.get("xyz", "0 0 0").split()]
    origin.set("xyz", " ".join(f"{o + c:.6f}" for o, c in zip(offset, (lower + upper) / 2)))


def _to_obj(src: pathlib.Path, dst: pathlib.Path) -> None:
    """One mesh file (STL or COLLADA, scenes flattened) as an OBJ with vertex normals,
    decimated to about `MAX_FACES` triangles when heavier (see `MAX_FACES`)."""
    import trimesh  # slow to import; only a build needs it

    mesh = trimesh.load(src, force="mesh")
    if len(mesh.faces) > MAX_FACES:
        mesh.merge_vertices()
        mesh = mesh.simplify_quadric_decimation(face_count=MAX_FACES)
    text = trimesh.exchange.obj.export_obj(
        mesh, include_normals=True, include_color=False, include_texture=False
    )
    dst.write_text(text)
