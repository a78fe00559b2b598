"""The numbers written in mjcf/rig.xml and tabled in mjcf/README.md are the baseline rig's
(elisa_twin/data/rigs/baseline.toml): a run rewrites them from the rig, but a reader of the model alone
sees these, so they must not drift from the rig file."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from elisa_twin.model.params import load_rig

MJCF = Path(__file__).resolve().parents[2] / "mjcf"


@pytest.fixture(scope="module")
def rig():
    return load_rig("baseline")


@pytest.fixture(scope="module")
def model():
    return ET.parse(MJCF / "rig.xml").getroot()


def _body_mass(model, name):
    return float(model.find(f".//body[@name='{name}']/inertial").get("mass"))


def _joint(model, name, attr):
    return float(model.find(f".//joint[@name='{name}']").get(attr))


def cases(rig):
    hla, pl = rig.hla, rig.platform
    return [  # (README row label, rig.xml value, baseline value, how the README writes it)
        ("HLA cylinder", ("body", "hla_cylinder"), hla.cylinder_mass, "kg"),
        ("HLA cylinder", ("joint", "cylinder_mount", "stiffness"), hla.cylinder_attachment_stiffness, "k"),
        ("HLA cylinder", ("joint", "cylinder_mount", "damping"), hla.cylinder_attachment_damping, "c"),
        ("HLA rod", ("body", "hla_rod"), hla.rod_mass, "kg"),
        ("HLA rod", ("tendon", "rod_attachment", "stiffness"), hla.rod_attachment_stiffness, "k"),
        ("HLA rod", ("tendon", "rod_attachment", "damping"), hla.rod_attachment_damping, "c"),
        ("platform", ("body", "platform"), pl.mass, "kg"),
        ("platform", ("joint", "platform_slide", "frictionloss"), pl.guide_friction, None),
        ("platform", ("joint", "platform_slide", "damping"), pl.guide_damping, None),
        ("leg", ("body", "leg"), rig.leg.mass, "kg"),
        ("leg", ("joint", "leg_mount", "stiffness"), rig.leg.mount_stiffness, "k"),
        ("leg", ("joint", "leg_mount", "damping"), rig.leg.mount_damping, "c"),
        ("axle", ("body", "axle"), rig.shock_absorber.axle_mass, "kg"),
        ("wheel", ("body", "wheel"), rig.wheel.mass, "kg"),
        ("wheel", ("joint", "wheel_spin", "damping"), rig.wheel.bearing_damping, None),
        ("drum", ("body", "drum"), rig.drum.mass, "kg"),
        ("drum", ("joint", "drum_spin", "damping"), rig.drum.bearing_damping, None),
    ]


def _xml_value(model, where):
    if where[0] == "body":
        return _body_mass(model, where[1])
    if where[0] == "joint":
        return _joint(model, where[1], where[2])
    return float(model.find(f".//fixed[@name='{where[1]}']").get(where[2]))


def _readme_row(label):
    for line in (MJCF / "README.md").read_text().splitlines():
        if line.startswith(f"| {label} |"):
            return line
    raise AssertionError(f"mjcf/README.md has no row '{label}'")


def _numbers(text):
    return [float(x) for x in re.findall(r"(?<![\w.])(\d+(?:\.\d+)?(?:e\d+)?)", text.replace("e+", "e"))]


def test_rig_xml_writes_the_baseline_values(rig, model):
    for label, where, value, _ in cases(rig):
        assert _xml_value(model, where) == pytest.approx(value, rel=1e-9), (label, where)


def test_the_readme_tables_the_baseline_values(rig):
    for label, where, value, how in cases(rig):
        row = _readme_row(label).split("|")[3]                 # the "value (baseline)" cell
        if how == "kg":
            assert f"{value:g} kg" in row, (label, value, row)
        elif how is not None:
            assert any(n == pytest.approx(value, rel=1e-9) for n in _numbers(row)), (label, where, value, row)
