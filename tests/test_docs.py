"""The README and docs/ stay true to the package: the dependency list equals pyproject's, every
relative link and image resolves, the README stays short, and the docs' examples run."""

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [README, *DOCS]


def _requirement(text: str) -> tuple[str, str]:
    """(normalised name, sorted specifier) of a requirement such as ``numpy>=1.26``."""
    m = re.fullmatch(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[[^\]]*\])?\s*(.*?)\s*", text)
    assert m, f"not a requirement: {text!r}"
    name = re.sub(r"[-_.]+", "-", m.group(1)).lower()
    spec = ",".join(sorted(s.replace(" ", "") for s in m.group(2).split(",") if s.strip()))
    return name, spec


def _section(text: str, title: str) -> list[str]:
    lines = text.splitlines()
    start = lines.index(f"## {title}")
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")),
               len(lines))
    return lines[start + 1:end]


def _list_after(lines: list[str], lead: str) -> list[str]:
    """The bullet items that follow the paragraph starting with ``lead``."""
    start = next(i for i, line in enumerate(lines) if line.startswith(lead))
    items = []
    for line in lines[start + 1:]:
        if line.startswith("- "):
            items.append(line[2:])
        elif items and line.strip():
            break
    assert items, f"no list after {lead!r}"
    return items


def _readme_dependencies():
    lines = _section(README.read_text(), "Dependencies")
    runtime = dict(_requirement(re.search(r"`([^`]+)`", item).group(1))
                   for item in _list_after(lines, "Runtime"))
    extras = {}
    for item in _list_after(lines, "Extras"):
        name, _, rest = item.partition(":")
        reqs = rest.split(" (")[0]  # a remark in parentheses may follow the requirements
        extras[name.strip(" `")] = dict(_requirement(r) for r in re.findall(r"`([^`]+)`", reqs))
    return runtime, extras


def _pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def test_readme_runtime_dependencies_equal_pyproject():
    runtime, _ = _readme_dependencies()
    expected = dict(_requirement(r) for r in _pyproject()["dependencies"])
    assert runtime == expected


def test_readme_names_each_extra_separately_with_its_requirements():
    runtime, extras = _readme_dependencies()
    optional = _pyproject()["optional-dependencies"]
    assert extras == {name: dict(_requirement(r) for r in reqs)
                      for name, reqs in optional.items()}
    for reqs in extras.values():
        assert not set(reqs) & set(runtime), "an extra's package is listed as a runtime one"


def test_requirement_parser_normalises():
    assert _requirement("Numba_Fast >= 0.60, <1") == ("numba-fast", "<1,>=0.60")
    assert _requirement("aimc[pandas]>=0.1") == ("aimc", ">=0.1")


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading."""
    text = re.sub(r"`", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _prose(text: str) -> str:
    """The text without fenced code blocks and inline code, where links are not links."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def _anchors(path: Path) -> set[str]:
    headings = re.findall(r"^#+ (.+)$", _prose(path.read_text()), flags=re.M)
    return {_slug(h) for h in headings}


def _relative_links(path: Path):
    for target in re.findall(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)",
                             _prose(path.read_text())):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        yield target


def test_slug_follows_github():
    assert _slug("Table 3, ours beside the paper's") == "table-3-ours-beside-the-papers"
    assert _slug("Design study (`aimc design`, part of `make run`)") == \
        "design-study-aimc-design-part-of-make-run"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_and_images_point_to_existing_files(page):
    links = list(_relative_links(page))
    for target in links:
        file, _, anchor = target.partition("#")
        dest = (page.parent / file).resolve() if file else page
        assert dest.exists(), f"{page.name}: {target} does not exist"
        if anchor:
            assert anchor in _anchors(dest), f"{page.name}: no heading #{anchor} in {dest.name}"


def test_readme_links_every_doc_and_shows_a_figure():
    targets = set(_relative_links(README))
    for doc in DOCS:
        assert f"docs/{doc.name}" in targets, f"README does not link docs/{doc.name}"
    assert any(t.endswith(".png") for t in targets)


def test_readme_is_short():
    assert len(README.read_text().splitlines()) < 300


@pytest.mark.parametrize("page", DOCS, ids=lambda p: p.name)
def test_docs_python_blocks_run(page):
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)
    for code in blocks:
        exec(compile(code, str(page), "exec"), {})
