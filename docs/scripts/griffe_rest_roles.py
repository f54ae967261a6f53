"""A griffe extension for the API pages: the reST bits of this project's docstrings, as Markdown.

mkdocstrings parses the ``:param x:`` / ``:return:`` fields itself (``docstring_style: sphinx``);
the rest of a docstring is rendered as Markdown. This extension, named in ``mkdocs.yml``, turns
the three reST constructs the code uses into their Markdown equivalents before that happens:

* cross-reference roles, ``:class:`~gym_spacearm.rewards.RewardConfig``` and the like, become
  links to the object's API entry when it is documented on the site (``[`RewardConfig`][...]``,
  resolved by mkdocs-autorefs), and inline code otherwise (``torch.autograd.Function``);
* ``.. code-block:: text`` directives become fenced code blocks;
* ``#:`` comments above a module or class attribute (Sphinx's attribute docs) become that
  attribute's docstring, so constants such as ``DEFAULT_STAGES`` appear on the API pages.

It changes nothing in the code; it only reads it.
"""

from __future__ import annotations

import re
import textwrap
from typing import Any

import griffe

#: ``:role:`target``` or ``:role:`title <target>```, with an optional ``~`` (show the last part).
ROLE = re.compile(r":(?:py:)?(?:class|func|meth|data|attr|mod|obj|exc|const):`(~?)([^`<]+?)(?:\s*<([^>]+)>)?`")
#: ``.. code-block:: lang`` (or ``.. code::``) at any indentation.
CODE_BLOCK = re.compile(r"^(\s*)\.\. code(?:-block)?::\s*(\S*)\s*$")
#: The packages whose objects have API pages.
DOCUMENTED_PACKAGES = ("gym_spacearm", "sb3_snn")


def _attribute_comment(attribute: griffe.Attribute) -> str | None:
    """The ``#:`` comment lines right above ``attribute``'s assignment, or None."""
    try:
        lines = attribute.module.lines           # the whole file (a class's own .lines is a slice)
    except (AttributeError, ValueError):
        return None
    if not lines or attribute.lineno is None or attribute.lineno > len(lines):
        return None
    found = []
    index = attribute.lineno - 2          # the line above the assignment (lineno is 1-based)
    while index >= 0 and lines[index].lstrip().startswith("#:"):
        found.append(lines[index].lstrip()[2:].strip())
        index -= 1
    return "\n".join(reversed(found)) or None


class RestToMarkdown(griffe.Extension):
    """Rewrite reST roles and directives as Markdown, and read ``#:`` attribute comments."""

    def __init__(self) -> None:
        super().__init__()
        self._objects: list[griffe.Object] = []

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if isinstance(obj, griffe.Attribute) and obj.docstring is None:
            text = _attribute_comment(obj)
            if text:
                obj.docstring = griffe.Docstring(text, lineno=obj.lineno, parent=obj)
        if obj.docstring is not None:
            self._objects.append(obj)

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        # Runs once the package's whole tree exists. The other documented package is loaded too, so
        # that cross-references between the two resolve whichever page is rendered first.
        for name in DOCUMENTED_PACKAGES:
            if name not in loader.modules_collection.members:
                loader.load(name)
        mine = [obj for obj in self._objects if obj.package is pkg]
        self._objects = [obj for obj in self._objects if obj.package is not pkg]
        for obj in mine:
            obj.docstring.value = self._convert(obj.docstring.value, obj, loader)

    # ------------------------------------------------------------------ conversion
    def _convert(self, text: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str:
        text = ROLE.sub(lambda m: self._role(m, obj, loader), text)
        return self._code_blocks(text)

    def _role(self, match: re.Match[str], obj: griffe.Object, loader: griffe.GriffeLoader) -> str:
        tilde, first, second = match.groups()
        target = (second or first).strip().rstrip("()")
        title = first.strip() if second else (target.rsplit(".", 1)[-1] if tilde else target)
        resolved = self._resolve(target, obj, loader)
        code = f"`{title}`"
        return f"[{code}][{resolved}]" if resolved else code

    @staticmethod
    def _resolve(target: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str | None:
        """The canonical path of ``target`` if it is a documented object of this project."""
        scopes = [target]
        scope: griffe.Object | None = obj
        while scope is not None:                      # relative names: the class, then the module
            scopes.append(f"{scope.path}.{target}")
            scope = scope.parent
        for path in scopes:
            if not path.startswith(DOCUMENTED_PACKAGES):
                continue
            try:
                found = loader.modules_collection.get_member(path)
            except (KeyError, ValueError, griffe.AliasResolutionError):
                continue
            try:
                final = found.final_target if found.is_alias else found
            except griffe.AliasResolutionError:
                continue
            if final.docstring is None or any(part.startswith("_") for part in final.path.split(".")):
                return None                           # not rendered on the API pages
            return final.path
        return None

    @staticmethod
    def _code_blocks(text: str) -> str:
        lines = text.splitlines()
        out: list[str] = []
        i = 0
        while i < len(lines):
            match = CODE_BLOCK.match(lines[i])
            if not match:
                out.append(lines[i])
                i += 1
                continue
            indent, language = match.groups()
            i += 1
            block: list[str] = []
            while i < len(lines) and (not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > len(indent)):
                block.append(lines[i])
                i += 1
            while block and not block[-1].strip():
                block.pop()
            body = textwrap.dedent("\n".join(block)).strip("\n")
            out += [f"{indent}```{language}", *(indent + line for line in body.splitlines()), f"{indent}```", ""]
        return "\n".join(out)
