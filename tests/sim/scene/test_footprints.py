import math

from sp_drake.sim.scene.footprints import Rect, extent_after_yaw, inside, overlaps, to_world


def test_overlap_and_margin():
    a = Rect(0, 0, 0, 1, 1)
    assert not overlaps(a, Rect(1.05, 0, 0, 1, 1))
    assert overlaps(a, Rect(1.05, 0, 0, 1, 1), margin=0.1)
    assert overlaps(a, Rect(0.7, 0.0, math.pi / 4, 0.4, 0.4))
    assert not overlaps(a, Rect(0.9, 0.0, math.pi / 4, 0.4, 0.4))
    assert not overlaps(a, Rect(0.9, 0.9, math.pi / 4, 0.2, 0.2))


def test_inside_and_transforms():
    assert inside(Rect(1, 1, 0, 1, 1), 0, 0, 2, 2)
    assert not inside(Rect(1, 1, math.pi / 4, 1.5, 1.5), 0, 0, 2, 2)
    x, y = to_world(1.0, 2.0, math.pi / 2, (1.0, 0.0))
    assert math.isclose(x, 1.0, abs_tol=1e-12) and math.isclose(y, 3.0)
    ex, ey = extent_after_yaw(2.0, 1.0, math.pi / 2)
    assert math.isclose(ex, 1.0) and math.isclose(ey, 2.0)
