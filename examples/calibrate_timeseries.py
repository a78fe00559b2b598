"""Calibrate two rig keys to a "measured" time series (force command in, load-cell force out), here a
synthetic one made by the twin with known values and a load-cell noise, and check that the calibration
recovers them.

The measurement: `sine-5kN-2Hz` (the wheel on the stationary drum, 20 kN mean, +-5 kN at 2 Hz) on the
paper's control (rig paper-eq1), made with force_loop.k_i = 8e-5 1/(N s) and platform.mass = 380 kg, the
record kept every 5 ms from 1 s to 4 s with 20 N rms of Gaussian noise (seed 7) on the load cell. The
calibration replays the file's force command through the stepped twin (Twin.step, the `timeseries`
target) from the rig's own values (6.5e-5, 350 kg) and fits both by least squares, one residual per row
(tolerance 50 N).

    python examples/calibrate_timeseries.py --out runs/calibrate-timeseries
"""

import argparse
import csv
from pathlib import Path

import numpy as np

import elisa_twin as et

TRUTH = {"force_loop.k_i": 8e-5, "platform.mass": 380.0}            # 1/(N s), kg
NOISE_N, SEED = 20.0, 7                                            # load-cell noise, rms [N]
START, END, EVERY = 1.0, 4.0, 5                                    # s, s, rows of the 1 ms record

SPEC = """description = "K_I and platform mass from a measured sine run (examples/calibrate_timeseries.py)"
rig = "paper-eq1"

[free."force_loop.k_i"]
bounds = ["3e-5 1/(N*s)", "2e-4 1/(N*s)"]
scale = "log"
reason = "synthetic measurement, examples/calibrate_timeseries.py"

[free."platform.mass"]
bounds = ["250 kg", "450 kg"]

[[targets]]
name = "sine-run"
kind = "timeseries"
file = "measured_run.csv"
scenario = "sine-5kN-2Hz"
tolerance_n = 50.0
start = {start}

[method]
name = "least_squares"
max_evaluations = {budget}
diff_step = 0.01
"""


def measure(path: Path) -> None:
    """The "rig measurement": the twin at the true values, the load cell with noise."""
    run = et.run("sine-5kN-2Hz", rig="paper-eq1", set=TRUTH, duration=END, progress=False)
    s = {name: run.signals[name].to_numpy() for name in ("time", "force_cmd", "load_cell_force")}
    rows = slice(0, None, EVERY)
    noise = np.random.default_rng(SEED).normal(0.0, NOISE_N, s["time"][rows].size)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "force_cmd_n", "load_cell_n"])
        for t, f, lc in zip(s["time"][rows], s["force_cmd"][rows], s["load_cell_force"][rows] + noise):
            w.writerow([f"{t:.4f}", f"{f:.2f}", f"{lc:.2f}"])


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="runs/calibrate-timeseries")
    p.add_argument("--budget", type=int, default=40, help="evaluations at most")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    measure(out / "measured_run.csv")
    (out / "spec.toml").write_text(SPEC.format(budget=a.budget, start=START))
    result = et.calibrate(out / "spec.toml", out=out / "calibration", workers=a.workers, progress=False)
    for key, true in TRUTH.items():
        got = result["best"][key]
        print(f"{key}: calibrated {got:.6g}, true {true:.6g} ({(got - true) / true:+.2%}),"
              f" start {result['start'][key]:.6g}")
    print(f"{result['evaluations']} evaluations in {result['wall_time_s']:.1f} s, cost {result['start_cost']:.4g}"
          f" -> {result['best_cost']:.4g}; outputs in {out / 'calibration'}")
    return result


if __name__ == "__main__":
    main()
