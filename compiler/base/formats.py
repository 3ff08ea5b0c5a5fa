"""The files rolecast writes say what they are: a `format` name and a `version` at the top level
(a plan, a run log's header). Reading one is the same steps for each: bounded JSON, then the
name, then the version checked by its type too (`True == 1` in Python, and a model's
`Literal[1]` would take `true`); only the words of the refusals differ.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from compiler.base.safe_read import ControlCharacter, JSONError, load_json


class FormatError(ValueError):
    """A document that is not JSON, not this format, or another version: said in words."""


@dataclass(frozen=True)
class VersionedJSON:
    """One kind of document, and how a refusal of each kind is worded."""

    name: str
    """The `format` it must say."""
    version: int
    not_json: str
    """The refusal of text that is not JSON; `{error}` is what the parser said."""
    not_this: str
    """The refusal of JSON that is not this format."""
    other_version: str
    """The refusal of another version; `{found!r}` is the version it says."""

    def load(self, raw: str | bytes) -> dict[str, Any]:
        """The document's top-level object; FormatError for anything else."""
        try:
            data = load_json(raw)
        except ControlCharacter as error:
            raise FormatError(str(error)) from None
        except JSONError as error:
            raise FormatError(self.not_json.format(error=error)) from None
        if not isinstance(data, dict) or data.get("format") != self.name:
            raise FormatError(self.not_this)
        found = data.get("version")
        if type(found) is not int or found != self.version:
            raise FormatError(self.other_version.format(found=found))
        return data
