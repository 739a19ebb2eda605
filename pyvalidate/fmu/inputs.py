"""fmpy's input handling for FMI 2 FMUs with continuous Real inputs, without its per-call Python.

``fmpy.simulation.Input`` sets an FMU's inputs from a table at every step of its simulation loops;
:class:`Inputs` takes that object's table and events and applies the same values at the same calls
through the raw ``fmi2SetReal`` (fmpy's interpolation formula evaluated in Python floats: the same
IEEE operations). Used by the Model Exchange and Co-Simulation loops of :mod:`.model_exchange` and
:mod:`.co_simulation`, whose results equal fmpy's to the bit (``tests/test_fmu_model_exchange.py``).
"""

from __future__ import annotations

import math
from bisect import bisect_left
from math import isclose
from typing import Any

from ..errors import FMUError

__all__ = ["Inputs", "continuous_real_inputs", "starts_at_zero"]


def continuous_real_inputs(model_description: Any) -> bool:
    """Whether every input of the FMU is a continuous Real (what :class:`Inputs` applies)."""
    return all(v.type == "Real" and v.variability == "continuous"
               for v in model_description.modelVariables if v.causality == "input")


def starts_at_zero(model_description: Any) -> bool:
    """Whether fmpy starts the FMU's simulation at t = 0 (no default experiment starting elsewhere)."""
    experiment = model_description.defaultExperiment
    return experiment is None or experiment.startTime in (None, 0, 0.0, "0", "0.0")


class Inputs:
    """fmpy's ``Input`` for continuous Real inputs, applied through the raw ``fmi2SetReal``: the same
    events, the same values (fmpy's interpolation formula in Python floats), the same calls."""

    def __init__(self, fmpy_input: Any, set_real: Any, component: Any) -> None:
        self.t: list[float] | None = None if fmpy_input.t is None else [float(x) for x in fmpy_input.t]
        if self.t is None:
            return
        if fmpy_input.discrete or len(fmpy_input.continuous) != 1:
            raise FMUError("inputs other than continuous Reals are left to fmpy")
        info = fmpy_input.continuous[0]
        self.events = [float(x) for x in fmpy_input.t_events]
        self.columns = [[float(x) for x in col] for col in info.table.T]
        self.vrs, self.values, self.n = info.vrs, info.values, len(info.vrs)
        self.set_real, self.component = set_real, component

    def next_event(self, time: float) -> float:
        if self.t is None:
            return math.inf
        for t in self.events:
            if t > time and not isclose(t, time):
                return t
        return math.inf

    def apply(self, time: float, after_event: bool = False) -> None:
        if self.t is None:
            return
        values = self._interpolate(time, after_event)
        for i, v in enumerate(values):
            self.values[i] = v
        status = self.set_real(self.component, self.vrs, self.n, self.values)
        if status > 1:
            raise FMUError(f"fmi2SetReal of the inputs failed (status {status})")

    def _interpolate(self, time: float, after_event: bool) -> list[float]:
        """``fmpy.simulation.Input.interpolate(time, t, table, discrete=False, after_event)``."""
        t, cols = self.t, self.columns
        assert t is not None
        n = len(t)
        if n < 2:
            return cols[0]
        i0 = bisect_left(t, time)  # numpy.searchsorted(t, time), side "left"
        if i0 == 0:
            return cols[0]
        if i0 == n:
            return cols[-1]
        if isclose(time, t[i0]) and i0 < n - 1 and isclose(t[i0], t[i0 + 1]):
            if after_event:
                while i0 < n - 1 and isclose(t[i0], t[i0 + 1]):
                    i0 += 1
            return cols[i0]
        i0 -= 1
        t0, t1 = t[i0], t[i0 + 1]
        w0 = (t1 - time) / (t1 - t0)
        w1 = 1 - w0
        return [w0 * a + w1 * b for a, b in zip(cols[i0], cols[i0 + 1], strict=True)]
