"""`python -m compiler.cli ARGS`: the `rolecast` command, as the tests and scripts run it."""

from __future__ import annotations

import sys

from compiler.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
