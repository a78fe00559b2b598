"""Rig protections: the RT computer's limit detectors (interlocks) and what makes them trip.

A servo-hydraulic test rig does not rely on its test sequence alone: its controller watches a few
signals every period and, when one leaves its band, stops the test (the limit detectors of MTS Series
793 / TestSuite controllers, "transducer feedback exceeds a preset minimum or maximum", with their
actions indicate / interlock / program stop / station power off; the equivalent limit checks of Moog
test controllers; ISO 4413:2010, the general safety rules of hydraulic systems, asks that a fault or
the loss of the power supply leave no hazardous motion). Here each monitor is
evaluated every controller period T on what the RT computer reads, the same sampled, A/D-quantised
values the controllers use (`ElectroHydraulicHla.rt_readings`): the load cell F_z, the LVDT x (rod
extension, > 0 platform down, so the platform sits at z = -x from the touching pose), the chamber
pressure transducers p1, p2, the supply-pressure transducer p_s and the drum encoder's tip speed v.

    force_limit              |F_z| > F_lim                                   the leg / HLA overload
    overtravel               -x > z_up  or  -x < -z_down                     platform soft limits, inside the
                                                                             mechanical travel (guides, HLA stroke)
    load_cell_plausibility   |F_z - (p1 A1 - p2 A2) - m_rod g| > F_s + margin    the load cell against the
                                                                             hydraulic force: the rod carries
                                                                             F_z = F_hyd - F_fr + m_rod g - m_rod a,
                                                                             so the difference is the seal friction
                                                                             (|F_fr| <= F_s, the static force of
                                                                             [hydraulics.seal_friction]) and the
                                                                             rod's inertia (the margin)
    drum_overspeed           |v| > v_lim                                     the runway drum and its disks
    supply_pressure          p_s < p_lim                                     pump trip (HPU pressure switch)

Every monitor has a persistence time tau: it trips at the sample where its condition has held on
every sample for tau (tau = 0: the first sample beyond; tau = 5 ms ignores one- to four-sample spikes).
A monitor is switched off with `enabled = false` (its threshold keys stay, and stay checked); there is
no "threshold 0 = off". The pressure monitors need the electro-hydraulic HLA (the ideal force source has
no chambers): with hla.model = ideal they are not evaluated (reported `enabled: false`).

The first trip starts the emergency sequence (the sequencer's `emergency` phase): the HLA leaves force
control and the position loop alone lifts the platform, from where the LVDT reads it, at
`lift_velocity` to the scenario's start height; brake command 0; drum drive off (the drum coasts). The
loop wires it: a trip found in a period acts on the brake and the drum drive in that period, on the
HLA from the next one (this period's valve command is already in the transport delay). The monitors
keep running after the first trip (each later trip is an event too). Recorded: the events
`trip_<monitor>` and `emergency`, the signal `protection_trip` (0, or 1 + the index in MONITORS of the
first monitor that tripped), and the summary's `protections` block (`summary()`, completed from the
signals in outputs.py).
"""

from __future__ import annotations

import math

from pydantic import model_validator

from elisa_twin.model.schema import Model, Q

MONITORS = ("force_limit", "overtravel", "load_cell_plausibility", "drum_overspeed", "supply_pressure")
#: unit of each monitor's value
UNITS = {"force_limit": "N", "overtravel": "m", "load_cell_plausibility": "N", "drum_overspeed": "m/s",
         "supply_pressure": "Pa"}
#: the monitors that read the chamber / supply pressure transducers (electro-hydraulic HLA only)
PRESSURE_MONITORS = ("load_cell_plausibility", "supply_pressure")


# ---- rig keys ([protections] of a rig file) -------------------------------------------------------
class ForceLimit(Model):
    enabled: bool
    limit: Q("N", gt=0)                   # on |load-cell reading|
    persistence: Q("s", ge=0)


class Overtravel(Model):
    enabled: bool
    up: Q("m", gt=0)                      # highest platform position above the touching pose (LVDT)
    down: Q("m", gt=0)                    # lowest platform position below it
    persistence: Q("s", ge=0)


class LoadCellPlausibility(Model):
    enabled: bool
    margin: Q("N", gt=0)                  # on top of the seal's static friction force
    persistence: Q("s", ge=0)


class DrumOverspeed(Model):
    enabled: bool
    limit: Q("m/s", gt=0)                 # drum tip speed
    persistence: Q("s", ge=0)


class SupplyPressure(Model):
    enabled: bool
    limit: Q("Pa", gt=0)                  # trips below (gauge)
    persistence: Q("s", ge=0)


class ProtectionsConfig(Model):
    lift_velocity: Q("m/s", gt=0)         # emergency lift of the platform on the position loop
    settle_time: Q("s", ge=0)             # held at the top before the run ends (end_when_done scenarios)
    force_limit: ForceLimit
    overtravel: Overtravel
    load_cell_plausibility: LoadCellPlausibility
    drum_overspeed: DrumOverspeed
    supply_pressure: SupplyPressure

    @model_validator(mode="after")
    def _persistence(self):
        for name in MONITORS:
            if getattr(self, name).persistence > 1.0:
                raise ValueError(f"{name}.persistence must be at most 1 s (a protection that waits longer protects nothing)")
        return self


def check_rig(rig) -> None:
    """Cross-checks against the rest of the rig (called by the Rig schema): soft limits inside the
    mechanical travel, the supply limit below the supply pressure. Raises ValueError naming the key."""
    p = rig.protections
    if p is None:
        return
    travel_up = min(rig.platform.travel_up, rig.hla.stroke / 2)
    travel_down = min(rig.platform.travel_down, rig.hla.stroke / 2)
    if p.overtravel.up >= travel_up:
        raise ValueError(f"protections.overtravel.up must be inside the mechanical travel "
                         f"(platform.travel_up and hla.stroke/2: {travel_up:g} m)")
    if p.overtravel.down >= travel_down:
        raise ValueError(f"protections.overtravel.down must be inside the mechanical travel "
                         f"(platform.travel_down and hla.stroke/2: {travel_down:g} m)")
    if p.supply_pressure.limit >= rig.hydraulics.supply_pressure:
        raise ValueError("protections.supply_pressure.limit must be below hydraulics.supply_pressure")


# ---- the monitors -----------------------------------------------------------------------------------
class Detector:
    """A limit detector: trips when `value` has been outside [lower, upper] on every sample for
    `persistence` seconds. Keeps the extremes of the value for the summary."""

    __slots__ = ("name", "lower", "upper", "persistence", "since", "trip_time", "trip_value", "trip_bound",
                 "min", "max")

    def __init__(self, name: str, lower: float, upper: float, persistence: float):
        if not (lower < upper) or math.isnan(lower) or math.isnan(upper) or not persistence >= 0:
            raise ValueError(f"detector {name}: needs lower < upper and persistence >= 0")
        self.name, self.lower, self.upper, self.persistence = name, lower, upper, persistence
        self.reset()

    def reset(self) -> None:
        self.since: float | None = None           # first sample of the present excursion
        self.trip_time: float | None = None
        self.trip_value = self.trip_bound = None
        self.min, self.max = math.inf, -math.inf

    def update(self, t: float, value: float) -> bool:
        """One sample; True when the detector trips now (once per run)."""
        if value < self.min:
            self.min = value
        if value > self.max:
            self.max = value
        if self.lower <= value <= self.upper:      # inside (NaN is outside: a dead sensor trips)
            self.since = None
            return False
        if self.since is None:
            self.since = t
        if self.trip_time is None and t - self.since >= self.persistence - 1e-9:
            self.trip_time, self.trip_value = t, value
            self.trip_bound = self.upper if value > self.upper else self.lower
            return True
        return False


class Protections:
    """The rig's monitors during one run. `check` once per controller period with the RT computer's
    readings; it returns True on the first trip of the run (the loop then starts the emergency)."""

    def __init__(self, cfg: ProtectionsConfig, *, piston_area: float, annulus_area: float, rod_weight: float,
                 friction_bound: float, pressures: bool):
        self.cfg = cfg
        self.a1, self.a2, self.rod_weight = piston_area, annulus_area, rod_weight
        self.plausibility_bound = friction_bound + cfg.load_cell_plausibility.margin
        inf = math.inf
        bands = {
            "force_limit": (-cfg.force_limit.limit, cfg.force_limit.limit),
            "overtravel": (-cfg.overtravel.down, cfg.overtravel.up),
            "load_cell_plausibility": (-self.plausibility_bound, self.plausibility_bound),
            "drum_overspeed": (-cfg.drum_overspeed.limit, cfg.drum_overspeed.limit),
            "supply_pressure": (cfg.supply_pressure.limit, inf),
        }
        self.detectors: dict[str, Detector] = {}
        for name in MONITORS:
            m = getattr(cfg, name)
            if m.enabled and (pressures or name not in PRESSURE_MONITORS):
                self.detectors[name] = Detector(name, *bands[name], m.persistence)
        self._force = self.detectors.get("force_limit")
        self._travel = self.detectors.get("overtravel")
        self._plaus = self.detectors.get("load_cell_plausibility")
        self._drum = self.detectors.get("drum_overspeed")
        self._supply = self.detectors.get("supply_pressure")
        self.reset()

    @classmethod
    def for_rig(cls, rig, hla) -> "Protections | None":
        """The rig's protections around its load actuator `hla` (None when the rig has none)."""
        if rig.protections is None:
            return None
        cyl = getattr(getattr(hla, "params", None), "cylinder", None)
        pressures = cyl is not None and hasattr(hla, "p1_sensor")
        return cls(rig.protections, piston_area=cyl.piston_area if pressures else 0.0,
                   annulus_area=cyl.annulus_area if pressures else 0.0,
                   rod_weight=rig.hla.rod_mass * rig.simulation.gravity,
                   friction_bound=rig.hydraulics.seal_friction.static_force, pressures=pressures)

    def reset(self) -> None:
        for d in self.detectors.values():
            d.reset()
        self.first: str | None = None
        self.code = 0                       # the recorded `protection_trip`
        self.events: dict[str, float] = {}

    def residual(self, load_cell: float, p1: float, p2: float) -> float:
        """F_z - (p1 A1 - p2 A2) - m_rod g [N]: the seal friction and rod inertia when both read true."""
        return load_cell - (p1 * self.a1 - p2 * self.a2) - self.rod_weight

    def check(self, t: float, load_cell: float, lvdt: float, p1: float, p2: float, supply: float,
              tip_speed: float) -> bool:
        tripped = []
        if self._force is not None and self._force.update(t, load_cell):
            tripped.append("force_limit")
        if self._travel is not None and self._travel.update(t, -lvdt):
            tripped.append("overtravel")
        if self._plaus is not None and self._plaus.update(t, self.residual(load_cell, p1, p2)):
            tripped.append("load_cell_plausibility")
        if self._drum is not None and self._drum.update(t, tip_speed):
            tripped.append("drum_overspeed")
        if self._supply is not None and self._supply.update(t, supply):
            tripped.append("supply_pressure")
        if not tripped:
            return False
        for name in tripped:
            self.events[f"trip_{name}"] = t
        if self.first is None:
            self.first = tripped[0]
            self.code = MONITORS.index(self.first) + 1
            return True
        return False

    def summary(self) -> dict:
        """Which monitor tripped first, when, at what value against which threshold, and every monitor's
        band and extremes (the margins a healthy run keeps). SI units, `unit` per monitor."""
        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        def when(t):                                 # as the summary's events_s: to the microsecond
            return None if t is None else round(t, 6)

        monitors = {}
        for name in MONITORS:
            d = self.detectors.get(name)
            cfg = getattr(self.cfg, name)
            row = {"enabled": d is not None, "unit": UNITS[name], "persistence_s": cfg.persistence}
            if d is not None:
                row.update(lower=num(d.lower), upper=num(d.upper), min=num(d.min), max=num(d.max),
                           trip_time_s=when(d.trip_time))
            monitors[name] = row
        out: dict = {"tripped": self.first is not None, "first": self.first}
        if self.first is not None:
            d = self.detectors[self.first]
            out.update(trip_time_s=when(d.trip_time), value=float(d.trip_value), threshold=float(d.trip_bound),
                       unit=UNITS[self.first],
                       trips_s={n: when(self.detectors[n].trip_time) for n in MONITORS
                                if n in self.detectors and self.detectors[n].trip_time is not None})
        out["monitors"] = monitors
        return out


__all__ = ["MONITORS", "Detector", "Protections", "ProtectionsConfig", "check_rig"]
