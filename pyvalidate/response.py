"""Time responses of the engine models (python-control on the engine's state space).

:func:`simulate` integrates one design at one constant speed from an initial
state and/or under input signals; the result is a :class:`TimeResponse` with
named states, ready for CSV output and plots.

Excitations (merged from the former ``excitation`` module): an :class:`Experiment` is what both
implementations are given: initial values of named states and :class:`InputPulse` signals on named
engine inputs. :func:`engine_response` integrates the engine model through :func:`simulate`
piece by piece between the pulse edges, with the input constant on each piece, so an edge that
falls between two output instants is still reproduced exactly (python-control interpolates
inputs linearly between samples; on a piece with a constant input that interpolation is exact).
The ``--input`` grammar of ``pyvalidate simulate`` is parsed by :func:`parse_input` (see
:data:`INPUT_GRAMMAR`).
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .models import Model, get_model
from .parameters import ParameterSet
from .pulse import Pulse


@dataclass(frozen=True)
class TimeResponse:
    """States (``T x n``) and inputs (``T x m``) of one design at one speed against time."""

    model: str
    speed: float
    time: np.ndarray
    states: np.ndarray
    state_names: tuple[str, ...]
    inputs: np.ndarray
    input_names: tuple[str, ...]
    source: str = "engine"

    def state(self, name: str) -> np.ndarray:
        """The time history of one state, by name."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise InputError(f"state {name!r}: not a state of {self.model}; "
                             f"states are {', '.join(self.state_names)}") from None

    def write_csv(self, path: str | Path) -> None:
        """``time, <states>, <inputs>`` with a header row."""
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time", *self.state_names, *self.input_names])
            for row in np.column_stack([self.time, self.states, self.inputs]):
                w.writerow([f"{x:.12g}" for x in row])


def initial_vector(model: Model, initial: Mapping[str, float] | None) -> np.ndarray:
    """The initial state vector from ``{state name: value}`` (unnamed states are zero)."""
    x0 = np.zeros(model.n_states)
    for name, value in (initial or {}).items():
        if name not in model.states:
            raise InputError(f"initial {name}={value:g}: {name!r} is not a state of {model.id}; "
                             f"states are {', '.join(model.states)}", argument="initial")
        x0[model.states.index(name)] = value
    return x0


def simulate(model: str | Model, params: ParameterSet, speed: float, time: np.ndarray,
             initial: Mapping[str, float] | None = None, inputs: np.ndarray | None = None) -> TimeResponse:
    """The response of one design at constant ``speed`` over ``time``.

    ``initial`` maps state names to initial values; ``inputs`` is ``T x m`` in the
    order of ``model.inputs`` (default: no input).
    """
    m = get_model(model) if isinstance(model, str) else model
    if len(params) != 1:
        raise InputError(f"simulate: one design at a time, got a batch of {len(params)}")
    if not (np.isfinite(speed) and speed >= 0):
        raise InputError(f"speed = {speed!r}: must be a finite speed >= 0 m/s", argument="speed")
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise InputError("time: must be at least two strictly increasing instants")
    import control  # python-control (and the matplotlib it loads) on first use: ~1 s to import

    A, B = m.state_space(params, np.array([speed]))
    A, B = A.reshape(m.n_states, m.n_states), B.reshape(m.n_states, -1)
    sys = control.ss(A, B, np.eye(m.n_states), np.zeros((m.n_states, B.shape[1])))
    x0 = initial_vector(m, initial)
    u = np.zeros((t.size, B.shape[1])) if inputs is None else np.asarray(inputs, dtype=float)
    if u.shape != (t.size, B.shape[1]):
        raise InputError(f"inputs: expected shape {(t.size, B.shape[1])} (time x {', '.join(m.inputs)}), "
                         f"got {u.shape}")
    res = control.forced_response(sys, t, u.T, x0)
    return TimeResponse(m.id, float(speed), t, np.asarray(res.states).T, m.states, u, m.inputs)


#: The engine input a kind of pulse acts on. ``lateral-impulse`` needs a model
#: with the lateral force on the rear frame as an input (``F_y``).
PULSE_INPUTS: dict[str, str] = {"roll-pulse": "T_phi", "steer-pulse": "T_delta", "lateral-impulse": "F_y"}

INPUT_GRAMMAR = """\
--input grammar (repeatable; pulses add up):
  steer-pulse:AMPLITUDE:DURATION[:START]   steer torque T_delta = AMPLITUDE (N m) for DURATION s
  roll-pulse:AMPLITUDE:DURATION[:START]    roll torque T_phi = AMPLITUDE (N m) for DURATION s
  lateral-impulse:IMPULSE:DURATION[:START] lateral force F_y on the rear frame, a rectangular pulse
                                           of area IMPULSE (N s) over DURATION s (models with F_y)
  pulse:NAME:AMPLITUDE:DURATION[:START]    any engine input NAME (see `pyvalidate models`)
START is the pulse's start time in s (default 0). Example: --input steer-pulse:1:0.1:0.5"""


#: A rectangular pulse on an engine input (the same signal class the FMU side takes on FMU names).
InputPulse = Pulse


@dataclass(frozen=True)
class Experiment:
    """A named excitation: initial state values and input pulses (engine names)."""

    name: str
    initial: Mapping[str, float] = field(default_factory=dict)
    pulses: tuple[InputPulse, ...] = ()

    def applies_to(self, model: Model) -> bool:
        """True if every state and input it names belongs to ``model``."""
        return (all(s in model.states for s in self.initial)
                and all(p.input in model.inputs for p in self.pulses))

    def description(self) -> str:
        parts = [f"{k}(0) = {v:g}" for k, v in self.initial.items()]
        parts += [f"{p.input} = {p.amplitude:g} on [{p.start:g}, {p.stop:g}) s" for p in self.pulses]
        return ", ".join(parts) or "at rest"


def input_signals(model: Model, pulses: Sequence[InputPulse], time: np.ndarray) -> np.ndarray:
    """The ``T x m`` input array of ``pulses`` on the instants ``time`` (order of ``model.inputs``)."""
    u = np.zeros((len(time), len(model.inputs)))
    for p in pulses:
        if p.input not in model.inputs:
            raise InputError(f"pulses: {p.input!r} is not an input of {model.id}; inputs are "
                             f"{', '.join(model.inputs)}", argument="pulses")
        u[:, model.inputs.index(p.input)] += p.value(time)
    return u


def engine_response(model: Model, params: ParameterSet, speed: float, time: np.ndarray,
                    initial: Mapping[str, float] | None = None,
                    pulses: Sequence[InputPulse] = ()) -> TimeResponse:
    """The engine's response on ``time`` to ``initial`` and ``pulses``, exact at the pulse edges."""
    t = np.asarray(time, dtype=float)
    x = initial_vector(model, initial)
    input_signals(model, pulses, t[:1])  # names checked before any work
    edges = sorted({e for p in pulses for e in (p.start, p.stop) if t[0] < e < t[-1]})
    bounds = [float(t[0]), *edges, float(t[-1])]
    states = np.empty((t.size, model.n_states))
    states[0] = x

    def run(seg: np.ndarray, x_start: np.ndarray, u_const: np.ndarray) -> np.ndarray:
        """States on ``seg`` (equally spaced) from ``x_start`` under the constant input ``u_const``."""
        res = simulate(model, params, speed, seg, initial=dict(zip(model.states, x_start, strict=True)),
                       inputs=np.tile(u_const, (seg.size, 1)))
        return res.states

    # python-control wants equally spaced instants: within a piece, step from the edge to the first
    # output instant, along the output instants, and from the last one to the next edge
    for a, b in itertools.pairwise(bounds):
        u_const = input_signals(model, pulses, np.array([0.5 * (a + b)]))[0]
        idx = np.flatnonzero((t > a) & (t <= b))
        if idx.size == 0:
            x = run(np.array([a, b]), x, u_const)[-1]
            continue
        g = t[idx]
        x = run(np.array([a, g[0]]), x, u_const)[-1]
        if g.size > 1:
            xs = run(g, x, u_const)
            states[idx] = xs
            x = xs[-1]
        else:
            states[idx[0]] = x
        if g[-1] < b:
            x = run(np.array([g[-1], b]), x, u_const)[-1]
    return TimeResponse(model.id, float(speed), t, states, model.states, input_signals(model, pulses, t),
                        model.inputs)


def parse_input(text: str) -> InputPulse:
    """One ``--input`` item (grammar in :data:`INPUT_GRAMMAR`) to an :class:`InputPulse`."""
    parts = text.split(":")
    kind = parts[0].strip()
    if kind == "pulse":
        if len(parts) not in (4, 5):
            raise InputError(f"--input {text!r}: expected pulse:NAME:AMPLITUDE:DURATION[:START]")
        name, numbers = parts[1].strip(), parts[2:]
    elif kind in PULSE_INPUTS:
        if len(parts) not in (3, 4):
            raise InputError(f"--input {text!r}: expected {kind}:AMPLITUDE:DURATION[:START]")
        name, numbers = PULSE_INPUTS[kind], parts[1:]
    else:
        raise InputError(f"--input {text!r}: unknown kind {kind!r}; use one of "
                         f"{', '.join([*PULSE_INPUTS, 'pulse'])}")
    try:
        values = [float(x) for x in numbers]
    except ValueError:
        raise InputError(f"--input {text!r}: AMPLITUDE, DURATION and START must be numbers") from None
    amplitude, duration = values[0], values[1]
    start = values[2] if len(values) > 2 else 0.0
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"--input {text!r}: DURATION = {numbers[1].strip()} must be > 0 s")
    if not (np.isfinite(start) and start >= 0):
        raise InputError(f"--input {text!r}: START = {numbers[2].strip()} must be >= 0 s")
    if not np.isfinite(amplitude):
        raise InputError(f"--input {text!r}: AMPLITUDE must be finite")
    if kind == "lateral-impulse":
        amplitude = amplitude / duration  # the impulse is the pulse's area
    return InputPulse(name, amplitude, start, start + duration)
