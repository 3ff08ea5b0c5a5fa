"""The scene a `rolecast view` serves, read as its browser client receives it.

A test connects to the view's websocket exactly as viser's web client does (the subprotocol
names the viser version), decodes every message of the replay the server sends a new client
(zstd-compressed msgpack, numpy arrays as raw buffers after it, viser's wire format) until the
replay's end marker, and applies them in order: scene nodes created, moved, turned, shown or
hidden, and GUI components created or updated. What comes out is what a browser would draw.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import msgspec
import numpy as np
import zstandard


@dataclass
class Node:
    kind: str
    props: dict[str, Any]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    visible: bool = True


@dataclass
class SceneState:
    nodes: dict[str, Node] = field(default_factory=dict)
    gui: dict[str, dict[str, Any]] = field(default_factory=dict)
    """uuid -> the component's props (label, value, options, content...)"""
    types: list[str] = field(default_factory=list)
    camera: dict[str, Any] = field(default_factory=dict)
    """The initial camera the page opens with: position, look_at, fov (the latter in radians,
    when the server set one)."""

    def under(self, prefix: str) -> dict[str, Node]:
        return {name: node for name, node in self.nodes.items() if name.startswith(prefix)}

    def gui_by_label(self, label: str) -> dict[str, Any]:
        return next(props for props in self.gui.values() if props.get("label") == label)


def _resolve(value: Any, buffers: list[memoryview]) -> Any:
    if isinstance(value, dict):
        if "__binary_index" in value and "dtype" in value:
            return np.frombuffer(buffers[value["__binary_index"]], dtype=value["dtype"])
        return {k: _resolve(v, buffers) for k, v in value.items()}
    if isinstance(value, list):
        return [_resolve(v, buffers) for v in value]
    return value


def _decode(frame: bytes) -> list[dict[str, Any]]:
    inner_size = int.from_bytes(frame[:8], "little")
    compressed_size = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16:16 + compressed_size],
                                                    max_output_size=inner_size)
    payload = msgspec.msgpack.decode(inner)
    offset = 16 + compressed_size
    buffers: list[memoryview] = []
    view = memoryview(frame)
    for length in payload["binaryBufferLengths"]:
        offset += (8 - offset % 8) % 8
        buffers.append(view[offset:offset + length])
        offset += length
    return [_resolve(m, buffers) for m in payload["messages"]]


def _apply(state: SceneState, message: dict[str, Any]) -> bool:
    """Apply one message; True at the end of the replay."""
    kind = message.get("type", "")
    state.types.append(kind)
    if kind == "ReplayDoneMessage":
        return True
    name = message.get("name")
    if kind == "SetCameraPositionMessage":
        state.camera["position"] = tuple(message["position"])
    elif kind == "SetCameraLookAtMessage":
        state.camera["look_at"] = tuple(message["look_at"])
    elif kind == "SetCameraFovMessage":
        state.camera["fov"] = float(message["fov"])
    elif kind == "RemoveSceneNodeMessage":
        state.nodes.pop(name, None)
    elif kind == "SetPositionMessage" and name in state.nodes:
        state.nodes[name].position = tuple(message["position"])  # type: ignore[assignment]
    elif kind == "SetOrientationMessage" and name in state.nodes:
        state.nodes[name].wxyz = tuple(message["wxyz"])  # type: ignore[assignment]
    elif kind == "SetSceneNodeVisibilityMessage" and name in state.nodes:
        state.nodes[name].visible = bool(message["visible"])
    elif kind == "SceneNodeUpdateMessage" and name in state.nodes:
        state.nodes[name].props.update(message.get("updates", {}))
    elif kind == "GuiUpdateMessage":
        state.gui.setdefault(message["uuid"], {}).update(message.get("updates", {}))
    elif kind.startswith("Gui") and "uuid" in message:
        props = dict(message.get("props", {}))
        props.update({k: v for k, v in message.items() if k not in ("props", "type")})
        state.gui[message["uuid"]] = props
    elif name is not None and "props" in message:
        state.nodes[name] = Node(kind, dict(message["props"]))
    return False


def read_scene(port: int, timeout: float = 20.0) -> SceneState:
    """Connect as a viser client, take the replay of the whole scene, disconnect."""
    import viser
    from websockets.sync.client import connect

    state = SceneState()
    deadline = time.monotonic() + timeout
    with connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"],
                 max_size=None, open_timeout=timeout) as socket:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("the view's replay did not end")
            frame = socket.recv(timeout=left)
            assert isinstance(frame, bytes)
            if any(_apply(state, m) for m in _decode(frame)):
                return state
