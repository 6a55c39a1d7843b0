"""Every built-in kind declares its own keys once, as ``Params``: described, with units, checked."""

import re

import pytest
from conftest import SCENARIOS

import armrl
from armrl.control.basis import BASES, PolynomialBasis
from armrl.control.reference import REFERENCES
from armrl.core.errors import ScenarioError
from armrl.core.schema import Section
from armrl.plant.disturbance import DISTURBANCES

TRACK = armrl.scenario.files.parse_file(SCENARIOS / "track.toml", {"robot": "paper_arm"})

#: Each built-in kind's keys and their units ("": a value without one: a share, a flag, a file).
UNITS = {
    ("reference", "sinusoid"): {"amplitude": "rad", "amplitude_fraction": "", "frequency":
        "rad/s", "phase": "rad", "offset": "rad", "offset_fraction": ""},
    ("reference", "step"): {"value": "rad"},
    ("reference", "custom"): {"trajectory": "", "exosystem": ""},
    ("reference", "waypoints"): {"points": "rad", "points_fraction": "", "hold": "s",
        "repeat": "", "velocity_fraction": "", "acceleration": "rad/s²", "jerk": "rad/s³"},
    ("reference", "file"): {"path": "", "columns": "", "smoothing": "rad", "loop": ""},
    ("reference", "cartesian"): {"shape": "", "orientation": "", "start": "rad", "center": "m",
        "radius": "m", "normal": "1", "period": "s", "phase": "rad", "points": "m",
        "speed": "m/s", "acceleration": "m/s²", "jerk": "m/s³", "path": ""},
    ("disturbance", "sinusoid"): {"amplitude": "N m", "amplitude_effort_fraction": "",
        "frequency": "rad/s", "phase": "rad", "offset": "N m", "offset_effort_fraction": ""},
    ("disturbance", "random"): {"low": "N m", "high": "N m", "low_effort_fraction": "",
        "high_effort_fraction": "", "hold": "s"},
    ("disturbance", "custom"): {"function": ""},
    ("disturbance", "none"): {},
    ("disturbance", "sum"): {"parts": ""},
    ("basis", "paper"): {},
    ("basis", "quadratic"): {},
    ("basis", "inertia"): {},
    ("basis", "polynomial"): {"terms": "", "monomials": ""},
}  # fmt: skip
REGISTRIES = {"reference": REFERENCES, "disturbance": DISTURBANCES, "basis": BASES}
KINDS = [(what, kind) for what, registry in REGISTRIES.items() for kind in registry.names()]
SECTIONS = {"reference": "reference", "disturbance": "disturbance", "basis": "learning.basis"}


def _params(what: str, kind: str) -> type[Section]:
    params = getattr(REGISTRIES[what][kind], "Params", None)
    assert isinstance(params, type) and issubclass(params, Section), f"{what} {kind}: no Params"
    return params


def _schema_of(params: type[Section]) -> dict:
    return params.model_json_schema().get("properties", {})


def test_every_built_in_kind_is_listed_here():
    assert sorted(KINDS) == sorted(UNITS)


@pytest.mark.parametrize("what, kind", KINDS)
def test_a_kinds_keys_are_its_params_each_described_with_its_unit(what, kind):
    params = _params(what, kind)
    units = {name: (field.json_schema_extra or {}).get("unit", "")
             for name, field in params.model_fields.items()}  # fmt: skip
    assert units == UNITS[what, kind]
    for name, field in params.model_fields.items():
        assert field.description and len(field.description) > 3, f"{kind}.{name}: no description"
    schema = _schema_of(params)  # the JSON Schema an editor reads: every key, its description
    assert set(schema) == set(params.model_fields)
    assert all(entry.get("description") for entry in schema.values())


def test_the_monomials_family_is_a_section_of_its_own():
    family = PolynomialBasis.Monomials
    assert issubclass(family, Section) and set(family.model_fields) == {"of", "degrees", "times"}
    assert all(field.description for field in family.model_fields.values())


def _refusal(what: str, table: dict) -> str:
    if what == "basis":
        tables = {**TRACK, "learning": {**TRACK["learning"], "basis": table}}
    else:
        tables = {**TRACK, what: table}
    with pytest.raises(ScenarioError) as err:
        armrl.scenario_from_dict({**tables, "duration": 1.0})
    return str(err.value)


@pytest.mark.parametrize("what, kind", KINDS)
def test_a_typo_in_a_kinds_table_is_refused_naming_its_keys(what, kind):
    message = _refusal(what, {"kind": kind, "frequncy": 1.0})
    found = re.search(rf"{SECTIONS[what]}\.frequncy: unknown key; known keys here are: (.*)$",
                      message)  # fmt: skip
    assert found, message
    known = {k for k in found[1].split(", ") if k}
    assert set(_params(what, kind).model_fields) <= known
    assert known - set(_params(what, kind).model_fields) <= {"kind", "blend", "frame"}


def test_a_typo_in_a_family_of_monomials_names_its_keys():
    message = _refusal("basis", {"monomials": {"of": ["e"], "degre": [2]}})
    assert message.endswith(
        "learning.basis.monomials.degre: unknown key; known keys here are: degrees, of, times"
    )


EXCLUSIONS = [
    (what, kind, name, other)
    for what, kind in KINDS
    for name, field in getattr(REGISTRIES[what][kind], "Params", Section).model_fields.items()
    for other in (field.json_schema_extra or {}).get("excludes", ())
]


def test_the_alternatives_of_the_kinds_are_declared():
    assert {(kind, name, other) for _, kind, name, other in EXCLUSIONS} == {
        ("sinusoid", "amplitude_fraction", "amplitude"),
        ("sinusoid", "offset_fraction", "offset"),
        ("waypoints", "points_fraction", "points"),
        ("sinusoid", "amplitude_effort_fraction", "amplitude"),
        ("sinusoid", "offset_effort_fraction", "offset"),
        ("random", "low_effort_fraction", "low"),
        ("random", "high_effort_fraction", "high"),
    }


@pytest.mark.parametrize("what, kind, name, other", EXCLUSIONS)
def test_a_key_given_with_one_it_excludes_is_refused(what, kind, name, other):
    message = _refusal(what, {"kind": kind, name: 0.5, other: 0.5})
    assert message.endswith(f"{SECTIONS[what]}.{name}: give {name} or {other}, not both")


@pytest.mark.parametrize(
    "table, message",
    [
        ({"amplitude": "a", "frequency": 1.0},
         "reference.amplitude: must be a number or a list of numbers, got str 'a'"),
        ({"amplitude": [0.1, "a"], "frequency": 1.0},
         "reference.amplitude: must be a number or a list of numbers, got list [0.1, 'a']"),
        ({"amplitude_fraction": [0.5, 1.5], "frequency": 1.0},
         "reference.amplitude_fraction: every entry must be <= 1, got [0.5, 1.5]"),
        ({"amplitude": 0.1}, "reference.frequency: is required"),
        ({"frequency": 1.0}, "reference.amplitude: is required for a sinusoid"),
        ({"kind": "waypoints", "points": [[0.1, 0.2]], "repeat": -1},
         "reference.repeat: must be >= 0, got -1"),
        ({"kind": "waypoints", "points": [[0.1, 0.2]], "velocity_fraction": 2},
         "reference.velocity_fraction: must be <= 1, got 2"),
        ({"kind": "cartesian", "shape": "square"},
         "reference.shape: must be one of circle, line, polyline, poses; got 'square'"),
        ({"kind": "cartesian", "shape": "line", "points": [[0.1, 0.2]], "speed": 0.1},
         "reference.points: entry 0 must have at least 3 entries, got 2: [0.1, 0.2]"),
        ({"kind": "custom", "trajectory": "sin"}, "reference.trajectory: must be a callable"),
    ],
)  # fmt: skip
def test_a_bad_value_is_named_with_what_it_may_be(table, message):
    assert message in _refusal("reference", {"kind": "sinusoid", **table})


def test_a_python_scenario_may_give_arrays():
    np = pytest.importorskip("numpy")
    table = {"amplitude": np.array([0.1, 0.2]), "frequency": np.float64(1.0), "phase": np.int64(0)}
    sc = armrl.scenario_from_dict({**TRACK, "duration": 1.0, "reference": table})
    assert sc.reference.params["amplitude"].tolist() == [0.1, 0.2]
    assert sc.reference.params["phase"].tolist() == [0.0, 0.0]
