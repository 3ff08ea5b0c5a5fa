"""The environment the tests run in is the one requirements.lock describes (issue 22).

The golden plans, the parse tables and the dashboard's snapshots are answers of particular
releases; a fresh machine resolving pyproject.toml's ranges anew got others and failed. `make
setup` installs the lock as constraints, and this test says when an environment has drifted from
it (a package installed by hand, a lock not regenerated after pyproject.toml changed).
"""

from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements.lock"
NOT_LOCKED = {"rolecast", "setuptools"}
"""The project itself, and what `python -m venv` brings by the Python's own release."""


def _name(text: str) -> str:
    return re.sub(r"[-_.]+", "-", text).lower()


def _locked() -> dict[str, str]:
    pins: dict[str, str] = {}
    for line in LOCK.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"requirements.lock: {line!r} is not NAME==VERSION"
            pins[_name(name)] = version.strip()
    return pins


def test_every_installed_distribution_is_the_locked_release() -> None:
    pins = _locked()
    installed = {_name(d.metadata["Name"]): d.version for d in metadata.distributions()}
    drifted = [f"{n} {v} (locked {pins[n]})" for n, v in sorted(installed.items())
               if n in pins and pins[n] != v]
    unlocked = [f"{n} {v}" for n, v in sorted(installed.items())
                if n not in pins and n not in NOT_LOCKED]
    assert not drifted, "installed releases other than the lock's: " + ", ".join(drifted)
    assert not unlocked, "installed but not in requirements.lock: " + ", ".join(unlocked)


def test_the_lock_holds_every_dependency_pyproject_names() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = project["dependencies"] + project["optional-dependencies"]["test"]
    named = {_name(re.split(r"[\[<>=!~ ;]", w, maxsplit=1)[0]) for w in wanted}
    pins = _locked()
    missing = sorted(n for n in named if n not in pins)
    assert not missing, "pyproject.toml names what requirements.lock lacks: " + ", ".join(missing)
