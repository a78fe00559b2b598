"""Design-variant study: inertia disks x aircraft landing mass on the dry landing, stopping distance
plotted. Each case is an ordinary run; `--duration` cuts them short (the tests use 5.5 s).

    python examples/design_variant_study.py --out runs/variant-study
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import elisa_twin as et  # noqa: E402


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--disks", default="4,6", help="inertia-disk counts")
    p.add_argument("--mass-factors", default="1.0,1.15", help="aircraft landing-mass factors")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per case (default: whole landing)")
    p.add_argument("--out", default="runs/variant-study")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in (int(x) for x in a.disks.split(",")):
        distances = []
        factors = [float(x) for x in a.mass_factors.split(",")]
        for f in factors:
            r = et.run("landing-dry-55", duration=a.duration, progress=False,
                       set={"inertia_disks.count": n, "scenario.aircraft_model.mass_factor": f})
            distances.append(r.summary.get("stopping_distance_m", float("nan")))
            print(f"{n} disks, mass x{f:.2f}: stopping distance {distances[-1]:.1f} m, "
                  f"peak tire force {r.summary['peak_tire_force_n'] / 1e3:.1f} kN")
        ax.plot(factors, distances, "o-", label=f"{n} disks")
    ax.set_xlabel("aircraft landing-mass factor [-]")
    ax.set_ylabel("stopping distance [m]")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "stopping_distance.png", dpi=110)
    print(f"wrote {out / 'stopping_distance.png'}")


if __name__ == "__main__":
    main()
