"""The mapping system: a Drake LeafSystem that folds every new SP frame into the
top-down maps (SP voxels summed over height, occupancy, explored) of a `SemanticMap`.

It runs at the perception period, offset by half a period, so each update sees the frame
the perception system published just before; a frame already integrated, or one flagged
with an error, is skipped.
"""

import time

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from sp_drake.perception.grid import GridSpec
from sp_drake.perception.semantic_map import MapConfig, SemanticMap
from sp_drake.perception.sp_system import SPFrame


class SPMapping(LeafSystem):
    """Input ``sp_frame`` (SPFrame); output ``map`` (SemanticMap)."""

    def __init__(self, *, grid: GridSpec, config: MapConfig | None = None, period: float = 0.5):
        super().__init__()
        self._frame = self.DeclareAbstractInputPort("sp_frame", AbstractValue.Make(SPFrame()))
        self._map = self.DeclareAbstractState(
            AbstractValue.Make(SemanticMap(grid, config or MapConfig())))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, period / 2, self._update)
        self.DeclareStateOutputPort("map", self._map)

    def _update(self, context, state) -> None:
        frame = self._frame.Eval(context)
        semantic_map = context.get_abstract_state(self._map).get_value()
        if not frame.ready or frame.index <= semantic_map.last_frame:
            return
        semantic_map = semantic_map.copy()
        start = time.perf_counter()
        semantic_map.integrate(frame.depth, frame.prob, frame.intrinsics, frame.X_WC)
        semantic_map.last_frame = frame.index
        semantic_map.integrate_s += time.perf_counter() - start
        state.get_mutable_abstract_state(int(self._map)).set_value(semantic_map)
