"""`rolecast run --headless`'s events are a documented stream (issues 20 and 22): each line is the
log's event, a start names the agent of every task it starts, and every event that ends a task
or the run carries each agent's V, the value the dashboard shows; `rolecast schema --events` is
the contract and every line validates against it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import jsonschema
from exec_fixtures import frame_plan

from compiler.execution.stream import SHOWS_V, STREAM, events_json_schema

ROOT = Path(__file__).resolve().parents[1]


def _rolecast(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cwd / "cache"))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def test_every_line_is_the_logs_event_with_agents_and_V(tmp_path: Path) -> None:
    plan = tmp_path / "frame.plan.json"
    data = frame_plan()
    plan.write_text(json.dumps(data))
    done = _rolecast("run", str(plan), "--headless", "--shift", "2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = [json.loads(x) for x in done.stdout.splitlines()]
    logged = [json.loads(x) for x in plan.with_name("frame.plan.log").read_text().splitlines()]
    assert len(lines) == len(logged) - 1
    agents_of = {t["name"]: t["agent"] for t in data["tasks"] if t["agent"]}
    names = {a["name"] for a in data["agents"]}
    seen = set()
    schema = events_json_schema()
    for line, event in zip(lines, logged[1:], strict=True):
        STREAM.validate_python(line)
        jsonschema.validate(line, schema)
        seen.add(line["type"])
        assert {k: v for k, v in line.items() if k not in ("agents", "V")} == event
        if line["type"] == "start":
            assert line["agents"] == {t: agents_of[t] for t in line["tasks"]}
        if line["type"] in SHOWS_V:
            assert set(line["V"]) == names and all(0.0 <= v <= 1.0 for v in line["V"].values())
    assert {"start", "await", "ack", "cycle", "end"} <= seen
    assert max(lines[-1]["V"].values()) > 0.0  # a shift's end: somebody worked


def test_the_schema_of_the_stream_has_its_id_and_every_event_type(tmp_path: Path) -> None:
    done = _rolecast("schema", "--events", cwd=tmp_path)
    assert done.returncode == 0
    schema = json.loads(done.stdout)
    assert schema["$id"] == "urn:rolecast:run-events:1"
    types = {d["properties"]["type"]["const"] for d in schema["$defs"].values()
             if "type" in d.get("properties", {})}
    assert types == {"start", "await", "done", "ack", "warn", "reject", "accept", "replan",
                     "replan_failed", "cycle", "stop", "end"}
