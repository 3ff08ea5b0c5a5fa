"""What the picture tests share: reading a report's charts back out of its HTML, the browser."""

from __future__ import annotations

import atexit
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
from functools import lru_cache
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

from compiler.pictures.browser import find_chromium

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = find_chromium()
needs_browser = pytest.mark.skipif(
    CHROMIUM is None,
    reason="Chromium is not installed (Debian: apt-get install -y chromium; `make test` installs "
    "it): the report and the view are not checked in a real browser here")


def figures_of(html: str) -> dict[str, dict[str, Any]]:
    """Every `Plotly.newPlot(id, data, layout, config)` of a page: id -> {data, layout}."""
    decoder = json.JSONDecoder()
    out: dict[str, dict[str, Any]] = {}
    for match in re.finditer(r"Plotly\.newPlot\(\s*", html):
        at = match.end()
        div, at = decoder.raw_decode(html, at)
        at = html.index(",", at) + 1
        data, at = decoder.raw_decode(html, _skip(html, at))
        at = html.index(",", at) + 1
        layout, at = decoder.raw_decode(html, _skip(html, at))
        out[div] = {"data": data, "layout": layout}
    return out


def _skip(text: str, at: int) -> int:
    while text[at].isspace():
        at += 1
    return at


class Tables(HTMLParser):
    """The text of every table cell, row by row, with the row's and the cell's attributes."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: list[dict[str, Any]] = []
        self._row: list[dict[str, Any]] | None = None
        self._cell: dict[str, Any] | None = None
        self.sections: list[dict[str, Any]] = []
        self.scripts_with_src: list[str] = []
        self.links: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "table":
            self.tables.append({"class": a.get("class", ""), "rows": []})
        elif tag == "tr" and self.tables:
            self._row = []
            self.tables[-1]["rows"].append({"attrs": a, "cells": self._row})
        elif tag in ("td", "th") and self._row is not None:
            self._cell = {"attrs": a, "text": []}
            self._row.append(self._cell)
        elif tag == "section":
            self.sections.append(a)
        if tag == "script" and a.get("src"):
            self.scripts_with_src.append(a["src"])
        if tag in ("link", "img", "iframe") and (a.get("href") or a.get("src")):
            self.links.append(a.get("href") or a.get("src") or "")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th"):
            self._cell = None
        elif tag == "tr":
            self._row = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell["text"].append(data)


def element_text(html: str, ident: str) -> str:
    """The text inside the element with this id (no nested tags of the same name)."""
    match = re.search(rf'id="{re.escape(ident)}"[^>]*>(.*?)</(\w+)>', html, re.S)
    assert match is not None, f"no element with id {ident}"
    return re.sub(r"<[^>]+>", "", match.group(1)).strip()


def cell_text(cell: dict[str, Any]) -> str:
    return "".join(cell["text"]).strip()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@lru_cache(maxsize=1)
def cache_dir() -> Path:
    """One reachability cache for every picture test of this run (removed at exit)."""
    folder = Path(tempfile.mkdtemp(prefix="rolecast-pictures-cache-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return folder


def env() -> dict[str, str]:
    return dict(os.environ, ROLECAST_CACHE_DIR=str(cache_dir()))


def rolecast(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """The command, as a user runs it, with the picture tests' cache."""
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, env=env())


@lru_cache(maxsize=8)
def compiled(example: str) -> Path:
    """examples/EXAMPLE.asm compiled once per run, by `rolecast compile`."""
    folder = cache_dir() / "plans"
    folder.mkdir(exist_ok=True)
    target = folder / f"{example}.plan.json"
    done = rolecast("compile", f"examples/{example}.asm", "-o", str(target))
    assert done.returncode == 0, done.stderr
    return target
