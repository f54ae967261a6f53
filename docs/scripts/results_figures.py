"""The figures under ``results/`` on the site, from the one copy there: no duplicates in ``docs/``.

A page links a result's figure the way GitHub resolves it from the page's own folder, e.g.
``![success](../results/study_microgravity/success.png)`` in ``docs/results.md``. :func:`on_files` adds every
image under ``results/`` to the site at ``results/...`` (a virtual file backed by the one in
``results/``), and :func:`on_page_markdown` drops the one ``../`` that leads out of ``docs/``, so
MkDocs resolves the same link to that file (and its link check still catches a missing one).
``mkdocs.yml`` runs both (``hooks:``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
#: The image types a page may show from ``results/``.
IMAGE_SUFFIXES = (".png", ".gif", ".svg", ".jpg")


def on_files(files: Files, config: Any, **kwargs: Any) -> Files:
    """Add ``results/**/<image>`` to the site at ``results/**/<image>``."""
    for path in sorted((ROOT / "results").rglob("*")):
        if path.suffix in IMAGE_SUFFIXES and path.is_file():
            src_uri = path.relative_to(ROOT).as_posix()
            files.append(File.generated(config, src_uri, abs_src_path=str(path)))
    return files


def site_links(markdown: str, depth: int) -> str:
    """``(../ x (depth + 1))results/`` -> ``(../ x depth)results/`` in Markdown links and images."""
    return re.sub(r"\]\(((?:\.\./)+)results/", lambda m: "](" + (
        "../" * depth if m.group(1) == "../" * (depth + 1) else m.group(1)) + "results/", markdown)


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    """The MkDocs hook: a page at ``docs/a/b.md`` has depth 1."""
    return site_links(markdown, page.file.src_uri.count("/"))
