"""One schema for the scenario: its models give the parsing, the defaults and the JSON Schema."""

import copy
import dataclasses
import json
import re
import sys
import tomllib

import jsonschema
import pytest
from conftest import ROOT, SCENARIOS, cli_in_process

import armrl
from armrl.control.reference import ReferenceShared
from armrl.core.errors import ScenarioError
from armrl.core.kinds import Registry
from armrl.core.schema import Section, exclusions, key, number, parse
from armrl.plant.faults import FaultKeys, FaultSpec
from armrl.plant.sensors import SensorKeys, SensorSpec
from armrl.scenario import files, specs
from armrl.scenario.json_schema import scenario_schema
from armrl.scenario.models import SECTIONS, Controller, Learning

sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import scenario_reference as ref

SHIPPED = sorted(SCENARIOS.rglob("*.toml"))
TRACK = SCENARIOS / "track.toml"


@pytest.fixture(scope="module")
def validator():
    schema = scenario_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _errors(validator, data) -> list[str]:
    return [e.message for e in validator.iter_errors(data)]


def test_armrl_schema_prints_the_json_schema():
    done = cli_in_process("schema")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == scenario_schema()


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(SCENARIOS)) for p in SHIPPED])
def test_every_shipped_scenario_validates_as_written_and_merged(validator, path):
    assert len(SHIPPED) >= 10
    written = tomllib.loads(path.read_text(encoding="utf-8"))
    assert _errors(validator, written) == []
    merged = files.parse_file(path)  # what it extends merged in, the paths made absolute
    assert "extends" not in merged and _errors(validator, merged) == []


TYPOS = [
    ("seed = 0", "seeds = 0", "seeds: unknown key"),
    ("[simulation]", "[simulation]\ndtt = 0.001", "simulation.dtt: unknown key"),
    ("[learning]", "[learning]\nkcc = 1.0", "learning.kcc: unknown key"),
    ("[controller]", "[controller]\nwatchdog_limit = 1.0", "controller.watchdog_limit: unknown"),
]


@pytest.mark.parametrize("old, new, needle", TYPOS, ids=[t[2].split(":")[0] for t in TYPOS])
def test_a_typo_is_refused_by_the_schema_and_by_armrl_run(validator, tmp_path, old, new, needle):
    text = TRACK.read_text(encoding="utf-8")
    assert old in text
    scenario = tmp_path / "typo.toml"
    scenario.write_text(text.replace(old, new, 1), encoding="utf-8")
    assert any(
        "was unexpected" in m for m in _errors(validator, tomllib.loads(scenario.read_text()))
    )
    out = tmp_path / "out"
    done = cli_in_process("run", str(scenario), "--out", str(out), "--no-figures", "--no-html")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "known keys here are" in lines[0], lines
    assert not out.exists()


def test_a_schema_line_at_the_top_of_a_file_is_read_past(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(f"#:schema ./scenario.schema.json\nextends = '{TRACK}'\nduration = 0.5\n")
    assert armrl.load_scenario(scenario).duration == 0.5


def test_a_file_that_extends_may_leave_out_what_its_base_states(validator):
    child = {"extends": "track.toml", "learning": {"kc": 5.0}, "cost": {"R": 0.1}}
    assert _errors(validator, child) == []
    assert _errors(validator, {**child, "learning": {"kcc": 5.0}})  # but not misspell it
    assert _errors(validator, {**child, "cost": {"R": 0.1, "R_bandwidth": 1.0}})  # nor give two
    complete = {k: v for k, v in tomllib.loads(TRACK.read_text()).items()}
    assert _errors(validator, complete) == []
    for required in ("robot", "duration", "reference"):
        left = {k: v for k, v in complete.items() if k != required}
        assert any(f"'{required}' is a required property" in m for m in _errors(validator, left))
    learning = {k: v for k, v in complete["learning"].items() if k != "kc"}
    assert _errors(validator, {**complete, "learning": learning})


def _pairs():
    for section, model in SECTIONS.items():
        for name, other, why in exclusions(model):
            yield pytest.param(section, model, name, other, why, id=f"{section}.{name}-{other}")


SAMPLES = {"gains": "auto", "gain_schedule": True, "q_range_fraction": [0.2, 0.8],
           "q_range": [-1.0, 1.0]}  # fmt: skip


@pytest.mark.parametrize("section, model, name, other, why", list(_pairs()))
def test_each_exclusion_is_refused_by_the_schema_and_the_parsing(
    validator, section, model, name, other, why
):
    assert len(list(_pairs())) >= 15
    table = {k: SAMPLES.get(k, 1.0) for k in (name, other)}
    with pytest.raises(ScenarioError, match=f"^<t>: {section}.{name}: ") as err:
        parse(model, table, "<t>", section)
    assert (why or f"give {name} or {other}, not both") in str(err.value)
    errors = validator.iter_errors({"extends": "base.toml", section: table})
    assert any(e.validator == "not" for e in errors)


def test_a_kind_with_params_composes_its_schema_and_its_table():
    kinds = Registry("test kind")

    @kinds.register
    class Ramp:
        kind = "ramp"

        class Params(Section):
            """A ramp's keys.

            It climbs at `rate`.
            """

            rate: number(gt=0) = key(1.0, unit="1/s", doc="how fast it climbs")
            until: number(ge=0) = key(doc="when it stops", unit="s")

        @classmethod
        def read(cls, rd, where, table, robot):
            return dict(parse(cls.Params, table, rd.source, where))

    @kinds.register
    class Open:
        kind = "open"

        @classmethod
        def read(cls, rd, where, table, robot):
            return dict(table)

    assert kinds.params("ramp") is Ramp.Params and kinds.params("open") is None
    check = jsonschema.Draft202012Validator(kinds.schema(ReferenceShared, default="ramp"))
    assert list(check.iter_errors({"until": 1.0, "blend": 0.5})) == []  # the default kind
    assert list(check.iter_errors({"kind": "ramp", "rate": 2.0, "until": 1.0})) == []
    assert list(check.iter_errors({"kind": "ramp", "ratee": 2.0, "until": 1.0}))  # a typo
    assert list(check.iter_errors({"kind": "ramp", "rate": -1.0, "until": 1.0}))  # a bound
    assert list(check.iter_errors({"kind": "ramp"}))  # until is required
    assert list(check.iter_errors({"kind": "open", "anything": [1, 2]})) == []  # an open table
    assert list(check.iter_errors({"kind": "nope"}))
    partial = jsonschema.Draft202012Validator(kinds.schema(ReferenceShared, "ramp", False))
    assert list(partial.iter_errors({"kind": "ramp"})) == []  # an extending file's table
    keys = ref._kind_tables("t", kinds, ReferenceShared)[0][2]
    rows = {key: ref.row(model, key) for key, model in keys}
    assert set(rows) == {"kind", "blend", "frame", "rate", "until"}
    assert rows["rate"][1:5] == ["number", "> 0", "1/s", "1"]
    assert rows["until"][4] == "required"


def test_the_specs_take_their_defaults_from_the_models():
    for spec, model, resolved in (
        (SensorSpec, SensorKeys, {"velocity_cutoff": None}),
        (FaultSpec, FaultKeys, {}),
        (specs.SimulationSpec, SECTIONS["simulation"], {}),
        (specs.ProbeSpec, SECTIONS["probe"], {"frequencies": ()}),
        (specs.UncertaintySpec, SECTIONS["uncertainty"], {}),
    ):
        made = spec()
        for field in dataclasses.fields(spec):
            expected = resolved.get(field.name, model.model_fields[field.name].default)
            assert getattr(made, field.name) == expected, (spec.__name__, field.name)
    learning = {f.name: f.default for f in dataclasses.fields(specs.LearningSpec)}
    assert learning["extrapolation_points"] == learning["extrapolation_batch"] == 30
    assert learning["extrapolation_range"] == tuple(Learning.model_fields["extrapolation_range"]
                                                    .default)  # fmt: skip
    controller = {f.name: f.default for f in dataclasses.fields(specs.ControllerSpec)}
    assert controller["watchdog_weight_limit"] == Controller.model_fields[
        "watchdog_weight_limit"].default == 1e8  # fmt: skip


def test_the_controllers_config_takes_its_batch_from_the_scenario_and_states_none_itself():
    from armrl.control.controller_config import ControllerConfig

    batch = {f.name: f for f in dataclasses.fields(ControllerConfig)}["batch"]
    assert batch.default is dataclasses.MISSING  # the schema's extrapolation_batch, given
    table = armrl.load_scenario(SCENARIOS / "paper_case1.toml", duration=0.1).table
    learning = {**table["learning"], "extrapolation_batch": 7}
    scenario = armrl.scenario_from_dict({**table, "learning": learning})
    assert armrl.build_controller(scenario).config.batch == 7


def test_a_scenario_given_in_python_takes_arrays_and_tuples():
    import numpy as np

    table = copy.deepcopy(files.parse_file(TRACK, {"robot": "paper_arm", "duration": 1.0}))
    table["initial"] = {"q": np.array([0.1, -0.2]), "dq": (0.0, 0.0)}
    table["simulation"] = {**table.get("simulation", {}), "dt": np.float64(0.001)}
    sc = armrl.scenario_from_dict(table)
    np.testing.assert_array_equal(sc.initial.q, [0.1, -0.2])
    assert sc.simulation.dt == 0.001


@pytest.mark.parametrize(
    "section, table, needle",
    [
        ("simulation", {"dt": "0.001"}, "simulation.dt: must be a number, got str '0.001'"),
        ("simulation", {"dt": True}, "simulation.dt: must be a number, got bool True"),
        ("sensors", {"velocity_cutoff": "AUTO"}, 'must be a number or "auto", got str'),
        ("controller", {"lambda2": [1.0, -1.0]}, "controller.lambda2: every entry must be > 0"),
        ("learning", {"kc": 1.0}, "learning.nu: is required"),
        ("initial", {"q": "middle"}, 'one of "random", "reference", got str'),
    ],
)
def test_the_parsing_names_the_key_the_value_and_what_is_allowed(section, table, needle):
    model = {**SECTIONS, "sensors": SensorKeys}[section]
    with pytest.raises(ScenarioError) as err:
        parse(model, table, "<t>", section)
    assert needle in str(err.value) and len(str(err.value).splitlines()) == 1


def _without_learning(tmp_path):
    text = TRACK.read_text(encoding="utf-8")
    tables = tomllib.loads(text)
    kept = {k: v for k, v in tables.items() if k not in ("cost", "learning")}
    kept.update(duration=0.05, robot="paper_arm", lock=[])
    kept["initial"] = {"q": [0.1, -0.1], "dq": [0.0, 0.0]}
    return kept


def test_a_scenario_without_cost_and_learning_runs_a_controller_that_does_not_learn(tmp_path):
    import numpy as np
    import tomli_w

    from armrl.sim.simulate import simulate

    tables = _without_learning(tmp_path)
    sc = armrl.scenario_from_dict(tables)
    assert sc.learning is None and sc.Q is None and sc.R is None

    class Hold:
        """A PD controller of one's own: no cost, no learning."""

        def step(self, t, q, dq):
            return -200.0 * np.asarray(q) - 20.0 * np.asarray(dq)

    result = simulate(sc, controller=Hold())
    assert result.summary.learning is None and result.summary.cost_u is None
    assert result.t.size > 0 and np.all(np.isfinite(result.q))
    scenario = tmp_path / "hold.toml"
    scenario.write_text(tomli_w.dumps(tables), encoding="utf-8")
    out = tmp_path / "out"
    done = cli_in_process("run", str(scenario), "--out", str(out), "--no-figures", "--no-html")
    assert done.returncode == 2 and not out.exists()
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "learning: is required by armrl's controller" in lines[0], lines
    with pytest.raises(ScenarioError, match=r"cost: is required with \[learning\]"):
        armrl.scenario_from_dict({**tables, "learning": {"kc": 1.0}})


def _run_refuses(tmp_path, text: str, needle: str) -> None:
    scenario = tmp_path / "bad.toml"
    scenario.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    done = cli_in_process("run", str(scenario), "--out", str(out), "--no-figures", "--no-html")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and needle in lines[0], lines
    assert not out.exists()


PART = '[[disturbance.parts]]\nkind = "sinusoid"\n'
BAD_PARTS = [
    (PART + "amplitude = 1.0\nholdd = 0.5\n", "holdd", "parts[0].holdd: unknown key"),
    ("[[disturbance.parts]]\nkind = \"sinusoidd\"\n", "sinusoidd", "parts[0].kind"),
    (PART + "amplitude = 1.0\namplitude_effort_fraction = 0.1\n", "amplitude", "not both"),
    (PART + "amplitude = 1.0\n[[disturbance.parts]]\nkind = \"sum\"\n[[disturbance.parts.parts]]"
     "\nkind = \"random\"\nhigh = 1.0\nlow = -1.0\nhold = 0.5\nwhen = 1\n", "when", "when"),
]  # fmt: skip


@pytest.mark.parametrize("parts, key, needle", BAD_PARTS, ids=["typo", "kind", "two-forms", "sum"])
def test_a_bad_part_of_a_sum_is_refused_by_the_schema_and_by_armrl_run(
    validator, tmp_path, parts, key, needle
):
    text = f'extends = "{TRACK}"\n[disturbance]\nkind = "sum"\n{parts}'
    errors = list(validator.iter_errors(tomllib.loads(text)))
    assert errors and key in jsonschema.exceptions.best_match(errors).message
    _run_refuses(tmp_path, text, needle)
    good = tomllib.loads(TRACK.read_text())["disturbance"]
    assert _errors(validator, {"extends": "x.toml", "disturbance": good}) == []
    nested = {"kind": "sum", "parts": [good, {"kind": "none"}, {}]}  # a part may be a sum
    assert _errors(validator, {"extends": "x.toml", "disturbance": nested}) == []


def test_an_extending_file_may_change_a_key_of_its_bases_kind_without_restating_it(
    validator, tmp_path
):
    waypoints = SCENARIOS / "waypoints.toml"
    child = {"extends": str(waypoints), "reference": {"hold": 0.2}}
    assert _errors(validator, child) == []
    scenario = tmp_path / "child.toml"
    scenario.write_text(f'extends = "{waypoints}"\n[reference]\nhold = 0.2\n', encoding="utf-8")
    assert armrl.load_scenario(scenario).reference.params  # armrl reads it too
    assert _errors(validator, {**child, "reference": {"hold": 0.2, "blend": 0.1}}) == []
    assert _errors(validator, {**child, "disturbance": {"high_effort_fraction": 0.2}}) == []
    assert _errors(validator, {**child, "reference": {"holdd": 0.2}})  # no kind has it
    assert _errors(validator, {**child, "reference": {"kind": "sinusoid", "hold": 0.2}})
    assert _errors(validator, {**child, "learning": {"basis": {"degreez": 2}}})


TYPO_IN_A_KIND = [
    ("reference", {"kind": "waypoints", "points_fraction": [0.4, 0.6], "hlod": 0.5}, "hlod"),
    ("reference", {"amplitudee": 0.1}, "amplitudee"),  # the default kind
    ("disturbance", {"kind": "random", "high": 1.0, "low": -1.0, "hold": 0.5, "hi": 1}, "hi"),
    ("learning", {"basis": {"kind": "polynomial", "terms": ["q0"], "termz": []}}, "termz"),
]


@pytest.mark.parametrize("section, table, key", TYPO_IN_A_KIND, ids=[t[2] for t in TYPO_IN_A_KIND])
def test_the_schema_names_the_typo_in_a_kind_table(validator, section, table, key):
    complete = tomllib.loads(TRACK.read_text())
    for data in ({"extends": "x.toml", section: table}, {**complete, section: table}):
        if section == "learning":
            data[section] = {**complete["learning"], **table}
        errors = [e.message for e in validator.iter_errors(data)]  # what an editor lists
        assert any(f"('{key}' was unexpected)" in m for m in errors), errors
        assert not any("is not valid under any" in m for m in errors), errors
        best = jsonschema.exceptions.best_match(validator.iter_errors(data))
        assert f"('{key}' was unexpected)" in best.message


MISSING = [
    ("robot", "robot: is required: a URDF, xacro (with `name:=value` arguments) or MJCF path"),
    ("duration", "duration: is required: simulated time, at least one controller period [s]"),
    ("reference", "reference: is required: give a [reference] table (the reference)"),
    ("controller", "controller: is required: give a [controller] table (gains and the contr"),
]


@pytest.mark.parametrize("left_out, needle", MISSING, ids=[m[0] for m in MISSING])
def test_a_missing_key_is_told_with_what_to_give(left_out, needle):
    tables = {k: v for k, v in files.parse_file(TRACK).items() if k != left_out}
    with pytest.raises(ScenarioError) as err:
        armrl.scenario_from_dict(tables)
    assert needle in str(err.value) and len(str(err.value).splitlines()) == 1, str(err.value)
    nu = "learning.nu: is required: normalisation `ν` of (21)–(22)"
    with pytest.raises(ScenarioError, match=re.escape(nu)):
        parse(Learning, {"kc": 1.0}, "<t>", "learning")


@pytest.mark.parametrize("value", ["inf", "-inf", "[0.1, inf]"])
def test_an_infinite_number_is_refused_by_the_schema_and_by_armrl_run(validator, tmp_path, value):
    text = f'extends = "{TRACK}"\n[simulation]\ndt = {value}\n'
    if value.startswith("["):
        text = f'extends = "{TRACK}"\n[controller]\nlambda1 = {value}\n'
    assert _errors(validator, tomllib.loads(text))
    assert (
        _errors(validator, tomllib.loads(text.replace("-inf", "0.5").replace("inf", "0.5"))) == []
    )
    _run_refuses(tmp_path, text, "must be finite")
