"""The commands around the pipeline: `model human` (the 31-DOF worker as a URDF) and
`cache clear` (forget every reachability index and map).
"""

from __future__ import annotations

import argparse
import sys

from compiler.base.defaults import ExitCode
from compiler.cli.common import UsageError


def cmd_model_human(args: argparse.Namespace) -> int:
    """`rolecast model human`: the URDF to standard output or a file (written atomically)."""
    from compiler.bodies.human_model import check_body
    from compiler.bodies.human_urdf import human_urdf, write_human_urdf

    try:
        check_body(args.height, args.mass)
    except ValueError as error:
        raise UsageError(str(error)) from None
    if args.output is None or args.output == "-":
        sys.stdout.write(human_urdf(args.height, args.mass))
        return ExitCode.OK
    write_human_urdf(args.output, args.height, args.mass)
    return ExitCode.OK


def cmd_cache_clear(args: argparse.Namespace) -> int:
    from compiler.reach.cache import ReachCache

    cache = ReachCache()
    removed = cache.clear()
    print(
        f"removed {removed} cached reachability result{'s' if removed != 1 else ''} "
        f"from {cache.directory}"
    )
    from compiler.reach.map_catalog import clear_cached_maps

    maps, folder = clear_cached_maps()
    if maps:
        print(f"removed {maps} reachability map{'s' if maps != 1 else ''} from {folder}")
    return ExitCode.OK
