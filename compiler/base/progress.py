"""How a long stage reports its progress: `progress(stage, done, total)`.

The CLI draws it as a bar on a terminal, the dashboard's compile screen as its own; the stages
only call it, so they know nothing of either.
"""

from __future__ import annotations

from collections.abc import Callable

Progress = Callable[[str, int, int], None]
"""progress(stage, done, total)"""
