"""Read a run's signals.parquet with pyarrow (and pandas or DuckDB when installed): the units are in
each column's metadata.

    elisa-twin run sine-5kN-2Hz --duration 2 --out runs/sine --no-rerun
    python examples/read_signals.py runs/sine
"""

import argparse
import importlib.util
from pathlib import Path

import pyarrow.compute as pc
import pyarrow.parquet as pq


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    a = p.parse_args(argv)
    path = Path(a.run_dir) / "signals.parquet"
    table = pq.read_table(path)
    units = {f.name: f.metadata[b"unit"].decode() for f in table.schema}
    print(f"{table.num_rows} rows x {table.num_columns} signals; force_hla in {units['force_hla']}")
    contact = pc.greater_equal(table["phase"], 2)                   # touchdown and after (loop.py: phase)
    peak = pc.max(pc.filter(table["force_hla"], contact)).as_py()
    print("the wheel never touched the drum" if peak is None else f"peak HLA force after touchdown: {peak:.0f} N")
    if importlib.util.find_spec("pandas"):
        df = table.to_pandas()
        print(df[["time", "force_cmd", "load_cell_force"]].describe().loc[["mean", "max"]])
    if importlib.util.find_spec("duckdb"):
        import duckdb
        print(duckdb.sql(f"SELECT max(tire_force) AS peak_tire_force_n FROM '{path}'").fetchall())


if __name__ == "__main__":
    main()
