"""The one base of every pydantic model of the compiler: frozen, and strict about its keys.

Frozen because a stage hands its result on and never changes it afterwards; `extra="forbid"`
because a misspelt key in a plan file or a cache entry is a mistake to report, not to drop.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class FileModel(Model):
    """A model of a file other tools read (the plan, the shift): a key is accepted by its JSON
    name (`from`) or its field name (`from_`), and written by its JSON name."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_by_name=True,
                              validate_by_alias=True, serialize_by_alias=True)
