"""The documentation cannot drift from the CLI: every option of every command is on its page."""

from __future__ import annotations

import re

import pytest
import typer.main
from conftest import REPO

from toeid_cli.main import app

_ROOT = typer.main.get_command(app)
COMMANDS = sorted(_ROOT.commands)  # type: ignore[attr-defined]
# sweep and optimize read the same design file and share one page
PAGES = {"optimize": "sweep.md"}


def _options(name: str) -> list[str]:
    out = []
    for param in _ROOT.commands[name].params:  # type: ignore[attr-defined]
        if param.param_type_name == "option":
            out.extend(o for o in param.opts + param.secondary_opts if o.startswith("--"))
    return [o for o in out if o != "--help"]


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_of_a_command_is_on_its_docs_page(name):
    page = REPO / "docs" / PAGES.get(name, f"{name}.md")
    assert page.is_file(), f"{page.name} is missing"
    text = page.read_text(encoding="utf-8")
    missing = [o for o in _options(name) if not re.search(re.escape(o) + r"(?![\w-])", text)]
    assert not missing, f"docs/{page.name} does not mention {missing}"


def test_the_readme_stays_short_and_links_every_docs_page():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 120
    pages = sorted((REPO / "docs").glob("*.md"))
    assert len(pages) >= 8
    for page in pages:
        assert f"docs/{page.name}" in readme, f"README does not link docs/{page.name}"


def test_relative_links_in_the_docs_point_at_files_that_exist():
    for page in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            assert (page.parent / target).exists(), f"{page.name} links a missing {target}"
