"""A compile reads its spec once (issue 20).

`rolecast compile` and `rolecast costs` loaded the spec to check it was an assembly, then the
pipeline loaded it again from its path: every file of it parsed twice. `verify --spec` loaded it
once for the exact costs and once more for the costs from maps.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import pytest

import compiler.language.imports as imports
from compiler.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "tests" / "cells" / "carry.asm"


@pytest.fixture
def parsed(monkeypatch: pytest.MonkeyPatch) -> Counter[str]:
    """How many times each file was parsed."""
    seen: Counter[str] = Counter()
    real = imports.parse_bytes

    def counting(data: bytes, file: str) -> Any:
        seen[file] += 1
        return real(data, file)

    monkeypatch.setattr(imports, "parse_bytes", counting)
    return seen


@pytest.mark.parametrize("command", ["compile", "costs"])
def test_every_file_of_the_spec_is_parsed_once(command: str, parsed: Counter[str],
                                               tmp_path: Path) -> None:
    argv = [command, str(SPEC)] + (["-o", str(tmp_path / "p.json")] if command == "compile"
                                   else [])
    assert main(argv) == 0
    assert parsed, "the spec was never parsed: the counter no longer sees the parser"
    assert set(parsed.values()) == {1}, dict(parsed)
