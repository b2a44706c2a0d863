import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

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


def _separating_axis_only(a: Rect, b: Rect, margin: float) -> bool:
    """The plain separating-axis test on the grown rectangles: what `overlaps` answers."""
    a, b = a.grown(margin / 2), b.grown(margin / 2)
    for axis in np.vstack([a.axes(), b.axes()]):
        pa, pb = a.corners() @ axis, b.corners() @ axis
        if pa.max() <= pb.min() or pb.max() <= pa.min():
            return False
    return True


@given(st.floats(0.001, 3), st.floats(0.001, 3), st.floats(-4, 4), st.floats(0.001, 3),
       st.floats(0.001, 3), st.floats(-4, 4), st.floats(0, 7), st.floats(-1e-5, 1e-2),
       st.sampled_from([0.0, 0.05, 0.7]))
def test_far_pairs_answered_early_agree_with_the_separating_axis_test(
        aw, ad, ayaw, bw, bd, byaw, bearing, gap, margin):
    # b's centre near where the circumscribed circles touch: the early answer's edge
    a = Rect(0.3, -0.2, ayaw, aw, ad)
    reach = (math.hypot(aw + margin, ad + margin) + math.hypot(bw + margin, bd + margin)) / 2
    b = Rect(0.3 + (reach + gap) * math.cos(bearing), -0.2 + (reach + gap) * math.sin(bearing),
             byaw, bw, bd)
    assert overlaps(a, b, margin) == _separating_axis_only(a, b, margin)
    near = Rect(0.3 + 0.5 * reach * math.cos(bearing), -0.2 + 0.5 * reach * math.sin(bearing),
                byaw, bw, bd)
    assert overlaps(a, near, margin) == _separating_axis_only(a, near, margin)
