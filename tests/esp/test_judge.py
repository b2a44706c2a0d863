"""Success and failure-mode judging against a sampled scene's real geometry."""

import math

import pytest

from sp_drake.esp.judge import Placement, classify, is_success, surface_at
from sp_drake.sim.scene.spec_models import receptacle_model
from sp_drake.sim.scene.sampler import sample_scene


@pytest.fixture(scope="module")
def living_room():
    return sample_scene(3, "living_room")


def _surface_point(f):
    model = receptacle_model(f)
    cx, cy, h = model.surfaces[0].center
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    return [f.xy[0] + c * cx - s * cy, f.xy[1] + s * cx + c * cy, h]


def _by_kind(scene, kind):
    return next(f for f in scene.furniture if f.kind == kind)


def test_surface_at_names_the_receptacle_floor_or_nothing(living_room):
    for f in living_room.furniture:
        assert surface_at(living_room, _surface_point(f)) == f.kind
    couch = _by_kind(living_room, "couch")
    point = _surface_point(couch)
    assert surface_at(living_room, [point[0], point[1], point[2] + 0.4]) is None
    assert surface_at(living_room, [0.05, 0.05, 0.0]) == "floor"


def test_success_needs_release_rest_and_a_valid_support(living_room):
    couch = _by_kind(living_room, "couch").name
    ok = Placement(position=[0, 0, 0.5], tilt_deg=3.0, speed=0.0, supports=[couch],
                   released=True)
    assert is_success("cushion", living_room, ok)
    assert not is_success("toaster", living_room, ok)  # a couch is no place for a toaster
    assert not is_success("cushion", living_room, Placement(**{**ok.__dict__, "released": False}))
    assert not is_success("cushion", living_room, Placement(**{**ok.__dict__, "speed": 0.2}))
    on_floor_too = Placement(**{**ok.__dict__, "supports": [couch, "floor"]})
    assert not is_success("cushion", living_room, on_floor_too)


def test_trash_can_must_stand_upright_on_the_floor(living_room):
    upright = Placement(position=[1, 1, 0], tilt_deg=2.0, speed=0.0, supports=["floor"],
                        released=True)
    assert is_success("trash can", living_room, upright)
    assert not is_success("trash can", living_room,
                          Placement(**{**upright.__dict__, "tilt_deg": 80.0}))


def test_failure_modes_in_order(living_room):
    couch = _by_kind(living_room, "couch")
    on_couch = _surface_point(couch)
    kwargs = dict(success=False, policy_failure="", timed_out=False)
    assert classify("cushion", living_room, **{**kwargs, "success": True}) == ""
    assert classify("cushion", living_room, **{**kwargs, "policy_failure": "wrong_sp"}) == "wrong_sp"
    # Nothing to go to because no valid receptacle ever came into view: exploring failed.
    assert classify("cushion", living_room, **{**kwargs, "policy_failure": "wrong_sp"},
                    receptacle_seen=False) == "navigation"
    # Placing a toaster on the couch is a wrong SP whatever happened next.
    assert classify("toaster", living_room, **{**kwargs, "policy_failure": "place"},
                    place_point=on_couch) == "wrong_sp"
    assert classify("cushion", living_room, **{**kwargs, "policy_failure": "place"},
                    place_point=on_couch) == "place"
    assert classify("cushion", living_room, **{**kwargs, "timed_out": True},
                    place_point=on_couch) == "timeout"
    assert classify("cushion", living_room, **kwargs, place_point=on_couch) == "place"
    goal = [on_couch[:2]]
    assert classify("cushion", living_room, **{**kwargs, "policy_failure": "navigation"},
                    goal_points_xy=goal) == "navigation"
    assert classify("toaster", living_room, **{**kwargs, "policy_failure": "navigation"},
                    goal_points_xy=goal) == "wrong_sp"
