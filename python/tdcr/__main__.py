"""``python -m tdcr``: see :mod:`tdcr.cli` (``python -m tdcr demo --help``)."""

from __future__ import annotations

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
