"""MkDocs hook: pages that show a file of the repository root (README.md, BENCHMARKS.md).

A page whose Markdown holds a line ``--8<-- "NAME.md"`` gets that root file in its place (the
syntax of pymdownx.snippets, which would include it verbatim). The root files link to the
documentation as ``docs/x.md`` and to each other by name, which from inside ``docs/`` would
point nowhere, so the links are re-rooted here: ``docs/x`` -> ``x`` and each root file shown on
a page -> that page. Nothing is copied into the repository: the site is built from the files
as they stand.
"""

from __future__ import annotations

import re
from pathlib import Path

#: Root file -> the page of the site that shows it.
ROOT_PAGES = {"README.md": "index.md", "BENCHMARKS.md": "benchmarks.md"}

_INCLUDE = re.compile(r'^--8<-- "([^"/]+\.md)"\s*$', re.MULTILINE)
# a Markdown link or image target: ](target) or ](target "title")
_TARGET = re.compile(r"\]\(([^)\s]+)")


def _reroot(target: str) -> str:
    if target.startswith("docs/"):
        return target[len("docs/") :]
    path, _, anchor = target.partition("#")
    if path in ROOT_PAGES:
        return ROOT_PAGES[path] + (f"#{anchor}" if anchor else "")
    return target


def _include(match: re.Match, root: Path) -> str:
    text = (root / match.group(1)).read_text(encoding="utf-8")
    return _TARGET.sub(lambda m: "](" + _reroot(m.group(1)), text)


def on_page_markdown(markdown: str, page, config, files) -> str:
    root = Path(config["config_file_path"]).parent
    return _INCLUDE.sub(lambda m: _include(m, root), markdown)
