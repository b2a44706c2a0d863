"""One eSP episode, simulated start to finish: build the diagram, advance it, let go of the
object when the policy says so, let it settle, judge it.

The simulator is advanced in short chunks because letting go switches the grasp weld off,
a change to the plant's context that no system may make from inside the diagram. Anything
that goes wrong inside an episode becomes a named failure of that episode (the policy's
own modes, or ``error`` with the exception for a fault of the software), never an
exception out of `run_episode`.
"""

import logging
import time
import traceback
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator

from sp_drake.errors import SPError
from sp_drake.esp.config import EspConfig
from sp_drake.esp.diagram import EspDiagram, build_esp_diagram
from sp_drake.esp.episodes import Episode, episode_scene
from sp_drake.esp.judge import (REST_SPEED, classify, is_success, measure_placement,
                                region_kinds)
from sp_drake.esp.meshcat_view import follow_robot, frame_house
from sp_drake.esp.path_metrics import (inside_rooms, receptacle_labels, shortest_placement_path,
                                       spl)
from sp_drake.esp.policy import PolicyMemory
from sp_drake.perception.surface_oracle import placeable_kinds
from sp_drake.sim.scene.scene_spec import scene_rooms

logger = logging.getLogger(__name__)

CHUNK = 0.1  # s of simulated time between checks of the policy's status
MAX_SETTLE = 3.0  # s the object may take to come to rest after the policy is done
FOLLOW_EVERY = 10  # chunks between the keys of a Meshcat replay's view
MIN_SIGHT = 0.01  # share of the image a valid receptacle must cover to count as seen


@dataclass
class EpisodeResult:
    """What an episode's JSON holds (SI units; times in seconds)."""

    episode_id: str
    scene_id: int
    room_type: str
    category: str
    method: str
    success: bool = False
    failure: str = ""  # "", navigation, place, wrong_sp, timeout, perception, error
    reason: str = ""
    steps: int = 0  # SP frames processed
    path_length: float = 0.0
    sim_time: float = 0.0
    wall_time: float = 0.0
    coverage_m2: float = 0.0  # explored area inside the room(s)
    room_area_m2: float = 0.0
    house_rooms: int = 0  # 0: a one-room scene
    far_start: bool = False  # started in a room without a valid receptacle
    shortest_path: float = 0.0  # m from the start to the nearest valid placement pose
    spl: float = 0.0  # success weighted by path length
    first_sight_step: int = -1  # first SP frame showing a valid receptacle (-1: never)
    first_sight_time: float = -1.0  # s of simulated time at that frame
    coverage_curve: list = field(default_factory=list)  # [step, explored m^2] per frame
    place_point: list[float] | None = None
    # The SP regions the robot could go to, in the order it tried them: their statistics,
    # the receptacle kinds under them and whether one is valid (from the simulator), and
    # which one it went to.
    goal_candidates: list = field(default_factory=list)
    placement: dict | None = None
    events: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)  # wall seconds per component


@dataclass
class EpisodeRun:
    """The result plus what the top-down map figure needs."""

    result: EpisodeResult
    memory: PolicyMemory | None = None
    semantic_map: object = None
    scene: object = None


def run_episode(episode: Episode, method, *, method_name: str = "",
                config: EspConfig | None = None, meshcat=None) -> EpisodeRun:
    config = config or EspConfig()
    result = EpisodeResult(episode_id=episode.episode_id, scene_id=episode.scene_id,
                           room_type=episode.room_type, category=episode.category,
                           method=method_name or getattr(method, "name", "?"),
                           house_rooms=episode.house_rooms, far_start=episode.far_start)
    start = time.perf_counter()
    run = EpisodeRun(result=result)
    try:
        _simulate(episode, method, config, meshcat, run)
    except (SPError, RuntimeError, ValueError, FloatingPointError) as e:
        logger.warning("episode %s failed with an error: %s", episode.episode_id, e)
        logger.debug("%s", traceback.format_exc())
        result.success, result.failure = False, "error"
        result.reason = f"{type(e).__name__}: {e}"
    result.wall_time = time.perf_counter() - start
    result.timings["total"] = result.wall_time
    return run


def _simulate(episode: Episode, method, config: EspConfig, meshcat, run: EpisodeRun) -> None:
    result = run.result
    scene, carried = episode_scene(episode)
    run.scene = scene
    result.room_area_m2 = sum(r.width * r.depth for r in scene_rooms(scene))
    result.shortest_path = shortest_placement_path(
        scene, episode.category, episode.start[:2], robot_radius=config.planner.robot_radius,
        margin=config.navigation_margin)
    t0 = time.perf_counter()
    esp = build_esp_diagram(scene, category=episode.category, carried=carried,
                            start=episode.start, method=method, config=config, meshcat=meshcat)
    result.timings["build"] = time.perf_counter() - t0
    simulator = Simulator(esp.diagram)
    context = simulator.get_mutable_context()
    esp.initialize(context)
    if meshcat is not None:
        frame_house(meshcat, scene)
        meshcat.StartRecording(set_visualizations_while_recording=False)
    simulator.Initialize()
    frames = _FrameLog(receptacle_labels(scene, episode.category), config.camera)
    released = False
    in_room = None
    t = 0.0
    memory = _status(esp, context)
    while not memory.done and t < config.max_sim_time - 1e-9:
        t = min(t + CHUNK, config.max_sim_time)
        simulator.AdvanceTo(t)
        if frames.add(esp.diagram.GetOutputPort("sp_frame").Eval(context)):
            now = esp.diagram.GetOutputPort("map").Eval(context)
            if in_room is None:
                in_room = _in_room_cells(scene, now.grid)
            frames.coverage.append([frames.last, round(float((now.explored_cells & in_room).sum())
                                                       * now.grid.resolution ** 2, 3)])
        memory = _status(esp, context)
        if meshcat is not None and memory.trace and round(t / CHUNK) % FOLLOW_EVERY == 0:
            follow_robot(meshcat, scene, memory.trace[-1][1:3], t)
        if memory.release and not released:
            plant = esp.station.plant
            esp.station.carried.release(plant, plant.GetMyMutableContextFromRoot(context))
            released = True
    timed_out = not memory.done
    if released:
        _settle(simulator, esp, context)
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    placement = measure_placement(esp.station, context, released=released)
    semantic_map = esp.diagram.GetOutputPort("map").Eval(context)
    success = is_success(episode.category, scene, placement)
    goal_xy = (semantic_map.grid.centres(np.argwhere(memory.goal_region))
               if memory.goal_region is not None else None)
    result.success = success
    result.failure = classify(episode.category, scene, success=success,
                              policy_failure=memory.failure, timed_out=timed_out,
                              place_point=memory.place_point, goal_points_xy=goal_xy,
                              receptacle_seen=frames.receptacle_seen)
    result.reason = "" if success else (memory.reason or
                                        ("time budget spent" if timed_out else
                                         f"object came to rest on {placement.supports}"))
    result.steps = memory.frames_seen
    result.path_length = _path_length(memory.trace)
    result.sim_time = float(context.get_time())
    result.coverage_m2 = (float((semantic_map.explored() & _in_room_cells(scene, semantic_map.grid)
                                 ).sum()) * semantic_map.grid.resolution ** 2)
    result.coverage_curve = frames.coverage
    result.first_sight_step, result.first_sight_time = frames.first_sight
    result.spl = spl(success, result.shortest_path, result.path_length)
    result.place_point = None if memory.place_point is None else [
        round(float(v), 4) for v in memory.place_point]
    result.goal_candidates = _goal_candidates(episode.category, scene, memory, semantic_map.grid)
    result.placement = asdict(placement)
    result.events = [list(e) for e in memory.events]
    result.timings.update(render=frames.render_s, sp=frames.predict_s,
                          mapping=semantic_map.integrate_s, planning=memory.planning_s,
                          control=memory.control_s)
    run.memory, run.semantic_map = memory, semantic_map


def _goal_candidates(category: str, scene, memory: PolicyMemory, grid) -> list[dict]:
    valid_kinds = set(placeable_kinds(category))
    out = []
    for k, (region, stats) in enumerate(zip(memory.candidates, memory.candidate_stats)):
        kinds = region_kinds(scene, grid.centres(np.argwhere(region)))
        out.append({**stats, "kinds": sorted(kinds), "valid": bool(kinds & valid_kinds),
                    "chosen": memory.goal_region is not None
                    and bool(np.array_equal(memory.goal_region, region)),
                    "attempt": memory.tried_goals.index(k) if k in memory.tried_goals
                    else None})
    return out


def _status(esp: EspDiagram, context) -> PolicyMemory:
    return esp.diagram.GetOutputPort("status").Eval(context)


def _settle(simulator, esp: EspDiagram, context) -> None:
    """Advance until the released object is at rest (or MAX_SETTLE has passed)."""
    plant, body = esp.station.plant, esp.station.carried.body
    end = context.get_time() + MAX_SETTLE
    while context.get_time() < end - 1e-9:
        simulator.AdvanceTo(min(context.get_time() + CHUNK, end))
        V = plant.EvalBodySpatialVelocityInWorld(plant.GetMyContextFromRoot(context), body)
        if np.linalg.norm(V.translational()) < REST_SPEED / 2:
            return


def _path_length(trace) -> float:
    xy = np.array([p[1:3] for p in trace]) if trace else np.zeros((0, 2))
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum()) if len(xy) > 1 else 0.0


def _in_room_cells(scene, grid) -> np.ndarray:
    return inside_rooms(scene, grid.centres(np.indices(grid.shape).transpose(1, 2, 0)))


class _FrameLog:
    """Per SP frame seen (each counted once): its timings summed, the first that shows a
    valid receptacle (at least MIN_SIGHT of the image, by the simulator's labels), and the
    explored area the runner appends."""

    def __init__(self, receptacle_labels: np.ndarray, camera):
        self.last, self.render_s, self.predict_s = -1, 0.0, 0.0
        self.labels = receptacle_labels
        self.min_pixels = MIN_SIGHT * camera.width * camera.height
        self.first_sight = (-1, -1.0)
        self.coverage: list = []

    @property
    def receptacle_seen(self) -> bool:
        """Whether a valid receptacle was in view (trivially so when there is none to see)."""
        return self.first_sight[0] >= 0 or not len(self.labels)

    def add(self, frame) -> bool:
        """Log `frame`; True when it is new."""
        if frame.index <= self.last:
            return False
        self.last = frame.index
        self.render_s += frame.render_s
        self.predict_s += frame.predict_s
        if (self.first_sight[0] < 0 and frame.labels is not None and len(self.labels)
                and np.isin(frame.labels, self.labels).sum() >= self.min_pixels):
            self.first_sight = (frame.index, round(float(frame.time), 2))
        return True
