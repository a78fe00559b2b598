"""A run's inputs: the scenario (by name, path or a run's params.resolved.toml), its rig, the overrides."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from elisa_twin.errors import UserError
from elisa_twin.model.params import Rig, load_rig, params_sha256, read_toml, resolved_document, validate
from elisa_twin.model.paths import SCENARIOS_DIR, resolve_data_file
from elisa_twin.model.scenario import Scenario, load_scenario


def parse_set(items: list[str]) -> dict[str, Any]:
    """`KEY=VALUE` pairs; VALUE is read as a TOML value when it is one (1e5, true), else a string."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UserError(f"expected KEY=VALUE, got {item!r}", file="--set")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except (ValueError, RecursionError):  # TOMLDecodeError, 4300+ digits, nested too deeply
            value = text.strip()
        out[key] = value
    return out


@dataclass
class Inputs:
    rig: Rig
    scenario: Scenario
    source: str
    resolved: dict

    @property
    def sha256(self) -> str:
        return params_sha256(self.resolved)


def _drop_none(doc):
    if isinstance(doc, dict):
        return {k: _drop_none(v) for k, v in doc.items() if v is not None}
    if isinstance(doc, list):
        return [_drop_none(v) for v in doc]
    return doc


def resolve_inputs(scenario_ref: str | Path, sets: dict[str, Any] | None = None) -> Inputs:
    """Scenario by name or path (or a run's params.resolved.toml), its rig, the overrides."""
    sets = dict(sets or {})
    scenario_sets = {k[len("scenario."):]: v for k, v in sets.items() if k.startswith("scenario.")}
    rig_sets = {k: v for k, v in sets.items() if not k.startswith("scenario.")}
    path = resolve_data_file(scenario_ref, SCENARIOS_DIR, "scenario")
    doc = read_toml(path)
    if isinstance(doc.get("scenario"), dict) and isinstance(doc.get("rig"), dict):
        # a run's params.resolved.toml: the rig is embedded, repeat it exactly
        sc_doc, rig_doc = doc["scenario"], doc["rig"]
        from elisa_twin.model.params import set_dotted
        for key, value in scenario_sets.items():
            set_dotted(sc_doc, key, value, source="--set")
        for key, value in rig_sets.items():
            set_dotted(rig_doc, key, value, source="--set")
        scenario = validate(Scenario, sc_doc, f"{path} [scenario]")
        rig = validate(Rig, rig_doc, f"{path} [rig]")
    else:
        scenario, _ = load_scenario(path, scenario_sets)
        overrides = {**scenario.set, **rig_sets}
        rig = load_rig(scenario.rig, overrides)
    resolved = _drop_none({"scenario": resolved_document(scenario), "rig": resolved_document(rig)})
    return Inputs(rig=rig, scenario=scenario, source=str(path), resolved=resolved)
