"""mkdocs hooks for the docs site (mkdocs.yml ``hooks:``).

* The home page is the README (``docs/index.md`` is a placeholder), whose links are relative to
  the repository root: they are rewritten to the site's pages.
* Docstring warnings that griffe reports for files listed in ``DOCSTRING_WARNINGS_TOLERATED``
  are shown as INFO instead of failing ``mkdocs build --strict``. Keep the list empty: it holds
  only files whose docstrings are being rewritten elsewhere, until that lands.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path
from typing import Any

DOCSTRING_WARNINGS_TOLERATED: tuple[str, ...] = ()

README_LINKS = {
    "docs/": "",
    "benchmarks/results.md": "benchmarks.md",
    "benchmarks/profiling.md": "benchmarks.md",
}


class _Tolerate(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno == logging.WARNING and any(
            str(record.msg).startswith(p) or p in record.getMessage() for p in DOCSTRING_WARNINGS_TOLERATED
        ):
            record.levelno, record.levelname = logging.INFO, "INFO"
        return True


def on_startup(**kwargs: Any) -> None:
    for name in ("griffe", "mkdocs.plugins.griffe", "mkdocs.plugins.mkdocstrings_handlers.python"):
        logging.getLogger(name).addFilter(_Tolerate())


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    if page.file.src_uri != "index.md":
        return markdown
    markdown = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    for old, new in README_LINKS.items():
        markdown = re.sub(r"\]\(" + re.escape(old), "](" + new, markdown)
    return markdown
