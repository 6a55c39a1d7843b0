"""Hostile and malformed values of the newer inputs: one line, exit 2, nothing written, no code run.

Basis terms, ``[sensors]``, engines, xacro files, ``package://`` meshes, gain-design and watchdog
keys, durations and rates that no memory holds, NaN, infinities and wrong types.
"""

import json

import pytest
from conftest import SCENARIOS, cli_in_process, run_cli
from test_bad_input import (
    BASE,
    LIMITED,
    URDF,
    _check_one_line,
    auto_case,
    basis_case,
    scenario_case,
)

#: Marks a case's code: were it run, this file would exist afterwards.
PWNED = "PWNED"


def section(name: str, *lines: str) -> dict:
    """The base scenario with ``lines`` at the top of table ``[name]`` (added if missing)."""
    body = "\n".join(lines)
    if f"\n[{name}]\n" in BASE:
        return scenario_case(f"\n[{name}]\n", f"\n[{name}]\n{body}\n")
    return {"s.toml": BASE + f"\n[{name}]\n{body}\n"}


def top(old: str, new: str) -> dict:
    return scenario_case(old, new)


def auto(*lines: str) -> dict:
    return auto_case('[controller]\ngains = "auto"\n' + "\n".join(lines))


XACRO_HEAD = '<robot name="paper_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">'


def xacro(*lines: str, args: str = "") -> dict:
    """The paper arm as a xacro file with ``lines`` inside ``<robot>``, named by the scenario."""
    text = URDF.replace('<robot name="paper_arm">', XACRO_HEAD + "\n" + "\n".join(lines), 1)
    robot = "arm.urdf.xacro" + (f" {args}" if args else "")
    return {"arm.urdf.xacro": text, "s.toml": BASE.replace('"arm.urdf"', f'"{robot}"')}


RUN_CASES = [
    # basis terms: parsed node by node, never evaluated
    ("term null byte", basis_case('{ terms = ["e1\\u0000"] }'), "syntax error"),
    ("term conditional", basis_case('{ terms = ["e1 if s1 else s1"] }'), "is not allowed"),
    ("term subscript", basis_case('{ terms = ["[e1][0]"] }'), "is not allowed"),
    ("term f-string", basis_case("{ terms = [\"f'{e1}'\"] }"), "is not allowed"),
    ("term walrus", basis_case('{ terms = ["(x := e1)"] }'), "is not allowed"),
    ("term comprehension", basis_case('{ terms = ["[x for x in (e1,)]"] }'), "is not allowed"),
    ("term two arguments", basis_case('{ terms = ["sin(e1, s1)"] }'), "is not allowed"),
    ("term keyword", basis_case('{ terms = ["sin(x=e1)"] }'), "is not allowed"),
    ("term exec", basis_case("{ terms = [\"e1*exec('1')\"] }"), "function 'exec' is not one of"),
    ("term power tower", basis_case('{ terms = ["e1^12^12"] }'), "exponent must be a whole"),
    ("term negative power", basis_case('{ terms = ["e1^-1"] }'), "exponent must be a whole"),
    ("term zero divisor", basis_case('{ terms = ["e1/(s1 - s1)"] }'), "divides by zero"),
    ("term infinite literal", basis_case('{ terms = ["1e400*e1"] }'), "not a finite number"),
    (
        "term product overflows",
        basis_case('{ terms = ["e1^2", "e1*1e200*1e200"] }'),
        "term 'e1*1e200*1e200': is inf at a state of this robot (e, s and dqr in ±1, q in the "
        "joint ranges): its value overflows a double",
    ),  # not e1^2 "zero at every state", nor this one
    (
        "term overflows to nan",
        basis_case('{ terms = ["e1*1e200*1e200 - s1*1e200*1e200"] }'),
        "its value overflows a double",
    ),
    (
        "term exp overflows",
        basis_case('{ terms = ["e1^2", "s1*exp(1000*s1)"] }'),
        "term 's1*exp(1000*s1)': cannot be evaluated at a state of this robot",
    ),  # math's OverflowError, not a traceback
    (
        "term square root of a negative",
        basis_case('{ terms = ["e1^2", "s2*sqrt(e1)"] }'),
        "term 's2*sqrt(e1)': cannot be evaluated at a state of this robot",
    ),  # math's ValueError, not a traceback
    ("term boolean", basis_case('{ terms = ["True*e1"] }'), "is not allowed"),
    (
        "term deep nesting",
        basis_case(f'{{ terms = ["{"(" * 190}e1{")" * 190}"] }}'),
        "learning.gamma0: must have shape (1, 1)",
    ),  # parsed: a basis of one term  # fmt: skip
    ("term too long", basis_case(f'{{ terms = ["{"e1+" * 200}e1"] }}'), "at most 400 characters"),
    (
        "monomials of huge degree",
        basis_case('{ monomials = { of = ["e", "s", "q", "qr", "dqr"], degrees = [12] } }'),
        "terms; a basis has at most",
    ),
    (
        "monomials degrees not numbers",
        basis_case('{ monomials = { of = ["e"], degrees = ["2"] } }'),
        "'degrees' must be a list",
    ),  # fmt: skip
    (
        "monomials times",
        basis_case('{ monomials = { of = ["e"], degrees = [2], times = "Q" } }'),
        "'times' can only be",
    ),  # fmt: skip
    # [sensors]
    ("sensors not a table", top("seed = 0", "seed = 0\nsensors = 3"), "sensors: must be a table"),
    ("sensors unknown key", section("sensors", "noise = 1.0"), "sensors.noise: unknown key"),
    ("encoder counts negative", section("sensors", "encoder_counts = -1"), "must be >= 0"),
    (
        "encoder counts huge",
        section("sensors", "encoder_counts = 9000000000000000000"),
        "must be <= ",
    ),  # fmt: skip
    ("encoder counts fractional", section("sensors", "encoder_counts = 1.5"), "whole number"),
    ("encoder counts text", section("sensors", 'encoder_counts = "4096"'), "whole number"),
    ("velocity source", section("sensors", 'velocity = "magic"'), "sensors.velocity: must be"),
    ("velocity filter", section("sensors", 'velocity_filter = "kalman"'), "must be one of"),
    ("filter order 0", section("sensors", "velocity_filter_order = 0"), "must be >= 1"),
    ("filter order 9", section("sensors", "velocity_filter_order = 9"), "must be <= 4"),
    ("cutoff AUTO", section("sensors", 'velocity_cutoff = "AUTO"'), "must be a number"),
    ("cutoff nan", section("sensors", "velocity_cutoff = nan"), "must be finite"),
    ("cutoff inf", section("sensors", "velocity_cutoff = inf"), "must be finite"),
    ("cutoff negative", section("sensors", "velocity_cutoff = -5.0"), "must be > 0"),
    (
        "cutoff above Nyquist",
        section("sensors", 'velocity = "filtered"', "velocity_cutoff = 1e308"),
        'below half the controller rate (500 Hz), got 1e+308 Hz; lower it ("auto" chooses one at '
        "or below",
    ),  # fmt: skip
    ("jitter half", section("sensors", "jitter = 0.5"), "sensors.jitter: must be <= 0.49"),
    ("jitter negative", section("sensors", "jitter = -0.1"), "must be >= 0"),
    ("missed all", section("sensors", "missed_samples = 1.0"), "must be <= 0.5"),
    ("resolution inf", section("sensors", "linear_resolution = inf"), "must be finite"),
    # engines
    ("engine unknown", section("simulation", 'engine = "bullet"'), "simulation.engine: must be"),
    ("engine capitalised", section("simulation", 'engine = "MuJoCo"'), "must be one of"),
    ("engine number", section("simulation", "engine = 3"), "must be a string"),
    ("engine empty", section("simulation", 'engine = ""'), "must be one of"),
    # xacro
    ("xacro malformed", {**xacro(), "arm.urdf.xacro": "<robot"}, "xacro cannot compile it"),
    (
        "xacro missing include",
        xacro('<xacro:include filename="nope.xacro"/>'),
        "xacro cannot compile it",
    ),  # fmt: skip
    (
        "xacro include not xml",
        xacro('<xacro:include filename="/etc/hostname"/>'),
        "xacro cannot compile it",
    ),  # fmt: skip
    ("xacro unknown macro", xacro("<xacro:nosuch/>"), "xacro cannot compile it"),
    (
        "xacro recursive macro",
        xacro('<xacro:macro name="m" params=""><xacro:m/></xacro:macro>', "<xacro:m/>"),
        "xacro cannot compile it",
    ),  # fmt: skip
    ("xacro bad argument", xacro(args="length=1"), "is not a xacro argument name:=value"),
    (
        "xacro eval runs a program",
        xacro(
            f'<xacro:property name="p" value="exec(\'import os; os.system(&quot;touch '
            f"{PWNED}&quot;)', {{}})\"/>",
            '<link name="x$(eval ${p})"/>',
        ),
        "uses the builtin 'exec', which armrl does not evaluate",
    ),  # fmt: skip
    (
        "xacro eval opens a file",
        xacro(
            f"<xacro:property name=\"p\" value=\"open('{PWNED}', 'w')\"/>",
            '<link name="x$(eval ${p})"/>',
        ),
        "uses the builtin 'open'",
    ),  # fmt: skip
    (
        "xacro expression reaches a frame",
        xacro('<link name="${[g.gi_frame for g in [(x for x in [1])]]}"/>'),
        "uses the attribute 'gi_frame'",
    ),
    (
        "xacro expression builds a class",
        xacro('<link name="${python.type(1)}"/>'),
        "uses the attribute 'type'",
    ),
    (
        "xacro expression formats an attribute",
        xacro("<link name=\"${'a%s'.format(1)}\"/>"),
        "uses the attribute 'format'",
    ),
    (
        "xacro expression reaches globals by subscripts",
        xacro(
            "<xacro:property name=\"g\" value=\"${python['vars'](python['type'](python['vars']("
            "python['type'](xacro['load_yaml']))['__globals__']))['__get__'](python['vars']("
            "python['type'](xacro['load_yaml']))['__globals__'], xacro['load_yaml'])}\"/>",
            f"<xacro:property name=\"r\" value=\"${{python['vars'](g['os'])['system']("
            f"'touch {PWNED}')}}\"/>",
            '<link name="x${r}"/>',
        ),
        "uses the name 'python'",
    ),  # fmt: skip
    (
        "xacro python namespace",
        xacro("<link name=\"${'' if python['type'](1) else ''}\"/>"),
        "uses the name 'python'",
    ),  # fmt: skip
    (
        "xacro reads a file",
        xacro("<link name=\"${xacro.load_yaml('/etc/hostname')}\"/>"),
        "uses the attribute 'load_yaml'",
    ),  # fmt: skip
    ("xacro lambda", xacro('<link name="${(lambda: 1)()}"/>'), "which armrl does not evaluate"),
    # gain design and gains
    (
        "gains manual",
        auto().copy() | top("[controller]", '[controller]\ngains = "manual"'),
        "controller.gains: must be one of auto",
    ),  # fmt: skip
    ("gain margin inf", auto("gain_margin = inf"), "controller.gain_margin: must be finite"),
    ("gain margin nan", auto("gain_margin = nan"), "must be finite"),
    ("gain margin text", auto('gain_margin = "2"'), "must be a number"),
    ("model error negative", auto("model_error = -1.0"), "must be >= 0"),
    ("lambda1 max zero", auto("lambda1_max = 0.0"), "must be > 0"),
    ("gain schedule text", auto('gain_schedule = "yes"'), "must be true or false"),
    ("gain margin huge", auto("gain_margin = 1e308"), "controller.gains: "),
    ("zeta1 huge", {**auto("zeta1 = 1e308"), **LIMITED}, "controller.gains: "),
    (
        "rise bandwidth huge",
        top("ks = [140.0, 20.0]", "rise_bandwidth = 1e308"),
        "controller.rise_bandwidth: times the joints' inertias",
    ),  # fmt: skip
    (
        "gamma1 per inertia huge",
        top("gamma1 = [5.0, 5.0]", "gamma1_per_inertia = 1e308"),
        "controller.gamma1_per_inertia: times the joints' inertias",
    ),  # fmt: skip
    (
        "R bandwidth huge",
        top("R = [[0.25, 0.0], [0.0, 0.25]]", "R_bandwidth = 1e308"),
        "cost.R_bandwidth: times",
    ),  # fmt: skip
    (
        "effort fraction huge",
        top("amplitude = [50.0, 50.0]", "amplitude_effort_fraction = 1e308"),
        "disturbance.amplitude_effort_fraction: times the joints' efforts",
    ),  # fmt: skip
    (
        "lambda1 nan",
        top("[[15.6, 10.6], [10.6, 10.4]]", "[[nan, 10.6], [10.6, 10.4]]"),
        "must be finite",
    ),  # fmt: skip
    (
        "lambda1 huge",
        top("[[15.6, 10.6], [10.6, 10.4]]", "[[1e308, 0.0], [0.0, 1e308]]"),
        "controller.lambda1: every entry must be within ±1e+06",
    ),  # fmt: skip
    ("ks huge", top("ks = [140.0, 20.0]", "ks = [1e300, 20.0]"), "controller.ks: every entry"),
    # watchdog and joint limits
    ("watchdog text", section("controller", 'watchdog = "on"'), "must be true or false"),
    ("watchdog number", section("controller", "watchdog = 1"), "must be true or false"),
    ("weight limit zero", section("controller", "watchdog_weight_limit = 0.0"), "must be > 0"),
    ("weight limit negative", section("controller", "watchdog_weight_limit = -1.0"), "must be > 0"),
    ("weight limit inf", section("controller", "watchdog_weight_limit = inf"), "must be finite"),
    ("weight limit nan", section("controller", "watchdog_weight_limit = nan"), "must be finite"),
    ("weight limit text", section("controller", 'watchdog_weight_limit = "big"'), "a number"),
    ("weight limit huge", section("controller", "watchdog_weight_limit = 1e300"), "<= 1e+150"),
    ("limit margin half", section("controller", "joint_limit_margin = 0.5"), "must be <= 0.45"),
    ("limit margin negative", section("controller", "joint_limit_margin = -0.1"), "must be >= 0"),
    ("joint limits text", section("controller", 'joint_limits = "true"'), "true or false"),
    ("watchdog table", section("controller", "watchdog = { on = true }"), "true or false"),
    # durations, rates and what no memory holds
    ("duration nan", top("duration = 150.0", "duration = nan"), "duration: must be finite"),
    ("duration inf", top("duration = 150.0", "duration = inf"), "duration: must be finite"),
    ("duration -inf", top("duration = 150.0", "duration = -inf"), "duration: must be finite"),
    ("duration text", top("duration = 150.0", 'duration = "1e7"'), "must be a number"),
    ("duration boolean", top("duration = 150.0", "duration = true"), "must be a number"),
    ("duration list", top("duration = 150.0", "duration = [1.0]"), "must be a number"),
    (
        "duration 1e7",
        top("duration = 150.0", "duration = 1e7"),
        "GiB of memory, more than the",
    ),  # fmt: skip
    ("duration 1e300", top("duration = 150.0", "duration = 1e300"), "lower duration"),
    (
        "duration below a step",
        top("duration = 150.0", "duration = 0.0004"),
        "one controller period",
    ),
    ("duration 1e-300", top("duration = 150.0", "duration = 1e-300"), "one controller period"),
    (
        "rates of a GHz",
        top("dt = 0.001", "dt = 1e-9")
        | {
            "s.toml": top("dt = 0.001", "dt = 1e-9")["s.toml"]
            .replace("controller_rate = 1000.0", "controller_rate = 1e9")
            .replace("log_rate = 100.0", "log_rate = 1e9")
        },
        "simulation.controller_rate or simulation.log_rate",
    ),  # fmt: skip
    (
        "random disturbance of tiny hold",
        top(
            BASE[BASE.index("[disturbance]") : BASE.index("[cost]")],
            '[disturbance]\nkind = "random"\nlow = [-1.0, -1.0]\nhigh = [1.0, 1.0]\n'
            "hold = 1e-12\n\n",
        ),
        "raise disturbance.hold",
    ),  # fmt: skip
]

FLAG_CASES = [
    (["--duration", "nan"], "duration: must be finite"),
    (["--duration", "inf"], "duration: must be finite"),
    (["--duration", "1e300"], "GiB of memory"),
    (["--duration", "-0.0"], "duration: must be > 0"),
    (["--engine", "bullet"], "invalid choice"),
    (["--seed", "1e3"], "invalid int value"),
    (["--robot", "arm.urdf.xacro a=b"], "'a=b' is not a xacro argument name:=value"),
    (["--robot", "nosuch.urdf.xacro a:=b"], "no such URDF file"),
]


@pytest.mark.parametrize("name, files, needle", RUN_CASES, ids=[c[0] for c in RUN_CASES])
def test_hostile_scenario(tmp_path, name, files, needle):
    for fname, text in {"arm.urdf": URDF, "s.toml": BASE, **files}.items():
        (tmp_path / fname).write_text(text)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", out, cwd=tmp_path)
    _check_one_line(proc, needle, out)
    assert not (tmp_path / PWNED).exists(), "the input ran code"


#: Expressions beyond what armrl evaluates: minutes of work (``9**9**9`` has 1.2e9 bits), or
#: values larger than a URDF needs (sized so that, were they computed, this machine copes).
HUGE_CASES = [
    ("power tower", "${9**9**9}", "9**9**9"),
    ("eval power tower", "$(eval 9**9**9)", "9**9**9"),
    ("power of a property",
     '<xacro:property name="p" value="${9**9}"/><link name="x${9**p}"/>', "9**p"),
    ("shift", "${1 &lt;&lt; 10**8}", "<<"),
    ("product", "${(7**20000) * (7**20000)}", "(*)"),
    ("string", "${'a' * 10**7}", "items (*)"),
    ("round", "${round(5, -10**8)}", "(round)"),
    ("format width", "${'%020000000d' % 1}", "items (%)"),
]  # fmt: skip


@pytest.mark.parametrize("name, expression, needle", HUGE_CASES, ids=[c[0] for c in HUGE_CASES])
def test_a_xacro_expression_too_large_to_evaluate_is_refused_at_once(tmp_path, name, expression,
                                                                      needle):  # fmt: skip
    body = expression if expression.startswith("<") else f'<link name="x{expression}"/>'
    for fname, text in {"arm.urdf": URDF, **xacro(body)}.items():
        (tmp_path / fname).write_text(text)
    out = tmp_path / "out"
    proc = run_cli("run", "s.toml", "--out", out, cwd=tmp_path, timeout=60)  # a fresh process
    _check_one_line(proc, needle, out)
    assert "armrl evaluates" in proc.stderr and "xacro cannot compile it" in proc.stderr


def test_bounded_xacro_arithmetic_still_evaluates(tmp_path):
    from armrl.robot.source import resolve_robot
    from armrl.robot.xacro_sandbox import MAX_BITS

    links = ["${2**10}", "$(eval 2**10)", "${'%.2f' % 0.5}", "${round(1234, -2)}",
             "${'ab' * 3}", f"${{2**{MAX_BITS - 1} > 0}}", "${1.5 * 2 + 1}"]  # fmt: skip
    text = xacro(*(f'<link name="l{k}_{v}"/>' for k, v in enumerate(links)))["arm.urdf.xacro"]
    (tmp_path / "arm.urdf.xacro").write_text(text)
    urdf = resolve_robot(tmp_path / "arm.urdf.xacro").text  # compiled (links unjoined: no model)
    for k, value in enumerate(["1024", "1024", "0.50", "1200", "ababab", "True", "4.0"]):
        assert f'name="l{k}_{value}"' in urdf, (k, value)


@pytest.mark.parametrize("flags, needle", FLAG_CASES, ids=[" ".join(c[0]) for c in FLAG_CASES])
def test_hostile_flags(tmp_path, flags, needle):
    (tmp_path / "arm.urdf").write_text(URDF)
    (tmp_path / "s.toml").write_text(BASE)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", out, *flags, cwd=tmp_path)
    _check_one_line(proc, needle, out)


def test_a_sweep_that_cannot_fit_writes_nothing(tmp_path):
    out = tmp_path / "sweep"
    proc = cli_in_process("sweep", SCENARIOS / "paper_case1.toml", "--seeds", "0:4", "--out", out,
                   "--duration", "1e6", "--workers", "2")  # fmt: skip
    _check_one_line(proc, "2 runs at once", out)


@pytest.fixture(scope="module")
def mesh_run(tmp_path_factory):
    """A run of a robot with a mesh; each case rewrites the URDF that ``armrl play`` loads."""
    folder = tmp_path_factory.mktemp("mesh")
    (folder / "pkg" / "meshes").mkdir(parents=True)
    (folder / "pkg" / "package.xml").write_text("<package><name>pkg</name></package>")
    (folder / "pkg" / "meshes" / "m.stl").write_text("solid m\nendsolid m\n")
    (folder / "secret.stl").write_text("solid s\nendsolid s\n")
    (folder / "pkg" / "arm.urdf").write_text(URDF)
    scenario = BASE.replace('"arm.urdf"', '"pkg/arm.urdf"')
    (folder / "s.toml").write_text(scenario)
    proc = cli_in_process("run", "s.toml", "--out", "run", "--duration", "0.2", "--no-figures",
                   "--no-html", cwd=folder)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads((folder / "run" / "summary.json").read_text())["robot"].endswith("arm.urdf")
    return folder


SPHERE = '<geometry><sphere radius="0.09"/></geometry>'
MESH_CASES = [
    ("unknown package", "package://nosuch/meshes/m.stl", "not found"),
    ("escapes its package", "package://pkg/../secret.stl", "outside the robot's package"),
    ("escapes to a root", "package://pkg/../../secret.stl", "outside the robot's package"),
    ("package named ..", "package://../secret.stl", "outside the robot's package"),
    ("absolute file", "file:///etc/hostname", "outside the robot's package"),
    ("relative escape", "../secret.stl", "outside the robot's package"),
]


@pytest.mark.parametrize("name, uri, needle", MESH_CASES, ids=[c[0] for c in MESH_CASES])
def test_hostile_mesh_uri_in_play(mesh_run, name, uri, needle):
    urdf = URDF.replace(SPHERE, f'<geometry><mesh filename="{uri}"/></geometry>', 1)
    assert urdf != URDF
    (mesh_run / "pkg" / "arm.urdf").write_text(urdf)
    proc = cli_in_process("play", "run", "--speed", "100", cwd=mesh_run)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr, lines
