"""The documentation site: every public module is in the API reference, every page is in
the table of contents, and the README stays an entry point (under 200 lines)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def public_modules() -> set[str]:
    src = ROOT / "src"
    out = set()
    for path in (src / "neurocoach").rglob("*.py"):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts[-1] == "__main__" or any(p.startswith("_") for p in parts):
            continue
        out.add(".".join(parts))
    return out


def test_every_public_module_is_in_the_api_reference():
    listed = set(re.findall(r"^   (neurocoach[\w.]*)$", (DOCS / "api.rst").read_text(), re.M))
    assert public_modules() - listed == set(), "add these modules to docs/api.rst"
    assert listed - public_modules() == set(), "docs/api.rst lists modules that do not exist"


def test_every_page_is_in_a_table_of_contents():
    index = (DOCS / "index.md").read_text()
    pages = {p.stem for p in DOCS.glob("*.md") if p.stem != "index"} | {"api"}
    missing = {p for p in pages if not re.search(rf"^{re.escape(p)}$", index, re.M)}
    assert missing == set()


def test_the_readme_is_an_entry_point_not_a_notebook():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) < 200
    assert "make demo" in readme and "make test" in readme and "make docs" in readme


def test_the_figures_the_study_pages_show_exist():
    for page in DOCS.glob("*.md"):
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text()):
            assert (page.parent / target).is_file(), f"{page.name} shows missing {target}"
