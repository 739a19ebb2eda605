"""Co-Simulation runs as fmpy's ``simulateCS`` runs them, without its per-call Python.

fmpy's Co-Simulation loop spends about 35 µs of Python on each communication step (its input
interpolation, its logging wrappers of ``fmi2SetReal``, ``fmi2DoStep`` and ``fmi2GetReal``, its
recorder): three quarters of a 4 s run of the WCBM, a fifth of one of the full models. :func:`simulate`
makes the same calls with the same arguments in the same order (fmpy 0.3, FMI 2, no event mode, no
input derivatives), through the raw C functions, so its samples are fmpy's to the bit
(``tests/test_fmu_model_exchange.py``). :func:`supports` names the FMUs this covers; for others
:class:`pyvalidate.fmu.forced.PulseSimulator` uses fmpy's ``simulate_fmu``.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from math import isclose
from typing import Any

import numpy as np

from ..errors import FMUError
from .inputs import Inputs, continuous_real_inputs, starts_at_zero

__all__ = ["simulate", "supports"]


def supports(model_description: Any) -> bool:
    """Whether :func:`simulate` reproduces fmpy's run of this FMU: FMI 2 with Co-Simulation, every input
    a continuous Real, the default experiment (if any) starting at 0."""
    md = model_description
    return (md.fmiVersion == "2.0" and md.coSimulation is not None and starts_at_zero(md)
            and continuous_real_inputs(md))


def simulate(fmu: Any, model_description: Any, *, start_values: Mapping[str, float], input_table: Any,
             output: list[str], stop_time: float, output_interval: float) -> dict[str, np.ndarray]:
    """One Co-Simulation run of the instantiated fmpy ``FMU2Slave`` ``fmu`` from t = 0, as
    ``simulate_fmu(..., fmi_type="CoSimulation", input=input_table, output=output, fmu_instance=fmu)``
    runs it; the caller frees the instance. Returns the columns ``"time"`` and ``output`` at every
    communication point (the output grid and the input edges between, as fmpy records them). Only for
    FMUs that :func:`supports`; raises FMUError where fmpy would raise."""
    from fmpy.simulation import (
        Input,
        apply_start_values,
        settable_in_initialization_mode,
        settable_in_instantiated,
    )

    md = model_description
    experiment = md.defaultExperiment
    tolerance = (float(experiment.tolerance) if experiment is not None and experiment.tolerance is not None
                 else None)  # simulate_fmu's relative_tolerance, given to the FMU
    inputs = Inputs(Input(fmu=fmu, modelDescription=md, signals=input_table), fmu.dll.fmi2SetReal,
                    fmu.component)
    time = 0.0
    fmu.setupExperiment(tolerance=tolerance, startTime=time, stopTime=stop_time)
    left = apply_start_values(fmu, md, dict(start_values), settable=settable_in_instantiated)
    fmu.enterInitializationMode()
    left = apply_start_values(fmu, md, left, settable=settable_in_initialization_mode)
    inputs.apply(time)
    fmu.exitInitializationMode()
    if left:
        raise FMUError("The start values for the following variables could not be set: " + ", ".join(left))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    rows = _loop(fmu, inputs, [vr[n] for n in output], stop_time, output_interval,
                 bool(md.coSimulation.canHandleVariableCommunicationStepSize))
    fmu.terminate()
    table = np.array(rows, dtype=float).reshape(len(rows), len(output) + 1)
    return {"time": table[:, 0], **{name: table[:, i + 1] for i, name in enumerate(output)}}


def _loop(fmu: Any, inputs: Inputs, out_vrs: list[int], stop_time: float, output_interval: float,
          variable_step: bool) -> list[tuple[float, ...]]:
    """``fmpy.simulation.simulateCS``'s loop (FMI 2): the inputs after their edges at each communication
    point, ``fmi2DoStep`` to the next output instant or input edge, a sample after every step."""
    get_real, do_step, component = fmu.dll.fmi2GetReal, fmu.dll.fmi2DoStep, fmu.component
    n_out = len(out_vrs)
    refs, buf = (ctypes.c_uint32 * n_out)(*out_vrs), (ctypes.c_double * n_out)()

    def sample(t: float) -> None:
        if get_real(component, refs, n_out, buf) > 1:
            raise FMUError("fmi2GetReal of the outputs failed")
        rows.append((t, *buf))

    rows: list[tuple[float, ...]] = []
    time, n_steps = 0.0, 0
    sample(time)
    while not (time > stop_time or isclose(time, stop_time)):
        next_regular = (n_steps + 1) * output_interval  # start_time 0
        point = next_regular
        input_time = inputs.next_event(time)
        if variable_step and point > input_time and not isclose(point, input_time):
            point = input_time
        if point > stop_time and not isclose(point, stop_time):
            if not variable_step:
                break
            point = stop_time
        inputs.apply(time, after_event=True)
        status = do_step(component, time, point - time, 1)
        if status > 1:  # fmpy: an exception (after a Discard, the FMU's last successful time)
            raise FMUError(f"fmi2DoStep at t = {time:g} s failed (status {status})")
        time = point
        sample(time)
        if isclose(time, next_regular):
            n_steps += 1
    return rows
