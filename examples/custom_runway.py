"""A custom runway from a CSV profile (distance_m, elevation_m): a runway file that names it, and the
dry landing run over it. Here the profile is a generated 15 mm, 25 m long dip.

    python examples/custom_runway.py --out runs/custom-runway
"""

import argparse
from pathlib import Path

import numpy as np

import elisa_twin as et
from elisa_twin.command.runway import write_profile_csv


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--out", default="runs/custom-runway")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    s = np.arange(0.0, 400.0, 0.25)                                  # m along the runway
    dip = np.where((s > 60) & (s < 85), -0.0075 * (1 - np.cos(2 * np.pi * (s - 60) / 25)), 0.0)
    write_profile_csv(out / "profile.csv", s, dip)
    (out / "runway.toml").write_text(
        'description = "a 15 mm deep, 25 m long 1-cosine dip at 60 m (examples/custom_runway.py)"\n\n'
        '[[elements]]\nkind = "measured"\nfile = "profile.csv"   # relative to this file\nstart = "0 m"\n')
    r = et.run("landing-dry-55", duration=a.duration, progress=False,
               set={"scenario.aircraft_model.runway": str((out / "runway.toml").resolve()),
                    "scenario.aircraft_model.runway_elements": []})   # the file, no inline elements
    print(r)
    r.plot(["force_cmd", "load_cell_force", "tire_force"]).savefig(out / "forces.png", dpi=110)
    print(f"wrote {out / 'forces.png'}")


if __name__ == "__main__":
    main()
