"""Inputs and outputs: a run's resolved inputs, running a scenario, signals.parquet and summary.json,
the rerun recording."""
