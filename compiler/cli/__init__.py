"""The `rolecast` command line (the top of the pipeline): `main` parses and dispatches; each group
of subcommands is a module of its own."""

from __future__ import annotations

from compiler.cli.main import main

__all__ = ["main"]
