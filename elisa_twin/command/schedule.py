"""A command as a sum of terms anchored to sequencer events: constants, ramps, sines.

    u(t) = sum_k term_k(t - t_event(k) - start_k)

constant: value for tau >= 0; ramp: value * clip(tau / duration, 0, 1); sine: amplitude *
sin(2 pi f tau + phase) for 0 <= tau (< duration when duration > 0). A term whose anchor event has
not happened yet contributes nothing. Used for the HLA force command in characterization tests
(N) and for the brake command (N m); the unit is checked when the schedule is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from elisa_twin.model.units import to_si

KIND_CONSTANT, KIND_RAMP, KIND_SINE = 0, 1, 2


@dataclass(frozen=True, slots=True)
class ScheduleTerm:
    kind: int
    anchor: str
    start: float
    value: float            # constant/ramp value or sine amplitude, SI
    duration: float
    frequency: float = 0.0
    phase: float = 0.0


class Schedule:
    def __init__(self, terms, unit: str, label: str):
        built = []
        for i, term in enumerate(terms):
            try:
                value = to_si(term.amplitude if term.kind == "sine" else term.value, unit)
            except ValueError as exc:
                raise ValueError(f"{label}[{i}]: {exc}") from None
            kind = {"constant": KIND_CONSTANT, "ramp": KIND_RAMP, "sine": KIND_SINE}[term.kind]
            built.append(ScheduleTerm(kind, term.anchor, term.start, value, getattr(term, "duration", 0.0),
                                      getattr(term, "frequency", 0.0), getattr(term, "phase", 0.0)))
        self.terms = tuple(built)

    def value(self, t: float, events: dict[str, float]) -> float:
        total = 0.0
        for term in self.terms:
            t_event = events.get(term.anchor)
            if t_event is None:
                continue
            tau = t - t_event - term.start
            if tau < 0:
                continue
            if term.kind == KIND_CONSTANT:
                total += term.value
            elif term.kind == KIND_RAMP:
                total += term.value * (1.0 if term.duration <= 0 else min(tau / term.duration, 1.0))
            elif term.duration <= 0 or tau < term.duration:
                total += term.value * math.sin(2 * math.pi * term.frequency * tau + term.phase)
        return total
