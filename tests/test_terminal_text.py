"""Text from files reaches the terminal as text, never as escape sequences (issue 25).

A plan's task name, a string in a spec, a URDF's joint name or a file's own name reached the
terminal raw through `verify`'s violation lines, `check`'s messages and the dashboard: an ESC
[ ... sequence there recolours or retitles the terminal, and worse on some. Files whose text is
rolecast's to define refuse control characters when read; messages escape them when printed."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from compiler.base.text import shown

ROOT = Path(__file__).resolve().parents[1]
OSC = "\x1b]0;owned\x07"
CSI = "\x1b[31m"


def _rolecast(*args: str, tmp: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp / "cache"))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=tmp, env=env,
                          capture_output=True, text=True, timeout=300)


def _raw_controls(text: str) -> list[str]:
    return sorted({c for c in text if (ord(c) < 32 and c not in "\n\t") or 0x7f <= ord(c) <= 0x9f})


def test_shown_writes_controls_as_escapes_and_keeps_text() -> None:
    assert shown(f"a{OSC}b\u202ec\u009bd\te\nf") == "a\\x1b]0;owned\\x07b\\u202ec\\x9bd\te\nf"
    assert shown("plain ünïcode") == "plain ünïcode"


def test_a_control_character_in_a_spec_is_an_error_at_its_place(tmp_path: Path) -> None:
    spec = tmp_path / "s.asm"
    spec.write_text(f'part A "profile {CSI}red" {{ mass 1 kg }}\n')
    done = _rolecast("check", str(spec), tmp=tmp_path)
    assert done.returncode == 1
    assert f"{spec}:1:17: error: a control character (U+001B) in the file" in done.stderr
    assert _raw_controls(done.stdout + done.stderr) == []


def test_a_plan_with_an_escape_in_a_name_is_refused_and_nothing_raw_is_printed(
        tmp_path: Path) -> None:
    from exec_fixtures import frame_plan

    data = frame_plan()
    data["tasks"][0]["name"] += OSC
    plan = tmp_path / "p.plan.json"
    plan.write_text(json.dumps(data))
    for command in (("verify", str(plan)), ("run", str(plan), "--headless", "--log",
                                             str(tmp_path / "p.log")), ("report", str(plan))):
        done = _rolecast(*command, tmp=tmp_path)
        assert done.returncode == 1, (command, done.stderr)
        assert done.stderr.strip() == (f"rolecast: error: {plan}: a control character (\\x1b) "
                                       "in the text at tasks[0].name"), command
        assert _raw_controls(done.stdout + done.stderr) == []


def test_a_urdf_name_with_a_c1_control_is_refused_at_the_spec_line(tmp_path: Path) -> None:
    urdf = (ROOT / "robots" / "panda.urdf").read_text()
    assert 'name="panda_joint4"' in urdf
    (tmp_path / "arm.urdf").write_text(urdf.replace('name="panda_joint4"',
                                                    'name="panda_joint4\u009b2J"'))
    spec = tmp_path / "cell.asm"
    spec.write_text('robot arm { urdf "arm.urdf" skills all capacity 100 }\n'
                    'agent a : arm { base (0, 0, 0) }\n'
                    'part P { mass 1 kg }\npart Q { mass 1 kg }\npose p = (0.4, 0, 0.3)\n'
                    'assembly x { join P, Q -> x { task t: hold P at p for 5 s } }\n')
    done = _rolecast("check", str(spec), tmp=tmp_path)
    assert done.returncode == 1
    assert "holds a control character ('panda_joint4\\\\x9b2J')" in done.stderr, done.stderr
    assert _raw_controls(done.stdout + done.stderr) == []


def test_a_file_name_with_an_escape_is_printed_escaped(tmp_path: Path) -> None:
    spec = tmp_path / f"frame{CSI}.asm"
    shutil.copy(ROOT / "examples" / "aluminium_frame.asm", spec)
    spec.write_text(spec.read_text() + "pose 1bad = (0, 0, 0)\n")
    done = _rolecast("check", spec.name, tmp=tmp_path)
    assert done.returncode == 1
    assert "frame\\x1b[31m.asm:" in done.stderr
    assert _raw_controls(done.stdout + done.stderr) == []
    missing = _rolecast("verify", f"gone{OSC}.plan.json", tmp=tmp_path)
    assert missing.returncode == 1 and "gone\\x1b]0;owned\\x07.plan.json" in missing.stderr
    assert _raw_controls(missing.stdout + missing.stderr) == []
