"""The documentation cannot drift: its scenario reference, API entries and Python blocks."""

import re
import subprocess
import sys
import tomllib

import pytest
from conftest import ROOT

import armrl
from armrl import ScenarioError

sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import armrl_docs  # noqa: E402
import scenario_reference as ref  # noqa: E402

DOCS = ROOT / "docs"


def _hint(tables: dict) -> set[str]:
    """The keys the readers name for an unknown key in ``tables`` (their own key set)."""
    with pytest.raises(ScenarioError, match="frobnicate: unknown key") as err:
        armrl.scenario_from_dict(tables)
    known = re.search("known keys here are: (.*)$", str(err.value))[1]
    return {k for k in known.split(", ") if k}


def _accepted_by_the_readers() -> dict[str, set[str]]:
    """Each table's keys, asked of the readers through ``scenario_from_dict`` alone."""
    readers = ref._Readers()
    base, robot = readers.base, readers.robot
    out = {}
    for name, path, content in ref.tables():
        if not path:
            keys = _hint({**base, "robot": robot, "lock": [], "frobnicate": 1}) | {"extends"}
        elif path == "learning.basis.monomials":
            table = {"monomials": {**content, "frobnicate": 1}}
            keys = _hint({**ref._place(base, "learning.basis", table), "robot": robot,
                          "lock": []})  # fmt: skip
        else:
            tables = ref._place(base, path, {**content, "frobnicate": 1})
            keys = _hint({**tables, "robot": robot, "lock": []})
            keys |= {"kind"} if path == "learning.basis" else set()
        out[name] = keys
    return out


def _listed(reference: str) -> dict[str, set[str]]:
    """The keys of each table of the generated reference, by the table's heading."""
    out, current = {}, None
    for line in reference.splitlines():
        heading = re.match(r"^## (.*)$", line)
        if heading:
            current = heading[1].replace("`", "").replace("[", "").replace("]", "")
            current = "top level" if current == "Top level" else current
            out[current] = set()
        key = re.match(r"^\| `([^`]+)` \|", line)
        if key and current is not None:
            out[current].add(key[1])
    return out


@pytest.fixture(scope="module")
def reference() -> str:
    return ref.scenario_reference()


def test_the_scenario_reference_lists_exactly_the_keys_the_readers_accept(reference):
    accepted = _accepted_by_the_readers()
    listed = _listed(reference)
    assert set(listed) == set(accepted)
    for name, keys in accepted.items():
        assert listed[name] == keys, name
    assert len(accepted) >= 20 and sum(map(len, accepted.values())) > 150


def test_a_key_a_reader_accepts_without_a_description_stops_the_reference(monkeypatch):
    resolve = armrl_docs.module("resolve")
    original = resolve.read_probe

    def read_probe(rd, value):  # the probe's reader, with a key more
        table = rd.table("probe", value)
        table.pop("ramp_rate", None)
        return original(rd, table)

    monkeypatch.setattr(resolve, "read_probe", read_probe)
    with pytest.raises(RuntimeError, match="probe: ramp_rate has no description"):
        ref.scenario_reference()


def test_a_description_of_a_key_no_reader_accepts_stops_the_reference(monkeypatch, tmp_path):
    text = ref.KEYS_FILE.read_text(encoding="utf-8")
    stale = tmp_path / "keys.toml"
    stale.write_text(text.replace("[probe]\n", '[probe]\nsweep = { doc = "gone" }\n'), "utf-8")
    monkeypatch.setattr(ref, "KEYS_FILE", stale)
    with pytest.raises(RuntimeError, match="probe: sweep is described but no reader accepts it"):
        ref.scenario_reference()


def test_the_reference_gives_types_limits_and_units(reference):
    rows = {re.match(r"^\| `([^`]+)` \|", line)[1]: line for line in reference.splitlines()
            if re.match(r"^\| `(dt|encoder_counts|velocity_filter_order)` \|", line)}  # fmt: skip
    assert "| number | > 0 | s | 0.001 |" in rows["dt"]
    assert "| integer | ≥ 1, ≤ 4 |" in rows["velocity_filter_order"]
    assert "counts/rev" in rows["encoder_counts"]


def test_every_public_name_has_an_api_entry():
    entries = armrl_docs.api_reference()
    for name in armrl.__all__:
        directive = "py:data" if name == "__version__" else r"auto(class|function)"
        assert re.search(rf"^\.\. {directive}:: armrl\.{re.escape(name)}$", entries, re.M), name


def _python_blocks():
    """Every plain ```python block of the pages, and every example file they include."""
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts:
            continue
        text = page.read_text(encoding="utf-8")
        for k, block in enumerate(re.findall(r"^```python\n(.*?)^```$", text, re.S | re.M)):
            yield pytest.param(block, id=f"{page.relative_to(DOCS)}[{k}]")
    for example in sorted((DOCS / "examples").glob("*.py")):
        yield pytest.param(example.read_text(encoding="utf-8"), id=str(example.relative_to(DOCS)))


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
