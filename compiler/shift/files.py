"""Reading and writing the shift file: the one place its JSON becomes the Shift model and back.

Written atomically (a reader sees the old file or the new one), read as any input is (a regular
file of bounded size, bounded integers and nesting) and validated strictly, as a plan is.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from compiler.base.atomic import write_text_atomic
from compiler.base.formats import FormatError, VersionedJSON
from compiler.base.safe_read import PLAN_LIMIT, ReadError, read_bytes
from compiler.shift.model import FORMAT, VERSION, Shift, ShiftFileError

SHIFT_FILE = VersionedJSON(
    FORMAT, VERSION, not_json="not a shift file: not JSON ({error})",
    not_this=f'not a rolecast shift (no "format": "{FORMAT}")',
    other_version=f"a rolecast shift of version {{found!r}}; this rolecast reads version "
    f"{VERSION}")


def write_shift(shift: Shift, path: str | Path) -> None:
    write_text_atomic(path, shift.to_json())


def read_shift(path: str | Path) -> Shift:
    """A shift file; ShiftFileError says plainly what is wrong with anything else."""
    where = str(path)
    try:
        raw = read_bytes(path, limit=PLAN_LIMIT, what="a shift file")
    except ReadError as error:
        raise ShiftFileError(f"{where}: cannot read the shift file: {error.reason}") from None
    try:
        data = SHIFT_FILE.load(raw)
    except FormatError as error:
        raise ShiftFileError(f"{where}: {error}") from None
    try:
        return Shift.model_validate(data, strict=True)
    except ValidationError as error:
        first = error.errors()[0]
        place = ".".join(str(p) for p in first["loc"]) or "(top)"
        raise ShiftFileError(f"{where}: a corrupt rolecast shift: {place}: {first['msg']}"
                             ) from None
