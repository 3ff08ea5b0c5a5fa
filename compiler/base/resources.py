"""Where the project's shipped files live, in a checkout and in an installed wheel alike.

A wheel carries `specs/` and `robots/` inside the package as `compiler/_data/`; an editable install
or a checkout finds them beside the package. Nothing else in rolecast should guess paths.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent.parent
"""The `compiler` package folder (this module sits in compiler/base/)."""


def _data_dir(name: str) -> Path:
    installed = _PACKAGE / "_data" / name
    if installed.is_dir():
        return installed
    return _PACKAGE.parent / name


def specs_dir() -> Path:
    """The project's reusable `.asm` modules (`import "panda"` finds specs/panda.asm here)."""
    return _data_dir("specs")


def robots_dir() -> Path:
    """The project's URDF models (`urdf "panda"` finds robots/panda.urdf here)."""
    return _data_dir("robots")


def display_path(path: str | Path) -> str:
    """How a file is named in output meant to travel (a plan): `robots/NAME.urdf` for a shipped
    model, else relative to the working directory when it lies below it, else absolute."""
    file = Path(path).resolve()
    for root in (robots_dir(), specs_dir()):
        try:
            return str(Path(root.name) / file.relative_to(root.resolve()))
        except ValueError:
            pass
    try:
        return str(file.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(file)


def plan_urdf(name: str, folder: Path | None = None) -> Path:
    """The file a plan's `urdf` names: a user's own relative to the plan's `folder` (its file's;
    the working directory when None), a shipped model as `robots/NAME.urdf` wherever rolecast
    is installed: the inverse of `display_path` and of the plan writer's relocation."""
    named = Path(name)
    path = (folder or Path.cwd()) / named
    if path.is_file():
        return path
    if named.parts and named.parts[0] == robots_dir().name:
        shipped = robots_dir().joinpath(*named.parts[1:])
        if shipped.is_file():
            return shipped
    raise FileNotFoundError(f"the plan's URDF {name} is not found")
