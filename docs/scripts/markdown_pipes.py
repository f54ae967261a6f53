"""Markdown tables that read the same on GitHub and on the site: ``\\|`` inside code spans.

GitHub needs a pipe inside a table cell escaped even within a code span (`` `\\|x\\|` ``) and
shows it as ``|``; Python-Markdown keeps the backslash in code. :func:`unescape_table_pipes` drops
it, in table rows only. ``mkdocs.yml`` runs it on every page (``hooks:``), and the griffe extension
``griffe_rest_roles.py`` on every docstring.
"""

from __future__ import annotations

import re
from typing import Any

#: A code span: a run of backticks, the code, the same run.
CODE_SPAN = re.compile(r"(`+)(.+?)\1")


def unescape_table_pipes(markdown: str) -> str:
    """``\\|`` -> ``|`` inside the code spans of table rows (lines that start with ``|``)."""
    def fix_row(line: str) -> str:
        if not line.lstrip().startswith("|") or "\\|" not in line:
            return line
        return CODE_SPAN.sub(lambda m: m.group(1) + m.group(2).replace("\\|", "|") + m.group(1), line)

    return "\n".join(fix_row(line) for line in markdown.split("\n"))


def on_page_markdown(markdown: str, **kwargs: Any) -> str:
    """The MkDocs hook."""
    return unescape_table_pipes(markdown)
