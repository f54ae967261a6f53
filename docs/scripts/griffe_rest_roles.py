"""A griffe extension for the API pages: the reST bits of this project's docstrings, as Markdown.

mkdocstrings parses the ``:param x:`` / ``:return:`` fields itself (``docstring_style: sphinx``);
the rest of a docstring is rendered as Markdown. This extension, named in ``mkdocs.yml``, turns
the three reST constructs the code uses into their Markdown equivalents before that happens:

* cross-reference roles, ``:class:`~gym_spacearm.rewards.RewardConfig``` and the like, become
  links to the object's API entry when it is documented on the site (its module has a page in
  ``docs/api/`` and it has a docstring: ``[`RewardConfig`][...]``, resolved by mkdocs-autorefs),
  and inline code otherwise (``torch.autograd.Function``);
* ``.. code-block:: text`` directives become fenced code blocks, and the ``::`` that announces a
  literal block becomes ``:`` (the indented block is already a Markdown code block);
* ``#:`` comments above a module or class attribute (Sphinx's attribute docs), and the trailing
  comment of a one-line class attribute (a dataclass field such as ``RewardConfig.lambda_1``),
  become that attribute's docstring, so they appear on the API pages;
* ``\\|`` inside code spans of table rows becomes ``|`` (see ``markdown_pipes.py``).

It changes nothing in the code; it only reads it.
"""

from __future__ import annotations

import re
import sys
import textwrap
from pathlib import Path
from typing import Any

import griffe

sys.path.insert(0, str(Path(__file__).parent))
from markdown_pipes import unescape_table_pipes  # noqa: E402

#: ``:role:`target``` or ``:role:`title <target>```, with an optional ``~`` (show the last part).
ROLE = re.compile(r":(?:py:)?(?:class|func|meth|data|attr|mod|obj|exc|const):`(~?)([^`<]+?)(?:\s*<([^>]+)>)?`")
#: ``.. code-block:: lang`` (or ``.. code::``) at any indentation.
CODE_BLOCK = re.compile(r"^(\s*)\.\. code(?:-block)?::\s*(\S*)\s*$")
#: A one-line class attribute's trailing comment (the fields of ``RewardConfig`` and the like).
TRAILING_COMMENT = re.compile(r"^[^#'\"]*?\S\s+#\s*(.+?)\s*$")
#: The packages whose objects have API pages.
DOCUMENTED_PACKAGES = ("gym_spacearm", "sb3_snn")
#: The API pages: ``docs/api/<module>.md``, each ``::: <module>``.
API_PAGES = Path(__file__).resolve().parents[1] / "api"
#: reST's literal-block marker: ``text::`` before an indented block (Markdown's code block).
LITERAL_MARKER = re.compile(r"(\S)::(\n\s*\n)")


def documented_modules() -> set[str]:
    """The modules that have an API page (so links to their members resolve)."""
    return {page.stem for page in API_PAGES.glob("*.md")}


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
    if found:
        return "\n".join(reversed(found))
    if isinstance(attribute.parent, griffe.Class) and attribute.lineno == attribute.endlineno:
        trailing = TRAILING_COMMENT.search(lines[attribute.lineno - 1])
        if trailing:
            return trailing.group(1)
    return None


class RestToMarkdown(griffe.Extension):
    """Rewrite reST roles and directives as Markdown, and read ``#:`` attribute comments."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        # Fires when a package's tree is built, before its objects' ``on_object``: load the other
        # documented package too, so that cross-references between the two always resolve.
        for name in DOCUMENTED_PACKAGES:
            if name not in loader.modules_collection.members:
                loader.load(name)

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if isinstance(obj, griffe.Attribute) and obj.docstring is None:
            text = _attribute_comment(obj)
            if text:
                obj.docstring = griffe.Docstring(text, lineno=obj.lineno, parent=obj)
        if obj.docstring is not None and not obj.is_alias:
            obj.docstring.value = self._convert(obj.docstring.value, obj, loader)

    # ------------------------------------------------------------------ conversion
    def _convert(self, text: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str:
        text = ROLE.sub(lambda m: self._role(m, obj, loader), text)
        text = LITERAL_MARKER.sub(r"\1:\2", text)
        return unescape_table_pipes(self._code_blocks(text))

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
        pages = documented_modules()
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
            documented = final.docstring is not None or (
                isinstance(final, griffe.Attribute) and _attribute_comment(final) is not None)
            private = any(part.startswith("_") for part in final.path.split("."))
            if not documented or private or final.module.path not in pages:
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
