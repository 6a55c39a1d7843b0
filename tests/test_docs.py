"""The documentation cannot drift: its scenario reference, API entries and Python blocks."""

import dataclasses
import re
import subprocess
import sys
import tomllib

import pytest
from conftest import ROOT, require_docs_extra

import armrl
from armrl import ScenarioError
from armrl.core import schema

sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import armrl_docs
import scenario_reference as ref

DOCS = ROOT / "docs"


def _hint(tables: dict) -> set[str]:
    """The keys the readers name for an unknown key in ``tables`` (their own key set)."""
    with pytest.raises(ScenarioError, match="frobnicate: unknown key") as err:
        armrl.scenario_from_dict(tables)
    known = re.search("known keys here are: (.*)$", str(err.value))[1]
    return {k for k in known.split(", ") if k}


def _listed(reference: str) -> dict[str, dict[str, list[str]]]:
    """The rows of each table of the generated reference, by the table's heading and key."""
    out, current = {}, None
    for line in reference.splitlines():
        heading = re.match(r"^## (.*)$", line)
        if heading:
            current = heading[1].replace("`", "").replace("[", "").replace("]", "")
            current = "top level" if current == "Top level" else current
            out[current] = {}
        key = re.match(r"^\| `([^`]+)` \|", line)
        if key and current is not None:
            out[current][key[1]] = [c.strip() for c in line.strip("|").split(" | ")]
    return out


@pytest.fixture(scope="module")
def reference() -> str:
    return ref.scenario_reference()


def test_the_scenario_reference_lists_every_key_of_the_models(reference):
    """Each table lists exactly its model's keys, each with its unit and its default."""
    listed = _listed(reference)
    tables = ref.tables()
    assert set(listed) == {name for name, _, _ in tables}
    for name, _, keys in tables:
        assert set(listed[name]) == {key for key, _ in keys}, name
        for key, model in keys:
            cells = listed[name][key]
            info = model.model_fields[key]
            assert cells[3] == (schema.unit_of(model, key) or "—"), (name, key)
            assert cells[4] == ref.default_text(model, key), (name, key)
            assert cells[5] == info.description.replace("|", "\\|"), (name, key)
    assert len(tables) >= 20 and sum(len(k) for _, _, k in tables) > 150


def test_the_defaults_listed_are_the_values_a_scenario_resolves_to(reference):
    """A default in the reference is what a file that leaves the key out runs with."""
    listed = _listed(reference)
    assert listed["simulation"]["dt"][4] == "0.001"
    assert listed["controller"]["watchdog_weight_limit"][4] == "1e+08"
    assert listed["learning"]["extrapolation_points"][4] == "30"
    sc = armrl.load_scenario(ROOT / "scenarios" / "paper_case1.toml", duration=0.01)
    for section in ("simulation", "probe", "faults"):
        spec, model = getattr(sc, section), ref.module("models").SECTIONS[section]
        given = sc.table.get(section, {})
        for key in model.model_fields:
            if key not in given:
                assert (
                    listed[section][key][4] == ref.show(getattr(spec, key))
                    or (getattr(spec, key) is None and listed[section][key][4] == "—")
                    or (getattr(spec, key) == () and listed[section][key][4] == "[]")
                ), key


def test_the_readers_name_the_keys_of_their_model_for_an_unknown_key():
    """The readers parse through the models: an unknown key's hint is the model's key set."""
    models = ref.module("models")
    base = armrl.scenario.files.parse_file(ROOT / "scenarios" / "track.toml",
                                           {"robot": "paper_arm", "duration": 1.0})  # fmt: skip
    for section, model in models.SECTIONS.items():
        table = {**base.get(section, {}), "frobnicate": 1}
        assert _hint({**base, section: table}) == set(model.model_fields), section
    assert _hint({**base, "frobnicate": 1}) == set(models.TopLevel.model_fields)


def test_a_key_without_a_description_stops_the_reference(monkeypatch):
    models = ref.module("models")

    class Probe(models.Probe):
        """``[probe]``, with a key more."""

        ramp_rate: float = 0.0

    monkeypatch.setitem(models.SECTIONS, "probe", Probe)
    with pytest.raises(RuntimeError, match="probe: ramp_rate has no description"):
        ref.scenario_reference()


def test_the_reference_gives_types_limits_and_units(reference):
    rows = {re.match(r"^\| `([^`]+)` \|", line)[1]: line for line in reference.splitlines()
            if re.match(r"^\| `(dt|encoder_counts|velocity_filter_order|q_range_fraction)` \|",
                        line)}  # fmt: skip
    assert "| number | > 0 | s | 0.001 |" in rows["dt"]
    assert "| integer | ≥ 1, ≤ 4 |" in rows["velocity_filter_order"]
    assert "counts/rev" in rows["encoder_counts"]
    assert "not with `q_range`" in rows["q_range_fraction"]


def test_every_public_name_has_an_api_entry():
    entries = armrl_docs.api_reference()
    for name in armrl.__all__:
        directive = "py:data" if name == "__version__" else r"auto(class|function|data)"
        assert re.search(rf"^\.\. {directive}:: armrl\.{re.escape(name)}$", entries, re.M), name


def _blocks(language: str):
    """Every plain ```LANGUAGE block of the pages."""
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts:
            continue
        text = page.read_text(encoding="utf-8")
        pattern = rf"^```{language}\n(.*?)^```$"
        for k, block in enumerate(re.findall(pattern, text, re.S | re.M)):
            yield pytest.param(block, id=f"{page.relative_to(DOCS)}[{k}]")


def _python_blocks():
    """Every plain ```python block of the pages, and every example file they include."""
    yield from _blocks("python")
    for example in sorted((DOCS / "examples").glob("*.py")):
        yield pytest.param(example.read_text(encoding="utf-8"), id=str(example.relative_to(DOCS)))


@pytest.mark.parametrize("block", list(_blocks("toml")))
def test_every_toml_block_in_the_docs_is_valid_toml(block):
    tomllib.loads(block)


@pytest.mark.parametrize("code", list(_python_blocks()))
def test_every_python_block_in_the_docs_runs(code):
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]


def test_the_docs_extra_is_used_whole():
    """Every dependency of the docs extra is used by the build (and nothing else is needed)."""
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    declared = {re.split(r"[<>=\[]", r, maxsplit=1)[0] for r in extra["docs"]}
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    ext = (DOCS / "_ext" / "armrl_docs.py").read_text(encoding="utf-8")
    pages = "".join(p.read_text(encoding="utf-8") for p in DOCS.rglob("*.md"))
    used = {
        "sphinx": '"sphinx.ext.autodoc"' in conf,
        "docutils": "from docutils import nodes" in ext,
        "furo": 'html_theme = "furo"' in conf,
        "myst-parser": "myst_enable_extensions" in conf,
        "myst-nb": '"myst_nb"' in conf and "file_format: mystnb" in pages,
        "ipykernel": "name: python3" in pages,  # the kernel the tutorials run in
        "sphinx-argparse": '"sphinxarg.ext"' in conf and "{argparse}" in armrl_docs.cli_reference(),
        "sphinx-mathjax-offline": '"sphinx-mathjax-offline"' in conf and "$$" in pages,
        "dask": "from dask.distributed import" in pages,
    }
    assert declared == set(used)
    assert all(used.values()), [k for k, v in used.items() if not v]


QUICK_START = [
    "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/armrl run "
    "scenarios/paper_case1.toml --out runs/paper_case1",
    "python3 -m venv .venv && .venv/bin/pip install -e '.[test]' && "
    ".venv/bin/python -m pytest -n 2",
]


def test_the_readme_fits_two_screens_and_keeps_its_quick_start():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 200
    block = re.search(r"## Quick start\n\n```bash\n(.*?)```", readme, re.S)[1]
    assert block.splitlines() == QUICK_START
    assert "pip install -e '.[docs]'" in readme and "sphinx-build -W -n" in readme


def test_every_picture_of_the_readme_and_the_docs_is_a_file_here():
    pages = [ROOT / "README.md", *(p for p in DOCS.rglob("*.md") if "_build" not in p.parts)]
    pictures = 0
    for page in pages:
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text(encoding="utf-8")):
            assert (page.parent / target).is_file(), (page, target)
            pictures += 1
    assert pictures >= 2


def _resolve(target: str):
    """What the docs' ``missing-reference`` handler makes of an unresolved ``target``."""
    nodes = require_docs_extra("docutils.nodes")
    node = nodes.Element("", refdomain="py", reftarget=target, reftype="func", refdoc="page")
    return armrl_docs.missing_reference(None, None, node, nodes.literal("", target))


def test_an_existing_internal_armrl_target_is_shown_as_code():
    internal = armrl_docs.INTERNAL["specs"]
    shown = _resolve(f"{internal}.SimulationSpec")
    assert shown is not None and shown.astext() == f"{internal}.SimulationSpec"
    assert _resolve(armrl_docs.INTERNAL["sensors"]) is not None  # a module


@pytest.mark.parametrize(
    "target", ["armrl.simulat", "armrl.no_such_module.Name", "armrl.scenario.specs.NoSuchSpec"]
)
def test_a_misspelt_armrl_target_is_left_to_sphinx_to_report(target):
    assert _resolve(target) is None  # under -n, Sphinx warns about it (and -W fails the build)


def test_the_gain_design_defaults_of_a_scenario_are_design_gains_own():
    """A scenario passes its design options always; left out, they are design_gains' own."""
    models = ref.module("models")
    defaults = {f.name: f.default for f in dataclasses.fields(armrl.GainOptions)}
    names = {"gain_margin": "margin", "model_error": "model_error",
             "lambda1_max": "lambda1_max", "gain_schedule": "schedule"}  # fmt: skip
    for key, name in names.items():
        assert models.Controller.model_fields[key].default == defaults[name], key


def test_every_engine_flag_of_the_cli_says_what_it_chooses():
    import argparse

    parser = armrl_docs.cli_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {name: next(a.help for a in sub._actions if "--engine" in a.option_strings)
             for name, sub in commands.choices.items()
             if any("--engine" in a.option_strings for a in sub._actions)}  # fmt: skip
    assert "bench" in helps and set(helps.values()) == {"the plant's physics engine"}, helps


def test_every_build_runs_the_tutorials_and_fetches_no_search_snippets():
    conf = {"__file__": str(DOCS / "conf.py")}
    exec((DOCS / "conf.py").read_text(encoding="utf-8"), conf)
    assert conf["nb_execution_mode"] == "force"  # a cache keyed on the code keeps old outputs
    assert conf["html_show_search_summary"] is False  # file:// pages cannot fetch snippets
