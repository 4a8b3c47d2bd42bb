"""Griffe extension: the docstrings' Sphinx roles and citations, read as the site's Markdown.

The docstrings are numpydoc, for ``help()``, numpydoc readers and doctest: they name objects
with roles (``:func:`solve_statics```, ``:class:`~mera.errors.MeraError```) and cite the paper
as ``[1]_`` / ``.. [1]``. mkdocstrings renders Markdown, where those would show literally, so
before rendering each role becomes inline code, linked to the object's entry when the API
pages show that object (an unresolved link would fail the strict build), and each citation
becomes a plain ``[1]``. The source files are not touched.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import griffe

_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj):`(~?)([^`<>]+)`")
_CITATION = re.compile(r"\[(\d+)\]_")
_FOOTNOTE = re.compile(r"^(\s*)\.\. \[(\d+)\]", re.MULTILINE)
_API_PAGES = Path(__file__).resolve().parent.parent / "api"


def _shown_modules() -> tuple[set[str], set[str]]:
    """Modules whose members the API pages render, and modules shown without members."""
    with_members, bare = set(), set()
    for page in _API_PAGES.glob("*.md"):
        lines = page.read_text(encoding="utf-8").splitlines()
        for i, line in enumerate(lines):
            if line.startswith("::: "):
                options = " ".join(lines[i + 1 : i + 3])
                (bare if "members: false" in options else with_members).add(line[4:].strip())
    return with_members, bare


class SphinxRoles(griffe.Extension):
    """Rewrites every docstring of the loaded package (see the module notes)."""

    def __init__(self) -> None:
        super().__init__()
        self.with_members, self.bare = _shown_modules()

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        self._walk(pkg, pkg)

    on_package_loaded = on_package  # the hook's name before griffe 2

    def _walk(self, obj: griffe.Object, root: griffe.Module) -> None:
        if obj.docstring is not None:
            obj.docstring.value = self._rewrite(obj.docstring.value, obj, root)
        for member in obj.members.values():
            if not member.is_alias and member.parent is obj:
                self._walk(member, root)

    def _rewrite(self, text: str, context: griffe.Object, root: griffe.Module) -> str:
        def role(match: re.Match) -> str:
            short, name = match.group(1) == "~", match.group(2).strip()
            shown = name.rsplit(".", 1)[-1] if short else name
            target = self._target(name, context, root)
            return f"[`{shown}`][{target}]" if target else f"`{shown}`"

        text = _ROLE.sub(role, text)
        text = _CITATION.sub(r"[\1]", text)
        return _FOOTNOTE.sub(r"\1[\2]", text)

    def _target(self, name: str, context: griffe.Object, root: griffe.Module) -> str | None:
        """The path of the object ``name`` names from ``context``, if the site shows it."""
        scopes = [context] + [p for p in _parents(context)]
        candidates = [name] + [f"{scope.path}.{name}" for scope in scopes]
        for path in candidates:
            found = _lookup(root, path)
            if found is not None:
                return path if self._shown(found) else None
        return None

    def _shown(self, obj: griffe.Object) -> bool:
        """Whether an API page renders ``obj`` (an entry autorefs can link to)."""
        if obj.is_module:
            return obj.path in self.with_members or obj.path in self.bare
        chain = [obj] + [p for p in _parents(obj) if not p.is_module]
        module = obj.module.path
        return module in self.with_members and all(
            not o.name.startswith("_") and o.docstring is not None for o in chain
        )


def _parents(obj: griffe.Object):
    parent = obj.parent
    while parent is not None:
        yield parent
        parent = parent.parent


def _lookup(root: griffe.Module, path: str) -> griffe.Object | None:
    """The object at a dotted path under ``root`` (aliases followed to their target)."""
    if path != root.path and not path.startswith(root.path + "."):
        return None
    try:
        found = root if path == root.path else root[path[len(root.path) + 1 :]]
        return found.final_target if found.is_alias else found
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
