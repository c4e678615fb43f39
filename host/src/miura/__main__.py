"""``python -m miura`` runs the ``miura`` command line."""

from __future__ import annotations

import sys

from miura.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
