"""The AND/OR graph as text for people: an indented tree, Graphviz dot, or Mermaid."""

from __future__ import annotations

from collections.abc import Callable

from compiler.andor.graph import AndOrGraph, Hyperarc


def _stage_text(arc: Hyperarc) -> str:
    parts = []
    for stage in arc.stages:
        groups = ["+".join(g) if len(g) > 1 else g[0] for g in stage]
        parts.append(" | ".join(groups) if len(groups) > 1 else groups[0])
    return " -> ".join(parts)


def as_text(graph: AndOrGraph, chosen: set[str] | None = None) -> str:
    """The goal at the top, each alternative under the node it makes, children below it."""
    lines: list[str] = []

    def node(name: str, depth: int) -> None:
        info = graph.nodes[name]
        kind = "part" if info.is_part else "subassembly"
        alternatives = len(info.hyperarcs)
        suffix = f"  ({alternatives} alternatives)" if alternatives > 1 else ""
        in_place = "  (in place)" if not info.hyperarcs else ""
        lines.append(f"{'  ' * depth}{name} [{kind}]{suffix}{in_place}")
        for arc_name in info.hyperarcs:
            arc = graph.hyperarcs[arc_name]
            mark = ""
            if chosen is not None:
                mark = "* " if arc_name in chosen else "  "
            lines.append(f"{'  ' * (depth + 1)}{mark}{arc_name}: {_stage_text(arc)}")
            for child in arc.children:
                node(child, depth + 2)

    node(graph.goal, 0)
    return "\n".join(lines)


def _quote(text: str) -> str:
    """A DOT quoted string: backslashes and quotes escaped, so any text stays one string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _dot_id(kind: str, name: str) -> str:
    """`"node:NAME"` or `"arc:NAME"`: a node and a hyperarc of one name never share an id (a
    subassembly `feed_A` beside the feed `feed_A`), and quoting keeps every name one id."""
    return _quote(f"{kind}:{name}")


def as_dot(graph: AndOrGraph, chosen: set[str] | None = None) -> str:
    """Nodes as boxes (parts) and rounded boxes (subassemblies), hyperarcs as small points.

    Ids carry their kind; the names people read are labels, free of any rule."""
    out = ["digraph andor {", "  rankdir=BT;", "  node [fontname=Helvetica];"]
    for node in graph.nodes.values():
        shape = "box" if node.is_part else "box, style=rounded"
        out.append(f"  {_dot_id('node', node.name)} [label={_quote(node.name)}, shape={shape}];")
    for arc in graph.hyperarcs.values():
        style = ', color="red", penwidth=2' if chosen and arc.name in chosen else ""
        arc_id = _dot_id("arc", arc.name)
        label = _quote(f"{arc.name}: {_stage_text(arc)}")
        out.append(f"  {arc_id} [shape=point, xlabel={label}{style}];")
        out.append(f"  {arc_id} -> {_dot_id('node', arc.makes)} [arrowhead=normal{style}];")
        for child in arc.children:
            out.append(f"  {_dot_id('node', child)} -> {arc_id} [arrowhead=none{style}];")
    out.append("}")
    return "\n".join(out)


def _mermaid_id(kind: str, name: str) -> str:
    """A Mermaid id, unique by construction: a kind prefix (`n_` node, `h_` hyperarc), then the
    name with letters and digits kept, `_` doubled and any other character as `_HEX_`. The
    encoding is one-to-one, so two names never meet in one id (`a-b` is `a_2d_b`, `a_b` is
    `a__b`), and no id is a Mermaid keyword such as `end`."""
    out = []
    for char in name:
        if char.isascii() and char.isalnum():
            out.append(char)
        elif char == "_":
            out.append("__")
        else:
            out.append(f"_{ord(char):x}_")
    return f"{kind}_{''.join(out)}"


def _mermaid_label(text: str) -> str:
    """A label between Mermaid's quotes: a quote is written as its entity."""
    return '"' + text.replace('"', "#quot;") + '"'


def as_mermaid(graph: AndOrGraph, chosen: set[str] | None = None) -> str:
    out = ["flowchart BT"]
    for node in graph.nodes.values():
        node_id, label = _mermaid_id("n", node.name), _mermaid_label(node.name)
        out.append(f"  {node_id}[{label}]" if node.is_part else f"  {node_id}({label})")
    for arc in graph.hyperarcs.values():
        arc_id = _mermaid_id("h", arc.name)
        out.append(f"  {arc_id}{{{{{_mermaid_label(f'{arc.name}: {_stage_text(arc)}')}}}}}")
        out.append(f"  {arc_id} --> {_mermaid_id('n', arc.makes)}")
        for child in arc.children:
            out.append(f"  {_mermaid_id('n', child)} --- {arc_id}")
        if chosen and arc.name in chosen:
            out.append(f"  style {arc_id} stroke-width:3px")
    return "\n".join(out)


FORMATS: dict[str, Callable[[AndOrGraph, set[str] | None], str]] = {
    "text": as_text,
    "dot": as_dot,
    "mermaid": as_mermaid,
}
