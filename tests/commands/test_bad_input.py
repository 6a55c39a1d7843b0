"""Malformed input, tried wholesale: one line naming what is wrong, exit code 2, nothing written."""

import math
import string
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_ARM, SCENARIOS, cli_in_process
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armrl
from armrl.core.errors import ScenarioError

BASE = (
    (SCENARIOS / "paper_case1.toml").read_text().replace('"../robots/paper_arm.urdf"', '"arm.urdf"')
)
URDF = PAPER_ARM.read_text()
LIMITED = {"arm.urdf": URDF.replace('effort="0"', 'effort="1000"')}  # the arm with 1000 N m drives


def _replace(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def urdf_case(old, new):
    return {"arm.urdf": _replace(URDF, old, new)}


def scenario_case(old, new):
    return {"s.toml": _replace(BASE, old, new)}


CONTROLLER = BASE[BASE.index("[controller]") : BASE.index("[learning]")]


def auto_case(controller, *edits):
    """The base scenario with its [controller] table replaced, and other edits."""
    text = _replace(BASE, CONTROLLER, controller + "\n\n")
    for old, new in edits:
        text = _replace(text, old, new)
    return {"s.toml": text}


JOINT2 = '<joint name="joint2" type="revolute">'
PAPER_BASIS = 'basis = "paper"                         # eq. (30)'


def basis_case(value: str):
    """The base scenario with ``basis = <value>`` (TOML)."""
    return scenario_case(PAPER_BASIS, f"basis = {value}")


#: A term that, evaluated, would create a file: parsed, it is refused.
CODE_TERM = "__import__('pathlib').Path('PWNED').touch()"

BASIS_CASES = [
    ("basis unknown symbol", basis_case('{ terms = ["e1*x3"] }'), "unknown symbol 'x3'"),
    ("basis joint out of range", basis_case('{ terms = ["e3^2"] }'), "unknown symbol 'e3'"),
    ("basis syntax error", basis_case('{ terms = ["e1*(s2"] }'), "syntax error"),
    ("basis function", basis_case('{ terms = ["e1*log(s1)"] }'), "function 'log' is not one of"),
    ("basis code", basis_case(f'{{ terms = ["{CODE_TERM}"] }}'), "is not allowed"),
    ("basis lambda", basis_case('{ terms = ["(lambda: e1)()"] }'), "is not allowed"),
    ("basis attribute", basis_case('{ terms = ["e1.real"] }'), "is not allowed"),
    ("basis zero term", basis_case('{ terms = ["e1^2", "s1 - s1"] }'), "identically zero"),
    (
        "basis dependent terms",
        basis_case('{ terms = ["e1^2", "s1*s2", "2*e1^2"] }'),
        "term '2*e1^2': is a linear combination",
    ),
    ("basis not vanishing", basis_case('{ terms = ["cos(q2)"] }'), "does not vanish at e = s = 0"),
    ("basis big exponent", basis_case('{ terms = ["e1^100"] }'), "exponent must be a whole"),
    ("basis terms not a list", basis_case('{ terms = "e1^2" }'), "must be a list of expressions"),
    ("basis term not a string", basis_case("{ terms = [1] }"), "must be a string"),
    ("basis empty", basis_case("{}"), "give terms"),
    ("basis unknown key", basis_case('{ terms = ["e1^2"], order = 2 }'), "basis.order: unknown"),
    (
        "basis monomials variable",
        basis_case('{ monomials = { of = ["x"], degrees = [2] } }'),
        "unknown variable 'x'",
    ),
    (
        "basis monomials degree",
        basis_case('{ monomials = { of = ["e"], degrees = [0] } }'),
        "'degrees' must be a list",
    ),
    ("basis kind", basis_case('"neural"'), "learning.basis: must be one of"),
]

CASES = [
    # URDF
    ("urdf not xml", {"arm.urdf": "robot: arm"}, "not well-formed XML"),
    ("urdf not a robot", {"arm.urdf": "<model/>"}, "expected <robot>"),
    (
        "urdf missing link",
        urdf_case('<child link="link2"/>', '<child link="link9"/>'),
        "child link 'link9', not defined",
    ),
    (
        "urdf missing parent",
        urdf_case('<parent link="link1"/>', '<parent link="nope"/>'),
        "parent link 'nope'",
    ),
    (
        "urdf floating base",
        urdf_case(
            '<joint name="world_to_base" type="fixed">',
            '<joint name="world_to_base" type="floating">',
        ),
        "joint 'world_to_base' has type 'floating'",
    ),
    (
        "urdf planar joint",
        urdf_case(JOINT2, '<joint name="joint2" type="planar">'),
        "joint 'joint2' has type 'planar'",
    ),
    (
        "urdf unknown joint type",
        urdf_case(JOINT2, '<joint name="joint2" type="ball">'),
        "joint 'joint2' has type 'ball'",
    ),
    (
        "urdf joint that moves nothing",
        urdf_case(
            '<mass value="1.25"/>\n      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" '
            'izz="0.2"/>',
            '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        ),
        "joint 'joint2' moves no mass",
    ),
    (
        "urdf negative mass",
        urdf_case('<mass value="0.5"/>', '<mass value="-0.5"/>'),
        "link 'link1' has mass -0.5",
    ),
    (
        "urdf non-PD inertia",
        urdf_case('iyy="0.2" iyz="0" izz="0.2"', 'iyy="-0.2" iyz="0" izz="0.2"'),
        "not positive semi-definite",
    ),
    ("urdf bad number", urdf_case('<mass value="1.25"/>', '<mass value="heavy"/>'), "not numbers"),
    (
        "urdf entity",
        {"arm.urdf": '<!DOCTYPE r [<!ENTITY e "x">]>' + URDF.split("?>", 1)[1]},
        "XML entities are not allowed",
    ),
    (
        "urdf missing file",
        {"s.toml": BASE.replace('"arm.urdf"', '"gone.urdf"')},
        "no such URDF file",
    ),
    (
        "urdf no joints",
        {"arm.urdf": "<robot name='a'><link name='l'/></robot>"},
        "no movable joints",
    ),
    # scenario
    ("toml malformed", {"s.toml": "duration = = 1"}, "not valid TOML"),
    (
        "auto gains and a stated gain",
        scenario_case("[controller]", '[controller]\ngains = "auto"'),
        'controller.lambda2: is designed by gains = "auto"',
    ),
    (
        "design option without auto",
        scenario_case("[controller]", "[controller]\ngain_margin = 2.0"),
        'controller.gain_margin: applies to gains = "auto" only',
    ),
    (
        "gain margin below 1",
        auto_case('[controller]\ngains = "auto"\ngain_margin = 0.5'),
        "controller.gain_margin: must be >= 1",
    ),
    (
        "no gains meet the effort limits",
        {
            **auto_case(
                '[controller]\ngains = "auto"',
                ("amplitude = [50.0, 50.0]", "amplitude = [5000.0, 50.0]"),
            ),
            **LIMITED,
        },
        "controller.gains: joint 'joint1' needs about",
    ),
    (
        "feedforward unknown",
        scenario_case("[controller]", '[controller]\nfeedforward = "perfect"'),
        "controller.feedforward: must be one of none, model",
    ),
    (
        "blend negative",
        scenario_case("offset = [0.0, 0.0]                     # [rad]", "blend = -1.0"),
        "reference.blend: must be >= 0",
    ),
    (
        "sum with a typo for parts",
        scenario_case(
            'kind = "sinusoid"\namplitude = [50.0, 50.0]', 'kind = "sum"\nx = [50.0, 50.0]'
        ),
        "disturbance.x: unknown key; known keys here are: kind, parts",
    ),
    (
        "effort fraction and value",
        scenario_case(
            "amplitude = [50.0, 50.0]", "amplitude = [50.0, 50.0]\namplitude_effort_fraction = 0.1"
        ),
        "disturbance.amplitude_effort_fraction: give amplitude_effort_fraction or amplitude",
    ),
    (
        "start fraction outside [0, 1]",
        scenario_case("q_range = [-1.0, 1.0]     # [rad]", "q_range_fraction = [-0.5, 0.5]"),
        "initial.q_range_fraction: must lie in [0, 1]",
    ),
    ("toml missing", {}, "no such scenario file"),
    ("unknown top key", scenario_case("seed = 0", "seeds = 0"), "seeds: unknown key"),
    ("unknown section key", scenario_case("nu = 1.0", "mu = 1.0"), "learning.mu: unknown key"),
    ("unknown section", scenario_case("[probe]", "[probes]"), "probes: unknown key"),
    (
        "wrong type",
        scenario_case("duration = 150.0", 'duration = "150"'),
        "duration: must be a number",
    ),
    (
        "wrong type in vector",
        scenario_case("lambda2 = [60.0, 35.0]", 'lambda2 = [60.0, "x"]'),
        "controller.lambda2",
    ),
    (
        "wrong shape",
        scenario_case("ks = [140.0, 20.0]", "ks = [140.0, 20.0, 5.0]"),
        "controller.ks: must have shape (2,)",
    ),
    (
        "wrong matrix shape",
        scenario_case("R = [[0.25, 0.0], [0.0, 0.25]]", "R = [[0.25, 0.0]]"),
        "cost.R: must have shape (2, 2)",
    ),
    (
        "Q not PD",
        scenario_case("[-4.0, 4.0, 4.0, 0.0]", "[-4.0, 4.0, -4.0, 0.0]"),
        "cost.Q: must be positive definite",
    ),
    (
        "R not PD",
        scenario_case("R = [[0.25, 0.0], [0.0, 0.25]]", "R = [[0.25, 0.0], [0.0, 0.0]]"),
        "cost.R: must be positive definite",
    ),
    (
        "lambda1 not PD",
        scenario_case(
            "lambda1 = [[15.6, 10.6], [10.6, 10.4]]", "lambda1 = [[1.0, 3.0], [3.0, 1.0]]"
        ),
        "controller.lambda1: must be positive definite",
    ),
    (
        "gamma0 not PD",
        scenario_case("gamma0 = [100.0, 300.0,", "gamma0 = [-100.0, 300.0,"),
        "learning.gamma0: must be positive definite",
    ),
    ("negative gain", scenario_case("kc = 800.0", "kc = -800.0"), "learning.kc: must be > 0"),
    (
        "reset_keep of 1",
        scenario_case("kc = 800.0", "kc = 800.0\nreset_keep = 1.0"),
        "learning.reset_keep: must be below 1, got 1",
    ),
    (
        "negative reset_keep",
        scenario_case("kc = 800.0", "kc = 800.0\nreset_keep = -0.1"),
        "learning.reset_keep: must be >= 0",
    ),
    (
        "zero gain",
        scenario_case("gamma1 = [5.0, 5.0]", "gamma1 = [5.0, 0.0]"),
        "controller.gamma1: every entry must be > 0",
    ),
    (
        "negative duration",
        scenario_case("duration = 150.0", "duration = -1.0"),
        "duration: must be > 0",
    ),
    ("zero duration", scenario_case("duration = 150.0", "duration = 0"), "duration: must be > 0"),
    ("negative dt", scenario_case("dt = 0.001", "dt = -0.001"), "simulation.dt: must be > 0"),
    ("zero dt", scenario_case("dt = 0.001", "dt = 0.0"), "simulation.dt: must be > 0"),
    (
        "rate not a divisor",
        scenario_case("controller_rate = 1000.0", "controller_rate = 700.0"),
        "must be a whole multiple of dt",
    ),
    (
        "log rate not a divisor",
        scenario_case("log_rate = 100.0", "log_rate = 300.0"),
        "simulation.log_rate: must divide",
    ),
    ("seed negative", scenario_case("seed = 0", "seed = -4"), "seed: must be >= 0"),
    ("seed too large", scenario_case("seed = 0", "seed = 99999999999"), "seed: must be <= "),
    ("seed not whole", scenario_case("seed = 0", "seed = 1.5"), "seed: must be a whole number"),
    ("bad mode", scenario_case('mode = "default"', 'mode = "fast"'), "mode: must be one of"),
    (
        "bad range",
        scenario_case("q_range = [-1.0, 1.0]", "q_range = [1.0, -1.0]"),
        "initial.q_range: must be [low, high]",
    ),
    ("extends loop", {"s.toml": 'extends = "s.toml"\n' + BASE}, "extends itself"),
    *BASIS_CASES,
    (
        "P and Q",
        scenario_case("R = [[0.25, 0.0], [0.0, 0.25]]", "R = [[0.25, 0.0], [0.0, 0.25]]\nP = 1.0"),
        "not both",
    ),
]
FLAG_CASES = [
    (["run", "{s}", "--seed", "x"], "invalid int value"),
    (["run", "{s}", "--duration", "-2"], "duration: must be > 0"),
    (["run", "{s}", "--mode", "turbo"], "invalid choice"),
    (["run", "{s}", "--frobnicate"], "unrecognized arguments"),
    (["run", "{s}", "--robot", "no_such_robot"], "not a known robot name"),
    (["sweep", "{s}", "--seeds", "9:3", "--out", "{out}"], "--seeds 9:3"),
    (["sweep", "{s}", "--seeds", "0:3", "--out", "{out}", "--workers", "0"], "--workers"),
    (["play", "{tmp}/nothing"], "not a run folder"),
    (["compare", "{s}", "--out", "{out}", "--duration", "-1"], "duration: must be > 0"),
    (["bench", "--steps", "0"], "--steps"),
    ([], "required: command"),
]


def _armrl(args, cwd):
    return cli_in_process(*args, cwd=cwd)


def _check_one_line(proc, needle, out):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert needle in lines[0], lines[0]
    assert "Traceback" not in proc.stderr
    assert not out.exists() and not list(out.parent.glob(f".{out.name}.partial-*"))


@pytest.mark.parametrize("name, files, needle", CASES, ids=[c[0] for c in CASES])
def test_malformed_file(tmp_path, name, files, needle):
    files = {"arm.urdf": URDF, "s.toml": BASE, **files} if files else {}
    for fname, text in files.items():
        (tmp_path / fname).write_text(text)
    out = tmp_path / "out"
    _check_one_line(_armrl(["run", "s.toml", "--out", str(out)], tmp_path), needle, out)


@pytest.mark.parametrize(
    "args, needle", FLAG_CASES, ids=[" ".join(c[0][:3]) or "none" for c in FLAG_CASES]
)
def test_bad_flags(tmp_path, args, needle):
    (tmp_path / "arm.urdf").write_text(URDF)
    (tmp_path / "s.toml").write_text(BASE)
    out = tmp_path / "out"
    args = [a.format(s="s.toml", out=out, tmp=tmp_path) for a in args]
    _check_one_line(_armrl(args, tmp_path), needle, out)


STIFF_WRIST = """<mujoco model="stiff_wrist">
  <worldbody>
    <body name="upper_arm">
      <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.001 0.0125 0.0125"/>
      <joint name="shoulder" axis="0 1 0" range="-2 2" damping="0.1"/>
      <body name="hand" pos="0.3 0 0">
        <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 2e-9 2e-9"/>
        <joint name="roll" axis="1 0 0" range="-3 3" damping="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="shoulder" ctrlrange="-20 20"/><motor joint="roll" ctrlrange="-2 2"/>
  </actuator>
</mujoco>
"""


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
def test_damping_too_stiff_to_integrate_is_refused_naming_the_joint(tmp_path, engine):
    # 0.1 N m s/rad on 1e-9 kg m² decays in 1e-8 s: 66 667 integration steps per 1 ms step,
    # where the run would otherwise crawl for hours without a word
    (tmp_path / "arm.xml").write_text(STIFF_WRIST)
    out = tmp_path / "out"
    args = ["run", str(SCENARIOS / "ground_truth.toml"), "--robot", "arm.xml", "--engine", engine]
    proc = _armrl([*args, "--duration", "1", "--out", str(out)], tmp_path)
    _check_one_line(proc, "plant: joint 'roll' has damping 0.1 N m s/rad on 1e-09 kg m^2", out)
    assert "give the joint armature" in proc.stderr


def test_mesh_outside_the_package_folders_is_refused(tmp_path):
    (tmp_path / "pkg").mkdir()
    urdf = URDF.replace(
        '<geometry><sphere radius="0.09"/></geometry>',
        '<geometry><mesh filename="../secret.stl"/></geometry>',
    )
    (tmp_path / "secret.stl").write_text("solid x\nendsolid x\n")
    (tmp_path / "pkg" / "arm.urdf").write_text(urdf)
    from armrl.viz.playback import PlaybackUnavailable, visual_model

    with pytest.raises(PlaybackUnavailable, match="outside the robot's package folders"):
        visual_model(armrl.load_robot(tmp_path / "pkg" / "arm.urdf"))


def test_a_value_with_a_newline_still_gets_one_line(tmp_path):
    with pytest.raises(ScenarioError) as info:
        armrl.load_scenario(SCENARIOS / "paper_case1.toml", mode="fast\nand more")
    assert "\n" not in str(info.value) and "fast\\nand more" in str(info.value)


# Property-based: the loader either returns a scenario or raises ScenarioError with one line.
VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(string.printable, max_size=8),
    st.lists(st.floats(-1e3, 1e3), max_size=5),
    st.lists(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=2), max_size=4),
    st.dictionaries(
        st.text(string.ascii_lowercase, min_size=1, max_size=5), st.integers(), max_size=2
    ),
)
KEYS = [
    ("duration",),
    ("seed",),
    ("mode",),
    ("simulation", "dt"),
    ("simulation", "controller_rate"),
    ("initial", "q"),
    ("reference", "amplitude"),
    ("reference", "kind"),
    ("disturbance", "kind"),
    ("cost", "Q"),
    ("cost", "R"),
    ("controller", "lambda1"),
    ("controller", "ks"),
    ("learning", "kc"),
    ("learning", "gamma0"),
    ("learning", "basis"),
    ("probe", "frequencies"),
    ("uncertainty", "mass_scale"),
    ("faults", "actuator_delay_steps"),
    ("faults", "nan_weight_time"),
    ("sensors", "encoder_counts"),
    ("sensors", "velocity"),
    ("sensors", "velocity_cutoff"),
    ("sensors", "jitter"),
    ("sensors", "missed_samples"),
    ("controller", "joint_limit_margin"),
    ("expect", "status"),
]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(KEYS), value=VALUES)
def test_loader_accepts_or_explains(key, value):
    import tomllib

    data = tomllib.loads(BASE.replace('"arm.urdf"', f'"{PAPER_ARM}"'))
    table = data
    for part in key[:-1]:
        table = table.setdefault(part, {})
    if value is None:
        table.pop(key[-1], None)
    else:
        table[key[-1]] = value
    try:
        scenario = armrl.scenario_from_dict(data, source="h.toml", base_dir=Path("."))
    except ScenarioError as exc:
        message = str(exc)
        assert message.startswith("h.toml: ") and "\n" not in message
        return
    assert scenario.n == 2 and scenario.duration > 0
    numbers = [v for v in _leaves(scenario.to_dict()) if isinstance(v, int | float)]
    assert numbers and all(math.isfinite(v) for v in numbers)
    assert np.all(np.linalg.eigvalsh(scenario.Q) > 0) and np.all(np.linalg.eigvalsh(scenario.R) > 0)


def _leaves(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _leaves(v)
    elif isinstance(value, list):
        for v in value:
            yield from _leaves(v)
    else:
        yield value


def test_a_term_that_would_run_code_is_parsed_not_run(tmp_path):
    (tmp_path / "arm.urdf").write_text(URDF)
    (tmp_path / "s.toml").write_text(basis_case(f'{{ terms = ["e1^2", "{CODE_TERM}"] }}')["s.toml"])
    out = tmp_path / "out"
    _check_one_line(_armrl(["run", "s.toml", "--out", str(out)], tmp_path), "not allowed", out)
    assert not (tmp_path / "PWNED").exists()
    assert len(BASIS_CASES) >= 10
