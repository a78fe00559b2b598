"""Figures of the scenario runs behind R5-R7 (analogues of the paper's Fig. 14-18), matplotlib Figures
from `Run`s (api.py), drawn by `elisa-twin reproduce`:

- `landing_figure` (Fig. 14-15, R5): load-cell force against the force command, wheel and drum tip
  speeds, brake clamp force and command, the four EMA currents i_q, with the phase events marked;
- `irregular_figure` (Fig. 16-17, R6): force command against load-cell force over the run and zoomed
  into the drum-speed windows of R6 (around 22 m/s, the leg resonance, and 45-58 m/s), the drum tip
  speed with the windows shaded, and the tracking gain / lag of each window in the titles;
- `mass_variants_figure` (Fig. 18, R7): per aircraft-mass factor the force near 22 m/s, and the
  shortest reproducible pitch L_min(X0) of each mass's capability side by side.
"""

from __future__ import annotations

import numpy as np

EVENTS = ("touchdown", "braking", "standstill")


def _events(ax, run):
    for name in EVENTS:
        t = run.events.get(name)
        if t is not None:
            ax.axvline(t, color="0.5", ls=":", lw=0.8)


def landing_figure(run, title: str = "landing-dry-55 (paper Fig. 14-15)"):
    import matplotlib.pyplot as plt
    t = run["time"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    a = axes[0]
    a.plot(t, run["force_cmd"] / 1e3, lw=0.9, label="force command")
    a.plot(t, run["load_cell_force"] / 1e3, lw=0.9, label="load-cell force")
    a.set_ylabel("force [kN]")
    a = axes[1]
    a.plot(t, run["drum_tip_speed"], lw=0.9, label="drum tip speed")
    if "wheel_tip_speed" in run.signals.column_names:
        a.plot(t, run["wheel_tip_speed"], lw=0.9, label="wheel tip speed")
    a.set_ylabel("speed [m/s]")
    a = axes[2]
    if "clamp_force" in run.signals.column_names:
        a.plot(t, run["clamp_force"] / 1e3, lw=0.9, label="clamp force")
        a.plot(t, run["clamp_cmd"] / 1e3, lw=0.9, ls="--", label="clamp command")
        a.set_ylabel("brake clamp [kN]")
    else:
        a.plot(t, run["brake_torque"] / 1e3, lw=0.9, label="brake torque")
        a.set_ylabel("brake [kN m]")
    a = axes[3]
    for k in range(1, 5):
        name = f"ema{k}_iq"
        if name in run.signals.column_names:
            a.plot(t, run[name], lw=0.8, label=f"EMA {k} i_q")
    a.set_ylabel("EMA current [A]")
    a.set_xlabel("time [s]")
    for a in axes:
        _events(a, run)
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper right")
    axes[0].set_title(title + "; dotted: touchdown, braking, standstill", fontsize=10)
    fig.tight_layout()
    return fig


def _window_times(run, lo: float, hi: float) -> tuple[float, float] | None:
    """First and last loaded instants with the drum tip speed in [lo, hi]."""
    from .tracking import LOADED_PHASES
    t, v = run["time"], run["drum_tip_speed"]
    sel = (v >= lo) & (v <= hi) & np.isin(np.rint(run["phase"]).astype(int), LOADED_PHASES)
    if not sel.any():
        return None
    return float(t[sel][0]), float(t[sel][-1])


def _zoom(ax, run, lo, hi, label=""):
    w = _window_times(run, lo, hi)
    if w is None:
        ax.text(0.5, 0.5, f"never at {lo:g}-{hi:g} m/s", transform=ax.transAxes, ha="center")
        return
    t = run["time"]
    sel = (t >= w[0]) & (t <= w[1])
    ax.plot(t[sel], run["force_cmd"][sel] / 1e3, lw=1.0, label="force command")
    ax.plot(t[sel], run["load_cell_force"][sel] / 1e3, lw=1.0, label="load-cell force")
    g = run.tracking(lo, hi)
    ax.set_title(f"{label}{lo:g}-{hi:g} m/s: gain {g.gain_db:+.1f} dB, lag {g.phase_lag_deg:.0f} deg", fontsize=9)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [kN]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")


def irregular_figure(run, windows=((19.0, 25.0), (45.0, 58.0)), title: str = "irregular-5mm-10m-60 (paper Fig. 16-17)"):
    import matplotlib.pyplot as plt
    t = run["time"]
    fig = plt.figure(figsize=(12, 8.5))
    gs = fig.add_gridspec(3, len(windows))
    a = fig.add_subplot(gs[0, :])
    a.plot(t, run["force_cmd"] / 1e3, lw=0.7, label="force command")
    a.plot(t, run["load_cell_force"] / 1e3, lw=0.7, label="load-cell force")
    a.set_ylabel("force [kN]")
    a.set_title(title, fontsize=10)
    a.legend(fontsize=7, loc="upper right")
    a.grid(alpha=0.3)
    _events(a, run)
    b = fig.add_subplot(gs[1, :], sharex=a)
    b.plot(t, run["drum_tip_speed"], lw=0.9, color="k", label="drum tip speed")
    for k, (lo, hi) in enumerate(windows):
        w = _window_times(run, lo, hi)
        if w is not None:
            b.axvspan(*w, color=f"C{k + 2}", alpha=0.25, label=f"{lo:g}-{hi:g} m/s")
            a.axvspan(*w, color=f"C{k + 2}", alpha=0.12)
    b.set_ylabel("speed [m/s]")
    b.set_xlabel("time [s]")
    b.legend(fontsize=7, loc="upper right")
    b.grid(alpha=0.3)
    for k, (lo, hi) in enumerate(windows):
        _zoom(fig.add_subplot(gs[2, k]), run, lo, hi)
    fig.tight_layout()
    return fig


def mass_variants_figure(runs: dict, caps: dict, window=(19.0, 25.0)):
    """runs, caps: {mass factor: Run / capability document or None}."""
    import matplotlib.pyplot as plt
    factors = sorted(runs)
    fig = plt.figure(figsize=(5 * len(factors), 8))
    gs = fig.add_gridspec(2, len(factors))
    for k, f in enumerate(factors):
        ax = fig.add_subplot(gs[0, k])
        if runs[f] is None:
            ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")
        else:
            _zoom(ax, runs[f], *window, label=f"mass x{f:g}, ")
    ax = fig.add_subplot(gs[1, :])
    for k, f in enumerate(factors):
        d = caps.get(f)
        if d is None:
            continue
        lm = np.array([np.nan if v is None else v for v in d["min_pitch_m"]], float)
        ax.plot(np.array(d["x0_m"]) * 1e3, lm, ".-", color=f"C{k}", label=f"mass x{f:g}")
    ax.plot([6, 20], [10, 35.9], "r*", ms=10, label="paper (6 t)")
    ax.set_xlabel("irregularity amplitude X0 [mm]")
    ax.set_ylabel("shortest reproducible pitch L_min at 60 m/s [m]")
    ax.set_title("operating envelope by aircraft mass (same closed-loop capability, the heavier aircraft's demand)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("aircraft mass variants (paper Fig. 18, §3.4)")
    fig.tight_layout()
    return fig
