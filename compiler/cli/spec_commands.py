"""The commands that read a spec and stop before any cost: `check`, `graph` and `fmt`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from compiler.base.defaults import ExitCode
from compiler.cli.common import STDIN, UsageError, check_spec_path, load_checked


def cmd_check(args: argparse.Namespace) -> int:
    loaded = load_checked(args.spec, args.include)
    spec, graph = loaded.spec, loaded.graph
    if not spec.assembly.name:
        print(f"{spec.path}: ok (a module: no assembly of its own)")
        print(f"  agent types {len(spec.types):>3}  "
              + (", ".join(f"{t.name} ({t.kind})" for t in spec.types.values()) or "-"))
        print(f"  poses       {len(spec.poses):>3}  {', '.join(spec.poses) or '-'}")
        print(f"  parts       {len(spec.parts):>3}  {', '.join(spec.parts) or '-'}")
        return ExitCode.OK
    from compiler.bodies.agents import load_agent_models

    models = load_agent_models(spec)
    agents = ", ".join(f"{a.name} ({a.type}, {a.kind})" for a in spec.agents.values())
    print(f"{spec.path}: ok")
    print(f"  parts      {len(spec.parts):>3}  {', '.join(spec.parts)}")
    print(f"  agents     {len(spec.agents):>3}  {agents}")
    for name, entry in models.items():
        how = "named in the spec" if entry.agent.tcp else "the default rule"
        print(f"  tcp             {name}: {', '.join(entry.tcps)} ({how})")
    print(f"  nodes      {len(graph.nodes):>3}  goal {graph.goal}")
    print(
        f"  OR nodes   {len(graph.or_nodes()):>3}  {', '.join(graph.or_nodes()) or '-'}"
        "  (nodes with alternatives)"
    )
    print(f"  hyperarcs  {len(graph.hyperarcs):>3}")
    print(f"  tasks      {len(graph.tasks):>3}")
    return ExitCode.OK


def cmd_graph(args: argparse.Namespace) -> int:
    from compiler.andor.views import FORMATS

    graph = load_checked(args.spec, args.include, assembly=True).graph
    print(FORMATS[args.format](graph, None))
    return ExitCode.OK


def cmd_fmt(args: argparse.Namespace) -> int:
    from compiler.base.safe_read import SPEC_LIMIT, ReadError, read_bytes
    from compiler.language.fmt import format_text
    from compiler.language.imports import STDIN_NAME, stdin_bytes
    from compiler.language.parse import decode

    check_spec_path(args.spec)
    if args.spec == STDIN and args.write:
        raise UsageError("fmt --write needs a file; standard input is formatted to standard "
                         "output")
    path = Path(args.spec)
    name = STDIN_NAME if args.spec == STDIN else args.spec
    if args.spec == STDIN:
        data = stdin_bytes()
    else:
        try:
            data = read_bytes(path, limit=SPEC_LIMIT, what="a spec")
        except ReadError as error:
            print(f"rolecast: error: {error}", file=sys.stderr)
            return ExitCode.INVALID
    text = decode(data, name)
    formatted = format_text(text, name)
    if args.check:
        if formatted != text:
            print(f"rolecast: error: {name} is not in canonical layout (run `rolecast fmt "
                  "--write`)", file=sys.stderr)
            return ExitCode.INVALID
        return ExitCode.OK
    if args.write:
        from compiler.base.atomic import write_text_atomic

        write_text_atomic(path, formatted)
        return ExitCode.OK
    sys.stdout.write(formatted)
    return ExitCode.OK
