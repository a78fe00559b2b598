"""Leg resonance and the force the rig must produce for periodic runway irregularities (paper §3.1, Fig. 12-13).

The aircraft + virtual gears of the force-command generator (generator.py) are linearised about the
static point at a reference speed v:

    y' = A y + B u,     F_MLG = C y + D u,     u = [x_MLG, x_NLG, x_MLG', x_NLG']

A, B, C, D by central differences of the compiled model (generator.model_derivatives) with the strut
friction switched off (its tanh regularisation has the slope F_c/v_f at rest: a "stuck" strut, which is
not the behaviour at the amplitudes of interest), plus each strut's describing-function damping
c_eq(V) = orifice + friction (landing_gear.equivalent_damping) at the first-harmonic stroke-rate
amplitude V it actually reaches: for a runway sinusoid x_rw = X0 sin(2 pi s / L0) run at speed v the
input frequency is f = v / L0 and the NLG, ahead by the wheelbase H, meets it H / v earlier,

    u(omega) = X0 [1, e^{+j omega H/v}, j omega, j omega e^{+j omega H/v}],
    F(omega) = (C (j omega I - A(c))^-1 B + D) u(omega),

and c_eq is iterated to consistency with V = |omega S(omega)| (a damped fixed point). The gas spring is
linearised at the static stroke (its slope n p A^2 / (V0 - A s)), the tire at its k_t, c_t.

- ``first_resonance(...)``: the leg mode, i.e. the mode of A(c_eq) that dominates the MLG leg force
  (largest modal peak |residue| / |Re lambda| of F_MLG for the MLG input, among modes below 10 Hz),
  with c_eq taken at the response to X0 at that frequency; frequency |lambda| / 2 pi, damping
  -Re lambda / |lambda|. The heave/pitch/wheel-hop modes are listed too.
- ``required_force(...)``: the amplitude [N] of the dynamic MLG leg force (first harmonic) against f for
  amplitude X0 (the "required" curves of Fig. 12), linear (describing function). ``nose="delayed"``: the
  physical NLG phase at the reference speed; ``"worst"``: the NLG phase that maximises F_MLG (the
  envelope over all pitches L0, |F_m| + |F_n|); ``"none"``: NLG on a smooth runway.
- ``simulate_sine(...)``: the same from a nonlinear time simulation with the generator itself (static
  start at the reference speed, the sinusoid placed under the nose gear at t = 0, settled, then the
  first harmonic and the half peak-to-peak of F_MLG over whole cycles).
- ``gear_response(...)``: the content of ``gear_response.json``; ``write_gear_response(out_dir)``
  writes it with a CSV and a PNG (``elisa-twin analyze gear-response``).

Reference speed: 22 m/s by default, where the paper's 10 m-pitch run crosses the leg resonance (§3.3);
it sets the lift (static load) and the NLG delay. The lift matters: it unloads the gear, and the gas
spring softens faster than the load (k ~ p^(1 + 1/n)) while the inertia stays, so the resonance falls
with speed (2.19 Hz without lift, 2.11 Hz at 22 m/s, ~1.5 Hz at 60 m/s with the shipped data). The
JSON therefore also carries the envelope "at any speed": no lift and the worst NLG phase. All forces
are per main leg.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..test_article.shock_absorber import SA_BEARING_FRICTION_COEFFICIENT, SA_SEAL_FRICTION_COEFFICIENT
from .aircraft import AC_INERTIA, AC_MASS, AC_XG, AC_YG
from .generator import (
    N_OUT,
    N_STATE,
    O_F_MLG,
    O_SD_MLG,
    O_SD_NLG,
    ForceCommandGenerator,
    StaticPoint,
    model_derivatives,
)
from .landing_gear import equivalent_damping
from .runway import Sinusoid

__all__ = [
    "DEFAULT_SPEED",
    "DEFAULT_AMPLITUDES",
    "LinearModel",
    "Mode",
    "Resonance",
    "linearise",
    "first_resonance",
    "required_force",
    "simulate_sine",
    "gear_response",
    "write_gear_response",
]

DEFAULT_SPEED = 22.0                                   # m/s, paper §3.3 (resonance of the 10 m pitch run)
NO_LIFT_SPEED = 1.0                                    # m/s: lift ~1e-4 W, the gear carries the whole weight
DEFAULT_AMPLITUDES = (0.002, 0.005, 0.006, 0.010, 0.020)  # m
DEFAULT_CHECKS = ((0.006, 2.25), (0.020, 1.67), (0.005, 2.2), (0.002, 2.25), (0.010, 1.0), (0.006, 4.0))


@dataclass
class LinearModel:
    """Linearisation about ``static`` (see module docstring); c_eq are added by ``matrices(c)``."""

    a0: np.ndarray          # (8, 8) without strut damping (friction off)
    b: np.ndarray           # (8, 4) inputs x_m, x_n, x_m', x_n'
    c0: np.ndarray          # (8,) F_MLG row
    d: np.ndarray           # (4,)
    g: list                 # [G_m, G_n] stroke-rate rows (8,)
    p: list                 # [P_m, P_n] state rate per unit extra strut force (8,)
    static: StaticPoint
    gears: tuple            # (mlg, nlg) GearParams
    wheelbase: float
    speed: float

    def matrices(self, c_m: float, c_n: float):
        a = self.a0 + c_m * np.outer(self.p[0], self.g[0]) + c_n * np.outer(self.p[1], self.g[1])
        c = self.c0 + c_m * self.g[0]
        return a, c

    def response(self, f: float, x0: float, c_m: float, c_n: float, nose: str = "delayed"):
        """(F_MLG amplitude [N], stroke-rate amplitudes (V_m, V_n) [m/s]) at frequency f [Hz], amplitude X0 [m].

        nose: "delayed" (the NLG meets the wave H/v earlier, the physical case at this speed), "none" (NLG
        on a smooth runway), "worst" (the NLG phase that maximises |F_MLG|: |F_m| + |F_n|, the envelope
        over all pitches L0 at this static point)."""
        w = 2.0 * math.pi * f
        a, c = self.matrices(c_m, c_n)
        mat = 1j * w * np.eye(N_STATE) - a
        u_m = np.array([1.0, 0.0, 1j * w, 0.0])
        u_n = np.array([0.0, 1.0, 0.0, 1j * w])
        x = np.linalg.solve(mat, self.b @ np.column_stack([u_m, u_n]))
        f_m = c @ x[:, 0] + self.d @ u_m
        f_n = c @ x[:, 1] + self.d @ u_n
        if nose == "delayed":
            e = np.exp(1j * w * self.wheelbase / self.speed)            # the NLG leads by H/v
        elif nose == "none":
            e = 0.0
        elif nose == "worst":
            e = np.exp(1j * (np.angle(f_m) - np.angle(f_n))) if abs(f_n) > 0 else 0.0
        else:
            raise ValueError(f"nose must be 'delayed', 'none' or 'worst', got {nose!r}")
        xs = x0 * (x[:, 0] + e * x[:, 1])
        force = x0 * (f_m + e * f_n)
        return abs(force), (abs(self.g[0] @ xs), abs(self.g[1] @ xs))

    def consistent_damping(self, f: float, x0: float, nose: str = "delayed", tol: float = 1e-7,
                           max_iter: int = 200):
        """Describing-function damping (c_m, c_n) consistent with the response at (f, X0)."""
        sp = self.static
        mlg, nlg = self.gears
        w = 2.0 * math.pi * f
        v = np.array([w * x0, w * x0])
        for _ in range(max_iter):
            c_m = equivalent_damping(mlg, sp.stroke_mlg, sp.f_tire_mlg, v[0])
            c_n = equivalent_damping(nlg, sp.stroke_nlg, sp.f_tire_nlg, v[1])
            _, v_new = self.response(f, x0, c_m, c_n, nose)
            v_new = np.maximum(np.asarray(v_new), 1e-12)
            v_next = np.sqrt(v * v_new)           # geometric relaxation: robust against the friction branch
            if np.all(np.abs(v_next - v) <= tol * np.maximum(v, 1e-9)):
                v = v_next
                break
            v = v_next
        c_m = equivalent_damping(mlg, sp.stroke_mlg, sp.f_tire_mlg, v[0])
        c_n = equivalent_damping(nlg, sp.stroke_nlg, sp.f_tire_nlg, v[1])
        return c_m, c_n, (float(v[0]), float(v[1]))


def _derivs(gen: ForceCommandGenerator, speed: float, y, u, sa_m, sa_n):
    dy = np.empty(N_STATE)
    out = np.empty(N_OUT)
    model_derivatives(y, speed, 0.0, u[0], u[2], u[1], u[3], gen._ac, gen._tab, sa_m, gen._gp_m, sa_n, gen._gp_n,
                      dy, out)
    return dy, out


def linearise(aircraft=None, rig=None, speed: float = DEFAULT_SPEED, *, generator: ForceCommandGenerator | None = None
              ) -> LinearModel:
    """Linear model about the static point at ``speed`` [m/s] (strut friction off, no c_eq yet)."""
    from elisa_twin.model.params import load_rig
    from .aircraft import load_aircraft

    if generator is None:
        generator = ForceCommandGenerator(aircraft or load_aircraft(), rig or load_rig("baseline"))
    gen = generator
    speed = float(speed)
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed must be > 0 (it sets the nose-gear delay wheelbase / speed), got {speed!r}")
    sp = gen.static_leg_loads(speed)
    sa_m = gen._sa_m.copy()
    sa_n = gen._sa_n.copy()
    for sa in (sa_m, sa_n):
        sa[SA_SEAL_FRICTION_COEFFICIENT] = 0.0
        sa[SA_BEARING_FRICTION_COEFFICIENT] = 0.0
    y0 = np.array(sp.state, dtype=float)
    u0 = np.zeros(4)
    a = np.empty((N_STATE, N_STATE))
    c = np.empty(N_STATE)
    gm = np.empty(N_STATE)
    gn = np.empty(N_STATE)
    for k in range(N_STATE):
        eps = 1e-7
        yp, ym = y0.copy(), y0.copy()
        yp[k] += eps
        ym[k] -= eps
        dp, op = _derivs(gen, speed, yp, u0, sa_m, sa_n)
        dm, om = _derivs(gen, speed, ym, u0, sa_m, sa_n)
        a[:, k] = (dp - dm) / (2 * eps)
        c[k] = (op[O_F_MLG] - om[O_F_MLG]) / (2 * eps)
        gm[k] = (op[O_SD_MLG] - om[O_SD_MLG]) / (2 * eps)
        gn[k] = (op[O_SD_NLG] - om[O_SD_NLG]) / (2 * eps)
    b = np.empty((N_STATE, 4))
    d = np.empty(4)
    for k in range(4):
        eps = 1e-7
        up, um = u0.copy(), u0.copy()
        up[k] += eps
        um[k] -= eps
        dp, op = _derivs(gen, speed, y0, up, sa_m, sa_n)
        dm, om = _derivs(gen, speed, y0, um, sa_m, sa_n)
        b[:, k] = (dp - dm) / (2 * eps)
        d[k] = (op[O_F_MLG] - om[O_F_MLG]) / (2 * eps)
    # rate of the state per unit extra (compressive) strut force on each gear
    ac = gen._ac
    th = sp.pitch
    p = []
    for gear, idx in ((gen.mlg, 5), (gen.nlg, 7)):
        r = (gear.attach_x - ac[AC_XG]) * math.cos(th) + ac[AC_YG] * math.sin(th)
        vec = np.zeros(N_STATE)
        vec[1] = gear.count / ac[AC_MASS]
        vec[3] = gear.count * r / ac[AC_INERTIA]
        vec[idx] = -1.0 / gear.unsprung_mass
        p.append(vec)
    return LinearModel(a, b, c, d, [gm, gn], p, sp, (gen.mlg, gen.nlg), gen.wheelbase, float(speed))


@dataclass(frozen=True)
class Mode:
    frequency_hz: float          # |lambda| / 2 pi
    damping_ratio: float         # -Re lambda / |lambda|
    label: str                   # "heave", "pitch", "mlg hop", "nlg hop"
    mlg_force_peak: float        # modal peak of F_MLG per unit MLG input [N/m]: |residue| / |Re lambda|


@dataclass(frozen=True)
class Resonance:
    frequency_hz: float                  # the leg resonance (mode dominating F_MLG)
    damped_frequency_hz: float           # Im lambda / 2 pi
    damping_ratio: float
    x0: float                            # amplitude at which c_eq was taken [m]
    speed: float                         # reference speed [m/s]
    equivalent_damping: tuple            # (c_MLG, c_NLG) [N s/m]
    stroke_rate_amplitude: tuple         # (V_MLG, V_NLG) [m/s]
    modes: tuple = field(default=())


def _modes(lm: LinearModel, c_m: float, c_n: float) -> list[Mode]:
    a, c = lm.matrices(c_m, c_n)
    lam, vr = np.linalg.eig(a)
    vl = np.linalg.inv(vr)                   # rows: left eigenvectors normalised to vr
    b_in = lm.b[:, 0]                        # MLG displacement input (tire stiffness path)
    modes = []
    seen = set()
    for i in np.argsort(np.abs(lam)):
        if lam[i].imag < 0 or i in seen:
            continue
        seen.add(i)
        res = (c @ vr[:, i]) * (vl[i, :] @ b_in)
        wn = abs(lam[i])
        zeta = -lam[i].real / wn
        phi = vr[:, i]
        # label from the dominant displacement (z, theta*lever, u_m, u_n) of the mode shape
        lever = lm.wheelbase
        amps = np.abs([phi[0], phi[2] * lever, phi[4], phi[6]])
        label = ("heave", "pitch", "mlg hop", "nlg hop")[int(np.argmax(amps))]
        if label in ("heave", "pitch") and wn / (2 * math.pi) > 10.0:
            label = "mlg hop" if amps[2] >= amps[3] else "nlg hop"
        modes.append(Mode(wn / (2 * math.pi), zeta, label, 2.0 * abs(res) / max(abs(lam[i].real), 1e-12)))
    return modes


def first_resonance(aircraft=None, rig=None, *, speed: float = DEFAULT_SPEED, x0: float = 0.006,
                    nose: str = "delayed", model: LinearModel | None = None) -> Resonance:
    """The leg's first resonance from the linearised model (eigenvalues), damping at amplitude X0 [m]."""
    lm = model or linearise(aircraft, rig, speed)
    f = 2.2
    for _ in range(50):
        c_m, c_n, v = lm.consistent_damping(f, x0, nose)
        modes = _modes(lm, c_m, c_n)
        leg = max((m for m in modes if m.frequency_hz < 10.0), key=lambda m: m.mlg_force_peak)
        if abs(leg.frequency_hz - f) < 1e-10 * f:
            break
        f = leg.frequency_hz
    zeta = leg.damping_ratio
    return Resonance(leg.frequency_hz, leg.frequency_hz * math.sqrt(max(1 - zeta * zeta, 0.0)), zeta, float(x0),
                     lm.speed, (c_m, c_n), v, tuple(modes))


def required_force(frequencies, x0: float, *, aircraft=None, rig=None, speed: float = DEFAULT_SPEED,
                   nose: str = "delayed", model: LinearModel | None = None) -> np.ndarray:
    """Linear (describing-function) amplitude [N] of the dynamic MLG leg force for X0 [m] at each f [Hz]
    (nose: see LinearModel.response)."""
    lm = model or linearise(aircraft, rig, speed)
    out = np.empty(len(frequencies))
    for i, f in enumerate(frequencies):
        c_m, c_n, _ = lm.consistent_damping(float(f), x0, nose)
        out[i] = lm.response(float(f), x0, c_m, c_n, nose)[0]
    return out


def simulate_sine(x0: float, frequency: float, *, aircraft=None, rig=None, speed: float = DEFAULT_SPEED,
                  generator: ForceCommandGenerator | None = None, settle: float | None = None,
                  cycles: int | None = None, period: float = 1e-3) -> dict:
    """Nonlinear simulation of a sinusoidal runway (X0 [m], L0 = speed / frequency) at constant speed.

    Returns a dict: first_harmonic_n (amplitude of the F_MLG fundamental), half_peak_to_peak_n, mean_n,
    static_n, max_n, min_n, max_stroke_m, min_stroke_m, frequency_hz, wavelength_m.
    """
    from elisa_twin.model.params import load_rig
    from .aircraft import load_aircraft

    if generator is None:
        ac = aircraft or load_aircraft()
        generator = ForceCommandGenerator(ac, rig or load_rig("baseline"), period=period)
    gen = generator                     # its runway_profile is replaced by the sinusoid
    wavelength = speed / frequency
    gen.runway_profile = Sinusoid(x0, wavelength, start_time=0.0)
    gen.reset(static=True, speed=speed)
    static = gen.f_mlg
    if settle is None:
        settle = max(6.0, 4.0 / frequency)
    if cycles is None:
        cycles = max(3, int(math.ceil(3.0 * frequency)))
    t_settle = math.ceil(settle * frequency) / frequency       # whole cycles
    n_settle = int(round(t_settle / gen.period))
    n_meas = int(round(cycles / frequency / gen.period))
    for _ in range(n_settle):
        gen.step(gen.time + gen.period, speed)
    f = np.empty(n_meas)
    s = np.empty(n_meas)
    t = np.empty(n_meas)
    for i in range(n_meas):
        gen.step(gen.time + gen.period, speed)
        f[i] = gen.f_mlg
        s[i] = gen.mlg_stroke
        t[i] = gen.time
    w = 2 * math.pi * frequency
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, f, rcond=None)
    return {
        "x0_m": float(x0), "frequency_hz": float(frequency), "wavelength_m": float(wavelength),
        "speed_mps": float(speed), "first_harmonic_n": float(math.hypot(coef[0], coef[1])),
        "half_peak_to_peak_n": float(0.5 * (f.max() - f.min())),
        "mean_n": float(coef[2]), "static_n": float(static), "max_n": float(f.max()), "min_n": float(f.min()),
        "max_stroke_m": float(s.max()), "min_stroke_m": float(s.min()),
    }


def gear_response(aircraft=None, rig=None, *, speed: float = DEFAULT_SPEED, amplitudes=DEFAULT_AMPLITUDES,
                  f_min: float = 0.2, f_max: float = 10.0, n_points: int = 197, checks=DEFAULT_CHECKS,
                  nonlinear: bool = True, envelope: bool = True) -> dict:
    """Content of gear_response.json.

    - ``curves``: required force per main leg at the reference ``speed`` (its lift and static point),
      the NLG input delayed by wheelbase / speed (the physical case; interference with the pitch mode
      makes dips where the NLG is out of phase);
    - ``envelope_curves`` (``envelope``): the requirement "at any speed": no lift (the whole weight on
      the gear, v -> 0) and the worst NLG phase (the envelope over all pitches L0);
    - ``nonlinear_points``: generator time simulations at ``checks`` = ((X0 [m], f [Hz]), ...) at the
      reference speed, first harmonic and half peak-to-peak of F_MLG, with the linear value beside.
    """
    from elisa_twin.model.params import load_rig
    from .aircraft import load_aircraft

    aircraft = aircraft or load_aircraft()
    rig = rig or load_rig("baseline")
    gen = ForceCommandGenerator(aircraft, rig)
    lm = linearise(speed=speed, generator=gen)
    res = first_resonance(model=lm, x0=0.006)
    lm0 = linearise(speed=NO_LIFT_SPEED, generator=gen)
    no_lift = first_resonance(model=lm0, x0=0.006)
    freqs = np.linspace(f_min, f_max, n_points)
    curves = [{"x0_m": float(x0), "force_amplitude_n": [float(a) for a in required_force(freqs, x0, model=lm)]}
              for x0 in amplitudes]
    env = []
    if envelope:
        env = [{"x0_m": float(x0),
                "force_amplitude_n": [float(a) for a in required_force(freqs, x0, model=lm0, nose="worst")]}
               for x0 in amplitudes]
    points = []
    if nonlinear:
        sim_gen = ForceCommandGenerator(aircraft, rig, period=1e-3)
        for x0, f in checks:
            r = simulate_sine(x0, f, speed=speed, generator=sim_gen)
            r["linear_n"] = float(required_force([f], x0, model=lm)[0])
            points.append(r)
    sp = lm.static
    return {
        "aircraft": aircraft.name,
        "rig": rig.name,
        "reference_speed_mps": float(speed),
        "per_leg": "main leg (one of two)",
        "static_mlg_force_n": sp.f_mlg,
        "static_nlg_force_n": sp.f_nlg,
        "static_mlg_stroke_m": sp.stroke_mlg,
        "first_resonance_hz": res.frequency_hz,
        "first_resonance_damping_ratio": res.damping_ratio,
        "first_resonance_x0_m": res.x0,
        "first_resonance_no_lift_hz": no_lift.frequency_hz,
        "no_lift_speed_mps": NO_LIFT_SPEED,
        "equivalent_damping_n_s_per_m": {"mlg": res.equivalent_damping[0], "nlg": res.equivalent_damping[1]},
        "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio, "label": m.label}
                  for m in res.modes],
        "frequency_hz": [float(f) for f in freqs],
        "curves": curves,
        "envelope_curves": env,
        "nonlinear_points": points,
        "method": "describing-function linearisation about the static point (gas spring slope, tire, "
                  "orifice + friction equivalent damping at the response amplitude); curves: NLG input "
                  "delayed by wheelbase / speed at the reference speed; envelope_curves: no lift, worst NLG "
                  "phase; nonlinear points: generator time simulation, first harmonic of F_MLG",
    }


def write_gear_response(out_dir, aircraft=None, rig=None, **kwargs) -> dict:
    """Write gear_response.json, gear_response.csv and gear_response.png into out_dir; return their paths.

    CSV columns: frequency_hz, force_x0_<X0>mm_n (reference speed) and envelope_x0_<X0>mm_n [N]."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = gear_response(aircraft, rig, **kwargs)
    paths = {"json": out / "gear_response.json", "csv": out / "gear_response.csv", "png": out / "gear_response.png"}
    paths["json"].write_text(json.dumps(doc, indent=2) + "\n")
    freqs = doc["frequency_hz"]
    cols = [(f"force_x0_{c['x0_m'] * 1000:g}mm_n", c) for c in doc["curves"]]
    cols += [(f"envelope_x0_{c['x0_m'] * 1000:g}mm_n", c) for c in doc["envelope_curves"]]
    lines = [",".join(["frequency_hz"] + [name for name, _ in cols])]
    for i, f in enumerate(freqs):
        lines.append(",".join([repr(f)] + [repr(c["force_amplitude_n"][i]) for _, c in cols]))
    paths["csv"].write_text("\n".join(lines) + "\n")
    fig = gear_response_figure(doc)
    fig.savefig(paths["png"], dpi=120)
    plt.close(fig)
    return {k: str(v) for k, v in paths.items()}


def gear_response_figure(doc: dict):
    """Required dynamic leg force per main leg against frequency (Fig. 12's demand), a matplotlib Figure."""
    import matplotlib.pyplot as plt
    freqs = doc["frequency_hz"]
    fig, ax = plt.subplots(figsize=(9, 5.5), constrained_layout=True)
    for k, c in enumerate(doc["curves"]):
        color = f"C{k}"
        ax.plot(freqs, np.asarray(c["force_amplitude_n"]) / 1000, color=color, label=f"X0 = {c['x0_m'] * 1000:g} mm")
        for p in doc["nonlinear_points"]:
            if abs(p["x0_m"] - c["x0_m"]) < 1e-12:
                ax.plot(p["frequency_hz"], p["first_harmonic_n"] / 1000, "o", color=color)
        for e in doc["envelope_curves"]:
            if abs(e["x0_m"] - c["x0_m"]) < 1e-12:
                ax.plot(freqs, np.asarray(e["force_amplitude_n"]) / 1000, color=color, ls="--", lw=0.9)
    ax.axvline(doc["first_resonance_hz"], color="k", ls=":", lw=1,
               label=f"leg resonance {doc['first_resonance_hz']:.2f} Hz")
    ax.set_xlabel("frequency f = v / L0 [Hz]")
    ax.set_ylabel("required dynamic MLG leg force amplitude [kN]")
    ax.set_title(f"Required force per main leg ({doc['aircraft']}): solid v = {doc['reference_speed_mps']:g} m/s, "
                 "dots nonlinear, dashed envelope (no lift, worst nose phase)", fontsize=9)
    ax.set_xlim(freqs[0], freqs[-1])
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig
