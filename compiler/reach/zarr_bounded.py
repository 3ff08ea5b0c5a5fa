"""A reachability map's Zarr files read as any input is: regular files only, each bounded, and
every chunk decompressed into a buffer of exactly the size its metadata gives, never more.

zarr-python reads what the store holds: a FIFO as a chunk or as `zarr.json` blocks it forever, a
chunk linked to /dev/zero is read until memory runs out, a 49 KB zstd chunk of 1.5 GB of zeros
is decompressed whole, a sparse 2 GiB chunk file is read whole. A map sits in a cache other
programs (and other people, in a shared one) can write, so the compile reads it here instead:
`zarr.json` through compiler.base.safe_read, an array only in the one layout `rolecast map`
writes (Zarr v3, a regular chunk grid, the default chunk keys, `bytes` then `zstd`), each chunk
file bounded by what its decoded size can compress to, and its zstd frame declaring that very
size before a byte is decompressed (numcodecs then writes into a buffer of that size: a frame
that would hold more fails). Whatever breaks these rules is `StoreError`, in words.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from compiler.base.safe_read import (
    MAP_META_LIMIT,
    JSONError,
    ReadError,
    load_json,
    read_bytes,
)

CHUNK_LIMIT = 64 * 1024 * 1024
"""The largest decoded chunk read (a stored chunk of a map is 8 x 8 x 8 voxels of one or two
TCPs, 2 KB; the largest unit a user may choose still fits)."""
CHUNKS_LIMIT = 200_000
"""The most chunk files an array may have (a Panda's whole reach at 1 cm is 20,000 stored
chunks): each is looked for, and a grid of one-voxel chunks would be millions of look-ups."""

_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
_DTYPES = {"int16": "<i2", "float32": "<f4", "float64": "<f8"}


class StoreError(Exception):
    """A file of the store that is not what a map's file must be; the message says which."""


def metadata(path: Path) -> dict[str, Any]:
    """A `zarr.json`, bounded, as a JSON object."""
    try:
        data = load_json(read_bytes(path, limit=MAP_META_LIMIT, what="a map's metadata"))
    except ReadError as error:
        raise StoreError(f"{error.path}: {error.reason}") from None
    except JSONError as error:
        raise StoreError(f"{path}: not JSON ({error})") from None
    if not isinstance(data, dict):
        raise StoreError(f"{path}: not a JSON object")
    return data


def _compress_bound(size: int) -> int:
    """The most bytes zstd writes for `size` bytes (ZSTD_COMPRESSBOUND), plus a frame's header
    and checksum."""
    margin = (128 * 1024 - size) >> 11 if size < 128 * 1024 else 0
    return size + (size >> 8) + margin + 32


def frame_content_size(frame: bytes) -> int | None:
    """The decoded size a zstd frame declares in its header (RFC 8878, 3.1.1.1), or None when
    it is no frame or declares none."""
    if len(frame) < 6 or frame[:4] != _ZSTD_MAGIC:
        return None
    descriptor = frame[4]
    size_flag, single_segment, dictionary_flag = descriptor >> 6, (descriptor >> 5) & 1, \
        descriptor & 3
    at = 5 + (0 if single_segment else 1) + (0, 1, 2, 4)[dictionary_flag]
    width = (1 if single_segment else 0, 2, 4, 8)[size_flag]
    if width == 0 or len(frame) < at + width:
        return None
    value = int.from_bytes(frame[at:at + width], "little")
    return value + 256 if width == 2 else value


def _expect(meta: dict[str, Any], key: str, wanted: object, where: Path) -> None:
    if meta.get(key) != wanted:
        raise StoreError(f"{where}: {key} is {meta.get(key)!r}, a map's is {wanted!r}")


def _chunk_shape(meta: dict[str, Any], where: Path, dims: int) -> tuple[int, ...]:
    grid = meta.get("chunk_grid")
    shape = grid.get("configuration", {}).get("chunk_shape") \
        if isinstance(grid, dict) and grid.get("name") == "regular" \
        and isinstance(grid.get("configuration"), dict) else None
    if not (isinstance(shape, list) and len(shape) == dims
            and all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape)):
        raise StoreError(f"{where}: its chunk grid is not a regular one of {dims} axes")
    return tuple(shape)


def _codecs(meta: dict[str, Any], where: Path) -> bool:
    """Whether the chunks carry a zstd checksum; StoreError for any other codec chain."""
    codecs = meta.get("codecs")
    if not (isinstance(codecs, list) and len(codecs) == 2 and codecs[0] == {
            "name": "bytes", "configuration": {"endian": "little"}}
            and isinstance(codecs[1], dict) and codecs[1].get("name") == "zstd"):
        raise StoreError(f"{where}: its codecs are {codecs!r}, a map's are bytes then zstd")
    configuration = codecs[1].get("configuration", {})
    return bool(isinstance(configuration, dict) and configuration.get("checksum"))


def _decode(data: bytes, size: int, checksum: bool, where: Path) -> bytearray:
    from numcodecs.zstd import Zstd

    declared = frame_content_size(data)
    if declared != size:
        raise StoreError(f"{where}: a chunk declaring {declared if declared is not None else 'no'}"
                         f" decoded size, not its {size:,} bytes")
    out = bytearray(size)
    try:
        Zstd(checksum=checksum).decode(data, out=out)
    except (RuntimeError, ValueError, TypeError) as error:
        raise StoreError(f"{where}: a damaged zstd chunk ({error})") from None
    return out


def read_array(store: Path, name: str, shape: tuple[int, ...], dtype: str,
               damaged: list[Path] | None = None,
               chunk: tuple[int, ...] | None = None) -> np.ndarray:
    """The array `name` of the store, of this shape and data type (and chunk shape, when
    given), its fill value where a chunk was never written. Every problem is StoreError,
    except a damaged chunk file when `damaged` is a list: the chunk is then left at the fill
    value and its file appended (a build computes it again)."""
    where = store / name / "zarr.json"
    meta = metadata(where)
    _expect(meta, "zarr_format", 3, where)
    _expect(meta, "node_type", "array", where)
    _expect(meta, "shape", list(shape), where)
    _expect(meta, "data_type", dtype, where)
    _expect(meta, "chunk_key_encoding", {"name": "default", "configuration": {"separator": "/"}},
            where)
    if meta.get("storage_transformers") not in (None, []):
        raise StoreError(f"{where}: storage transformers, which a map has none of")
    found = _chunk_shape(meta, where, len(shape))
    if chunk is not None and found != tuple(chunk):
        raise StoreError(f"{where}: chunks of {list(found)} voxels, this grid's are "
                         f"{list(chunk)}")
    chunk = found
    checksum = _codecs(meta, where)
    item = np.dtype(_DTYPES[dtype])
    size = math.prod(chunk) * item.itemsize
    if size > CHUNK_LIMIT:
        raise StoreError(f"{where}: a chunk of {chunk} ({size:,} bytes decoded), beyond the "
                         f"{CHUNK_LIMIT:,} a map's may be")
    fill = meta.get("fill_value")
    try:
        out = np.full(shape, np.nan if fill == "NaN" else fill, dtype=item)
    except (TypeError, ValueError, OverflowError):
        raise StoreError(f"{where}: fill value {fill!r} is not a {dtype}") from None
    counts = [math.ceil(n / c) for n, c in zip(shape, chunk, strict=True)]
    if math.prod(counts) > CHUNKS_LIMIT:
        raise StoreError(f"{where}: {math.prod(counts):,} chunks, beyond the {CHUNKS_LIMIT:,} a "
                         "map's may be")
    for index in np.ndindex(*counts):
        path = store.joinpath(name, "c", *(str(i) for i in index))
        try:
            data = read_bytes(path, limit=_compress_bound(size), what="a map's chunk")
        except ReadError as error:
            if error.reason == "no such file":
                continue  # never written: the fill value
            if damaged is None:
                raise StoreError(f"{error.path}: {error.reason}") from None
            damaged.append(path)
            continue
        try:
            values = np.frombuffer(_decode(data, size, checksum, path), dtype=item)
        except StoreError:
            if damaged is None:
                raise
            damaged.append(path)
            continue
        block = values.reshape(chunk)
        where_out = tuple(slice(i * c, min((i + 1) * c, n))
                          for i, c, n in zip(index, chunk, shape, strict=True))
        out[where_out] = block[tuple(slice(0, s.stop - s.start) for s in where_out)]
    return out
