"""What `rolecast run` pays to read a plan before the dashboard: the plan checked as `verify` does.

    .venv/bin/python bench/bench_run_start.py write DIR   # DIR/frame.plan.json, DIR/big.plan.json
    .venv/bin/python bench/bench_run_start.py read PLAN

`write` makes the two plans of the dashboard benchmark (the paper's frame, and the 200-task plan of
tests/exec_fixtures.py). `read` is the part of `rolecast run`'s start that reads a plan: a fresh
interpreter imports compiler.execution.start, reads the plan with `read_plan_to_run` (which
validates it strictly and runs the verifier) and builds the Session of it. Time `read` as a whole
process with an external timer, against the same command on an older checkout.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main() -> int:
    if len(sys.argv) != 3 or sys.argv[1] not in ("write", "read"):
        print(__doc__, file=sys.stderr)
        return 2
    if sys.argv[1] == "write":
        root = Path(__file__).resolve().parent.parent
        sys.path[:0] = [str(root), str(root / "tests")]
        from exec_fixtures import big_plan, frame_plan

        where = Path(sys.argv[2])
        (where / "frame.plan.json").write_text(json.dumps(frame_plan(helper=True), indent=2))
        (where / "big.plan.json").write_text(json.dumps(big_plan(200), indent=2))
        return 0
    from compiler.execution.session import Session
    from compiler.execution.start import read_plan_to_run

    session = Session(read_plan_to_run(sys.argv[2]))
    print(f"{len(session.plan.tasks)} tasks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
