"""The built documentation site: clean under -W -n, complete, and offline in Chromium.

The site is ``$ARMRL_DOCS_SITE`` where that is set (``.ci/run`` builds it first), else it is
built here with the README's command into ``docs/_build/test-site``, once a test session.
"""

import fcntl
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from browser import CHROMIUM, FLAGS, require_chromium
from conftest import ROOT, require_docs_extra

import armrl

sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import armrl_docs

pytestmark = pytest.mark.slow


#: Where the tests build the site when none is given: one build a test session, whatever the
#: number of pytest workers (the first to take the lock builds, the others wait and read it).
TEST_SITE = ROOT / "docs" / "_build" / "test-site"


@pytest.fixture(scope="module")
def site() -> Path:
    given = os.environ.get("ARMRL_DOCS_SITE")
    if given:
        return Path(given).resolve()
    for module in ("myst_nb", "sphinx"):
        require_docs_extra(module)
    return build_once(TEST_SITE, os.environ.get("PYTEST_XDIST_TESTRUNUID") or str(os.getpid()))


def build_once(out: Path, session: str) -> Path:
    """``out/html``, built with the README's command unless this ``session`` has built it."""
    out.mkdir(parents=True, exist_ok=True)
    built = out / "built-by"
    with open(out / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if built.exists() and built.read_text() == session:
            return out / "html"
        built.unlink(missing_ok=True)
        shutil.rmtree(out / "html", ignore_errors=True)
        build = [sys.executable, "-m", "sphinx", "-W", "-n", "--keep-going", "-b", "html",
                 str(ROOT / "docs"), str(out / "html")]  # fmt: skip
        done = subprocess.run(build, cwd=ROOT, capture_output=True, text=True, timeout=1800)
        assert done.returncode == 0, (done.stdout + done.stderr)[-4000:]
        built.write_text(session)
    return out / "html"


def _armrl() -> list[str]:
    """The ``armrl`` command beside this Python, else its module run by this Python."""
    found = shutil.which("armrl", path=os.pathsep.join([str(Path(sys.executable).parent),
                                                        os.environ.get("PATH", "")]))  # fmt: skip
    return [found] if found else [sys.executable, "-m", armrl_docs.INTERNAL["cli"]]


def _help(*command: str) -> str:
    return subprocess.run([*_armrl(), *command, "--help"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout  # fmt: skip


def _flags(text: str) -> set[str]:
    return set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", text)) - {"--help"}


def test_the_cli_reference_has_exactly_armrls_commands_and_flags(site):
    commands = re.search(r"\{([a-z,]+)\}", _help())[1].split(",")
    page = (site / "reference" / "cli.html").read_text(encoding="utf-8")
    page = page[page.index("<article") : page.index("</article>")]  # the page, not the theme
    sections = re.findall(r'<section id="armrl-([a-z]+)">', page)
    assert sections == commands
    assert _flags(page) == _flags(_help()) | set().union(*(_flags(_help(c)) for c in commands))
    for command in commands:  # each command's flags in its own section
        part = page.split(f'<section id="armrl-{command}">', 1)[1]
        assert _flags(_help(command)) <= _flags(part), command


def test_every_public_name_is_documented_in_the_site(site):
    page = (site / "reference" / "api.html").read_text(encoding="utf-8")
    for name in armrl.__all__:
        assert f'id="armrl.{name}"' in page, name


def test_the_tutorials_ran_and_drew_their_figures(site):
    for name in ("paper", "limits", "engines"):
        page = (site / "tutorials" / f"{name}.html").read_text(encoding="utf-8")
        assert re.search(r'<img [^>]*src="\.\./_images/[0-9a-f]+\.png"', page), name
    paper = (site / "tutorials" / "paper.html").read_text(encoding="utf-8")
    assert "ok stabilizing" in paper


@pytest.mark.browser
def test_the_site_renders_offline_in_chromium(site):
    require_chromium()
    from playwright.sync_api import sync_playwright

    requests = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.on("request", lambda request: requests.append(request.url))

        def visit(path: str, query: str = ""):
            page.goto((site / path).as_uri() + query)
            page.wait_for_load_state("load")

        visit("index.html")
        assert page.title().startswith("armrl")
        assert page.locator("img").first.evaluate("img => img.naturalWidth") > 0
        visit("tutorials/paper.html")
        widths = page.locator("img").evaluate_all("imgs => imgs.map(i => i.naturalWidth)")
        assert len(widths) >= 1 and min(widths) > 0  # the figure the page's code drew
        visit("reference/api.html", "#armrl.simulate")
        assert page.locator('[id="armrl.simulate"]').is_visible()
        visit("reference/scenario.html")
        assert page.locator("table tbody tr").count() > 150
        visit("concepts/method.html")  # MathJax, served from the site
        page.wait_for_function("() => document.querySelectorAll('mjx-container').length > 10",
                               timeout=30_000)  # fmt: skip
        visit("search.html", "?q=encoder")
        page.wait_for_function(
            "() => document.querySelectorAll('#search-results li, ul.search li').length > 0",
            timeout=30_000,
        )
        browser.close()
    outside = [url for url in requests if not url.startswith(site.as_uri())]
    assert not outside, outside
    assert len(requests) > 20


def test_the_site_is_built_once_a_session_whatever_the_workers(tmp_path, monkeypatch):
    builds = []

    def run(command, **kwargs):
        builds.append(command)
        Path(command[-1]).mkdir(parents=True)
        return subprocess.CompletedProcess(command, 0, "", "")

    monkeypatch.setattr(subprocess, "run", run)
    for _worker in range(2):  # two workers of one session
        assert build_once(tmp_path, "session-1") == tmp_path / "html"
    assert len(builds) == 1
    build_once(tmp_path, "session-2")  # the next session builds afresh
    assert len(builds) == 2
