"""`python -m compiler ARGS`: the `rolecast` command, for an environment without its script."""

from __future__ import annotations

import sys

from compiler.cli import main

if __name__ == "__main__":
    sys.exit(main())
