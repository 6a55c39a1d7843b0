"""``[reference] kind = "file"``: a recorded joint motion read from a CSV or NPZ, and a Python
callable reference written into the run folder as one."""

import numpy as np
import pytest
from conftest import SCENARIOS, cli_in_process

import armrl
from armrl.control.motion.recorded import RecordedMotion, fit
from armrl.control.motion.recording import Recording
from armrl.control.reference import make_reference
from armrl.scenario import write_scenario
from armrl.scenario.files import parse_file

TRACK = SCENARIOS / "track.toml"
PANDA = ("panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5",
         "panda_joint6", "panda_joint7")  # fmt: skip
# a Panda motion well inside its limits: a sinusoid per joint about the middle of its range
CENTRE = np.array([0.0, 0.0, 0.0, -1.5708, 0.0, 1.8675, 0.0])  # [rad]
AMPLITUDE, OMEGA = 0.3, np.linspace(0.8, 1.6, 7)  # [rad], [rad/s]
BITS17 = 2 * np.pi / 2**17  # [rad]: a 17-bit encoder's step


def motion(t):
    """``(q, q̇, q̈)`` of the test motion at times ``t`` ``(T,)``, each ``(T, 7)``."""
    arg = OMEGA * np.asarray(t, float)[:, None]
    a = AMPLITUDE
    return CENTRE + a * np.sin(arg), a * OMEGA * np.cos(arg), -a * OMEGA**2 * np.sin(arg)


def write_csv(path, t, q, names=PANDA, order=None, t_at=0):
    """A CSV of ``t`` and ``q`` with its joint columns in ``order`` and ``t`` at column ``t_at``."""
    order = list(range(len(names))) if order is None else order
    header = [names[j] for j in order]
    header.insert(t_at, "t")
    lines = [",".join(header)]
    for k in range(len(t)):
        row = [repr(float(q[k, j])) for j in order]
        row.insert(t_at, repr(float(t[k])))
        lines.append(",".join(row))
    path.write_text("\n".join(lines) + "\n")
    return path


def scenario_file(folder, reference: str, name="s.toml", duration=20.0):
    path = folder / name
    path.write_text(f'extends = "{TRACK}"\nrobot = "panda"\nduration = {duration}\n'
                    f'[reference]\nkind = "file"\n{reference}')  # fmt: skip
    return path


def sampled(reference, t):
    """``(q, q̇, q̈)`` of a reference at times ``t``, each ``(T, n)``."""
    rows = np.array([np.array(reference(float(x))) for x in t])
    return rows[:, 0], rows[:, 1], rows[:, 2]


def test_a_csv_with_shuffled_columns_is_read_back_within_the_interpolation_error(tmp_path):
    t = np.arange(0.0, 20.0 + 1e-9, 0.01)  # [s]: 100 Hz
    write_csv(tmp_path / "rec.csv", t + 3.0, motion(t)[0], order=[3, 0, 6, 2, 5, 1, 4], t_at=3)
    sc = armrl.load_scenario(scenario_file(tmp_path, 'path = "rec.csv"\n'))
    ref = make_reference(sc.reference, blend=False)
    assert isinstance(ref, RecordedMotion) and ref.after == "hold"
    assert ref.times[0] == 0.0  # shifted: the file's first row is t = 0
    assert sc.reference.blend == 0.0  # another kind than track.toml's: its table replaced whole
    inside = np.linspace(0.0, 19.99, 4001)  # [s], between the rows too
    for got, want, tol in zip(sampled(ref, inside), motion(inside), (1e-10, 1e-8, 1e-6),
                              strict=True):  # fmt: skip
        np.testing.assert_allclose(got, want, rtol=0, atol=tol)
    q, dq, ddq = sampled(ref, [25.0])  # past the end: the last point, at rest
    np.testing.assert_allclose(q[0], motion([20.0])[0][0], atol=1e-12)
    assert not dq.any() and not ddq.any()
    # the path, absolute in the tables, is what a scenario written beside the results reads
    assert sc.table["reference"]["path"] == str(tmp_path / "rec.csv")
    run = tmp_path / "elsewhere" / "run"
    run.mkdir(parents=True)
    write_scenario(sc, run / "scenario.toml")
    again = make_reference(armrl.load_scenario(run / "scenario.toml").reference, blend=False)
    np.testing.assert_array_equal(again.coefficients, ref.coefficients)


def test_columns_map_a_csv_s_own_headers_and_ignore_one(tmp_path):
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    q = motion(t)[0]
    own = tuple(f"J{j + 1}" for j in range(7))
    text = write_csv(tmp_path / "own.csv", t, q, names=own, order=[6, 5, 4, 3, 2, 1, 0])
    lines = text.read_text().replace("t,", "time,", 1).splitlines()
    lines = [line + (",gripper" if k == 0 else ",0.04") for k, line in enumerate(lines)]
    text.write_text("\n".join(lines) + "\n")
    mapping = ", ".join(f'{o} = "{p}"' for o, p in zip(own, PANDA, strict=True))
    keys = f'path = "own.csv"\ncolumns = {{ time = "t", gripper = "", {mapping} }}\n'
    ref = make_reference(armrl.load_scenario(scenario_file(tmp_path, keys)).reference, blend=False)
    np.testing.assert_allclose(ref.q, q, rtol=0, atol=1e-12)


def test_the_run_starts_on_the_file_unless_initial_says_otherwise(tmp_path):
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    write_csv(tmp_path / "rec.csv", t, motion(t)[0])
    path = scenario_file(tmp_path, 'path = "rec.csv"\n', duration=1.0)
    # track.toml's [initial] q = "random" is kept: the run starts there
    assert not armrl.load_scenario(path).initial.on_reference
    table = {k: v for k, v in parse_file(path).items() if k != "initial"}
    sc = armrl.scenario_from_dict(table)
    assert sc.initial.on_reference
    q0, dq0 = armrl.initial_state(sc)
    np.testing.assert_allclose(q0, motion([0.0])[0][0], atol=1e-12)
    np.testing.assert_allclose(dq0, motion([0.0])[1][0], atol=1e-6)


def test_an_npz_with_dq_is_hermite_through_it(tmp_path):
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)  # [s]: 20 Hz, coarse
    q, dq, ddq = motion(t)
    np.savez(tmp_path / "rec.npz", t=t, q=q, dq=dq)
    sc = armrl.load_scenario(scenario_file(tmp_path, 'path = "rec.npz"\n', duration=10.0))
    ref = make_reference(sc.reference, blend=False)
    np.testing.assert_array_equal(ref.dq, dq)  # the file's velocities are the knots'
    np.testing.assert_allclose(ref.ddq, ddq, atol=2e-3)  # a cubic spline through dq
    inside = np.linspace(0.2, 9.8, 2001)
    for got, want, tol in zip(sampled(ref, inside), motion(inside), (1e-7, 1e-5, 2e-3),
                              strict=True):  # fmt: skip
        np.testing.assert_allclose(got, want, rtol=0, atol=tol)
    # with ddq too, the knots are the file's rows exactly
    np.savez(tmp_path / "full.npz", t=t, q=q, dq=dq, ddq=ddq)
    full = armrl.load_scenario(scenario_file(tmp_path, 'path = "full.npz"\n', duration=10.0))
    ref = make_reference(full.reference, blend=False)
    np.testing.assert_array_equal(ref.ddq, ddq)


def _recording(t, q):
    names = tuple(f"j{j}" for j in range(q.shape[1]))
    return Recording("r.csv", t, q, None, None, None, tuple(map(str, range(len(t)))), names)


def _fail(problem):
    raise AssertionError(problem)


def test_smoothing_removes_a_17_bit_recording_s_acceleration_noise():
    t = np.arange(0.0, 20.0 + 1e-9, 0.01)  # [s]: 100 Hz
    q, _, ddq = motion(t)
    quantised = np.round(q / BITS17) * BITS17
    inside = np.linspace(2.0, 18.0, 8001)
    truth = motion(inside)

    def errors(smoothing):
        knots = fit(_recording(t, quantised), smoothing, False, _fail)
        got = sampled(armrl.control.JointSpline(t, *knots), inside)
        return [np.abs(g - w).max() for g, w in zip(got, truth, strict=True)], knots

    (plain_q, _, plain_ddq), _ = errors(0.0)
    sigma = BITS17 / np.sqrt(12)  # [rad]: the quantisation's RMS
    (smooth_q, smooth_dq, smooth_ddq), knots = errors(sigma)
    assert plain_ddq > 1.0  # [rad/s²]: the plain spline's q̈ is mostly noise
    assert smooth_ddq < 2e-3 and smooth_dq < 2e-4  # [rad/s², rad/s]
    assert smooth_q < 2.5e-5  # [rad]: about half a step from the true motion
    # the smoothed positions keep the RMS distance asked for from the rows, per joint
    rms = np.sqrt(np.mean((knots[0] - quantised) ** 2, axis=0))
    np.testing.assert_allclose(rms, sigma, rtol=0.01)


def test_a_looped_file_repeats_with_continuous_velocity_and_a_held_one_stops(tmp_path):
    period = 2 * np.pi  # [s]: one period of a 1 rad/s sinusoid, the last row the first's
    t = np.linspace(0.0, period, 201)
    q = CENTRE + AMPLITUDE * np.sin(t)[:, None] * np.ones(7)
    write_csv(tmp_path / "loop.csv", t, q)
    sc = armrl.load_scenario(scenario_file(tmp_path, 'path = "loop.csv"\nloop = true\n'))
    ref = make_reference(sc.reference, blend=False)
    assert ref.after == "loop"
    later = np.linspace(3 * period - 0.5, 3 * period + 0.5, 101)  # across a wrap
    got = sampled(ref, later)
    want = (CENTRE + AMPLITUDE * np.sin(later)[:, None] * np.ones(7),
            AMPLITUDE * np.cos(later)[:, None] * np.ones(7),
            -AMPLITUDE * np.sin(later)[:, None] * np.ones(7))  # fmt: skip
    for g, w, tol in zip(got, want, (1e-9, 1e-7, 1e-5), strict=True):
        np.testing.assert_allclose(g, w, rtol=0, atol=tol)
    held = make_reference(
        armrl.load_scenario(scenario_file(tmp_path, 'path = "loop.csv"\n', "held.toml")).reference,
        blend=False,
    )
    q_end, dq_end, _ = sampled(held, [period + 1.0, period + 50.0])
    np.testing.assert_allclose(q_end, [q[-1], q[-1]], atol=1e-12)
    assert not dq_end.any()


# ---------------------------------------------------------------- bad files: one line, exit 2

T = np.arange(0.0, 1.0 + 1e-9, 0.05)  # [s]
Q = motion(T)[0]


def _csv_text(lines):
    return "\n".join(lines) + "\n"


def _lines():
    header = ",".join(["t", *PANDA])
    return [header] + [",".join(repr(float(v)) for v in (T[k], *Q[k])) for k in range(len(T))]


def _edit(row, column, value):
    lines = _lines()
    fields = lines[row].split(",")
    fields[column] = value
    lines[row] = ",".join(fields)
    return _csv_text(lines)


def _npz(**arrays):
    return {"t": T, "q": Q, **arrays}


# fmt: off
BAD = {  # name: (reference keys, file name, file contents (text, bytes or arrays), message)
    "missing file": ('path = "none.csv"', None, None, "none.csv does not exist"),
    "a folder": ('path = "sub.csv"', "sub.csv/", None, "sub.csv is a folder"),
    "not csv or npz": ('path = "rec.txt"', "rec.txt", _csv_text(_lines()), "a .csv or an .npz"),
    "not text": ('path = "rec.csv"', "rec.csv", b"\xff\xfe\x00t,\x81", "cannot be read as text"),
    "empty file": ('path = "rec.csv"', "rec.csv", "", "rec.csv is empty"),
    "header only": ('path = "rec.csv"', "rec.csv", _csv_text(_lines()[:1]), "no rows"),
    "missing joint": ('path = "rec.csv"', "rec.csv",
                      _csv_text([",".join(line.split(",")[:-1]) for line in _lines()]),
                      "no column gives joint 'panda_joint7'"),
    "unknown column": ('path = "rec.csv"', "rec.csv",
                       _csv_text([line + (",gripper" if k == 0 else ",0.0")
                                  for k, line in enumerate(_lines())]),
                       "column 'gripper' is neither t nor a joint"),
    "NaN": ('path = "rec.csv"', "rec.csv", _edit(4, 3, "nan"),
            "line 5, column 'panda_joint3': nan is not a finite number"),
    "infinity": ('path = "rec.csv"', "rec.csv", _edit(6, 1, "inf"),
                 "line 7, column 'panda_joint1': inf is not a finite number"),
    "empty field": ('path = "rec.csv"', "rec.csv", _edit(3, 2, ""),
                    "line 4, column 'panda_joint2': empty field"),
    "not a number": ('path = "rec.csv"', "rec.csv", _edit(3, 2, "abc"), "'abc' is not a number"),
    "short row": ('path = "rec.csv"', "rec.csv",
                  _csv_text(_lines()[:5] + [_lines()[5].rsplit(",", 1)[0]] + _lines()[6:]),
                  "line 6 has 7 fields, the header 8"),
    "time backwards": ('path = "rec.csv"', "rec.csv", _edit(8, 0, "0.3"),
                       "line 9: t = 0.3 s is not after line 8's 0.3 s"),
    "too few rows": ('path = "rec.csv"', "rec.csv", _csv_text(_lines()[:6]),
                     "has 5 rows; a quintic spline needs at least 6"),
    "outside a limit": ('path = "rec.csv"', "rec.csv", _edit(3, 4, "0.5"),
                        "line 4 (t = 0.1 s): joint 'panda_joint4' at 0.5 rad is above its upper "
                        "limit -0.0698 rad"),
    "columns maps no column": ('path = "rec.csv"\ncolumns = { time = "t" }', "rec.csv",
                               _csv_text(_lines()),
                               "reference.columns: maps 'time', which rec.csv has no column of"),
    "two columns one joint": ('path = "rec.csv"\ncolumns = { panda_joint2 = "panda_joint1" }',
                              "rec.csv", _csv_text(_lines()),
                              "columns 'panda_joint1' and 'panda_joint2' both give joint"),
    "loop not closed": ('path = "rec.csv"\nloop = true', "rec.csv", _csv_text(_lines()),
                        "loop = true needs the last row to repeat the first"),
    "npz wrong shape": ('path = "rec.npz"', "rec.npz", _npz(q=Q[:, :6]),
                        "array 'q' has shape (21, 6), not (T, 7)"),
    "npz without q": ('path = "rec.npz"', "rec.npz", {"t": T}, "has no array 'q'"),
    "npz unknown array": ('path = "rec.npz"', "rec.npz", _npz(qd=Q), "unknown array 'qd'"),
    "npz NaN": ('path = "rec.npz"', "rec.npz", _npz(dq=np.where(T[:, None] > 0.5, np.nan, Q)),
                "dq[11, 0] (joint 'panda_joint1') is nan, not a finite number"),
    "npz corrupt": ('path = "rec.npz"', "rec.npz", b"PK\x03\x04", "cannot be read as an NPZ"),
    "columns for an npz": ('path = "rec.npz"\ncolumns = { a = "t" }', "rec.npz", _npz(),
                           "reference.columns: maps a CSV's columns"),
    "smoothing with dq": ('path = "rec.npz"\nsmoothing = 1e-5', "rec.npz", _npz(dq=Q),
                          "smoothing is for positions alone"),
    "no path": ("loop = true", None, None, "reference.path: is required"),
    "negative smoothing": ('path = "rec.csv"\nsmoothing = -1.0', "rec.csv", _csv_text(_lines()),
                           "reference.smoothing: must be >= 0"),
    "a jump": ('path = "rec.csv"', "rec.csv", _edit(10, 1, "1.5"),
               "joint 'panda_joint1' moves at"),  # 1.5 rad in 25 ms: past 2.175 rad/s
    "columns maps to no joint": ('path = "rec.csv"\ncolumns = { panda_joint1 = "panda_joint9" }',
                                 "rec.csv", _csv_text(_lines()),
                                 "reference.columns: maps column 'panda_joint1' of rec.csv to "
                                 "'panda_joint9', which is neither t nor a joint"),
    "unknown key": ('path = "rec.csv"\nsmooth = 1.0', "rec.csv", _csv_text(_lines()),
                    "reference.smooth: unknown key; known keys here are: blend, columns"),
}
# fmt: on


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_file_is_one_line_exit_2_and_no_run_folder(tmp_path, case):
    keys, name, contents, message = BAD[case]
    if name and name.endswith("/"):
        (tmp_path / name).mkdir()
    elif isinstance(contents, dict):
        np.savez(tmp_path / name, **contents)
    elif isinstance(contents, bytes):
        (tmp_path / name).write_bytes(contents)
    elif contents is not None:
        (tmp_path / name).write_text(contents)
    scenario_file(tmp_path, keys + "\n", duration=1.0)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", out, "--no-html", "--no-figures",
                          cwd=tmp_path)  # fmt: skip
    line = proc.stderr.strip()
    assert proc.returncode == 2, (proc.stdout, line)
    assert "\n" not in line and "Traceback" not in line, line
    assert line.startswith("armrl: error: s.toml: reference."), line  # the key, then the file
    assert message in line, line
    assert not out.exists()


def test_a_motion_beyond_a_velocity_limit_is_refused_naming_the_file_or_warned(tmp_path):
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    q = motion(t)[0]
    q[:, 0] = 0.5 * np.sin(6.0 * t)  # [rad]: 3 rad/s at t = 0, the limit is 2.175 rad/s
    write_csv(tmp_path / "fast.csv", t, q)
    scenario_file(tmp_path, 'path = "fast.csv"\n[initial]\nq = "reference"\n', duration=1.0)
    out = tmp_path / "out"
    proc = cli_in_process("run", "s.toml", "--out", out, "--no-html", "--no-figures",
                          cwd=tmp_path)  # fmt: skip
    line = proc.stderr.strip()
    assert proc.returncode == 2 and "\n" not in line, line
    assert (
        "reference.path: fast.csv: line 2 (t = 0 s): joint 'panda_joint1' moves at 3 rad/s, "
        "above its velocity limit 2.175 rad/s; slow the motion (stretch its times)"
    ) in line
    assert not out.exists()
    with (tmp_path / "s.toml").open("a") as fh:
        fh.write('[controller]\nvelocity_limits = "warn"\n')
    s = armrl.simulate(armrl.load_scenario(tmp_path / "s.toml"), progress=False).summary
    assert "panda_joint1" in s.velocity["reference_over_limit"]


# ---------------------------------------------------------------- a Python reference, written


def test_a_callable_reference_is_written_as_a_file_and_reruns_the_same(tmp_path):
    track = parse_file(TRACK)
    omega = np.array([1.0, 1.7])  # [rad/s]

    def trajectory(t):
        return 0.3 * np.sin(omega * t), 0.3 * omega * np.cos(omega * t), \
            -0.3 * omega**2 * np.sin(omega * t)  # fmt: skip

    table = {
        **track,
        "robot": "paper_arm",
        "duration": 2.0,
        "reference": {"kind": "custom", "trajectory": trajectory, "blend": 0.5},
    }
    sc = armrl.scenario_from_dict(table)
    first = armrl.simulate(sc, progress=False)
    run = tmp_path / "run"
    assert armrl.save_run(sc, first, run, figures=False, playback=False) is None
    assert {p.name for p in run.iterdir()} == {"summary.json", "result.npz", "scenario.toml",
                                               "reference.npz", "table1.md"}  # fmt: skip
    written = parse_file(run / "scenario.toml")
    assert written["reference"] == {"kind": "file", "path": str(run / "reference.npz"),
                                    "blend": 0.5}  # fmt: skip
    assert written["initial"]["q"] == "random"  # where it started: drawn from the seed
    proc = cli_in_process("run", run / "scenario.toml", "--out", tmp_path / "again",
                          "--no-html", "--no-figures")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    again = np.load(tmp_path / "again" / "result.npz")
    for key, scale in (("q", 1.0), ("dq", 1.0), ("tau", np.abs(first.tau).max())):
        np.testing.assert_allclose(again[key], getattr(first, key), rtol=0, atol=1e-10 * scale,
                                   err_msg=key)  # fmt: skip
    # what a file cannot hold (a basis object) is refused, and nothing is written
    basis = armrl.PolynomialBasis(["e1^2", "e2^2", "s1^2", "s2^2"], 2)
    own = armrl.scenario_from_dict({**table, "learning": {**table["learning"], "basis": basis}})
    with pytest.raises(armrl.ScenarioError, match="learning.basis: a PolynomialBasis cannot be"):
        armrl.save_run(own, first, tmp_path / "own", figures=False, playback=False)
    assert not (tmp_path / "own").exists() and not list(tmp_path.glob(".own*"))
    # with its figures and playback page, as armrl run writes them
    note = armrl.save_run(sc, first, run)
    assert note is None and (run / "playback.html").stat().st_size > 0
    assert {p.name for p in (run / "figures").iterdir()} >= {"tracking.png"}
