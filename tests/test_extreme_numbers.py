"""Numbers that are legal but extreme get a proper answer: a pose 10^9 m away is unreachable, a
part of 10^12 kg is beyond every agent's payload, a seed is one CP-SAT can take, a spec with 8,000
errors prints a report of bounded size. Driven through `rolecast`, as a user meets them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "aluminium_frame.asm"


def rolecast(*args: str, cwd: Path, cache: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600, errors="replace")


def variant(tmp_path: Path, *edits: tuple[str, str], append: str = "") -> Path:
    text = EXAMPLE.read_text() + append
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    spec = tmp_path / "frame.asm"
    spec.write_text(text)
    return spec


def no_bug(result: subprocess.CompletedProcess[str]) -> None:
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr, (
        result.stderr)


@pytest.mark.parametrize("edit", [
    ("pose bench      = ( 0.55,  0.00, 0.10)", "pose bench = (1e9, 1e9, 1e9)"),
    ("agent cobot    : panda  { base (0, 0, 0) }", "agent cobot : panda { base (0, 0, 1e12) }"),
], ids=["pose at 1e9 m", "base at 1e12 m"])
def test_a_pose_or_base_far_away_is_unreachable_not_an_internal_error(
    tmp_path: Path, edit: tuple[str, str]
) -> None:
    """Before: `internal error: QPError: Infeasible QP` from placo in the effort stage."""
    spec = variant(tmp_path, edit)
    result = rolecast("compile", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    no_bug(result)
    assert result.returncode == 1, result.stderr
    assert "unreachable for" in result.stderr


def test_a_seed_beyond_32_bits_is_a_diagnostic_at_the_setting(tmp_path: Path) -> None:
    """Before: CP-SAT's 32-bit seed made `seed 1e12` a TypeError (exit 70)."""
    spec = variant(tmp_path, append="\nsettings {\n  seed 1e12\n}\n")
    result = rolecast("compile", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    no_bug(result)
    assert result.returncode == 1
    assert "frame.asm:" in result.stderr and "seed must be at most 2,147,483,647" in result.stderr


def test_a_part_beyond_every_payload_is_infinite_with_the_reason(tmp_path: Path) -> None:
    """Before: a part of 10^12 kg got a finite cost. The Panda carries 3 kg (Franka's
    datasheet), a person lifts at most NIOSH's 23 kg."""
    spec = variant(tmp_path, ('part SP "small aluminium profile" { mass 392 g }',
                              'part SP "small aluminium profile" { mass 1e12 kg }'))
    costs = rolecast("costs", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    no_bug(costs)
    assert costs.returncode == 0, costs.stderr
    out = " ".join(costs.stdout.split())
    assert "feed_SP · cobot: ∞ because" in out and "more than cobot's payload of 3 kg" in out
    assert "more than operator's payload of 23 kg" in out
    compiled = rolecast("compile", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    assert compiled.returncode == 1 and "payload" in compiled.stderr
    no_bug(compiled)


def test_a_part_a_person_can_lift_but_the_panda_cannot(tmp_path: Path) -> None:
    spec = variant(tmp_path, ('part SP "small aluminium profile" { mass 392 g }',
                              'part SP "small aluminium profile" { mass 4 kg }'))
    costs = rolecast("costs", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    assert costs.returncode == 0, costs.stderr
    out = " ".join(costs.stdout.split())
    assert "feed_SP · cobot: ∞ because pickup holds 4 kg, more than cobot's payload" in out
    assert "operator's payload" not in out  # 4 kg is within NIOSH's 23 kg


def test_eight_thousand_errors_make_a_bounded_report(tmp_path: Path) -> None:
    """Before: 77 s, 1.6 GB and 769 MB of output (every error printed its 64 KB line)."""
    from bench.bench_diagnostics import spec

    path = tmp_path / "dup.asm"
    path.write_text(spec(8000))
    result = rolecast("check", path.name, cwd=tmp_path, cache=tmp_path / "c")
    no_bug(result)
    assert result.returncode == 1
    lines = result.stderr.splitlines()
    assert lines[-1] == "7,999 errors"
    assert lines[-2] == "... and 7,949 more errors"
    assert len(result.stderr) < 20_000
    assert max(len(line) for line in lines) < 130
    # The caret is still under the word it points at, in the clipped line.
    first = lines.index("dup.asm:14:53: error: skill 'pickup' is listed twice")
    source, caret = lines[first + 1], lines[first + 2]
    column = caret.index("^")
    assert source[column:column + 6] == "pickup" and caret.count("^") == 6
    assert source.split("| ", 1)[1].startswith("...")


def test_a_bidi_control_in_a_comment_is_a_warning_and_the_spec_still_loads(
    tmp_path: Path
) -> None:
    spec = variant(tmp_path, ("# The corner-joint frame", "# The corner\u202e-joint frame"))
    result = rolecast("check", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    assert result.returncode == 0, result.stderr
    assert "warning: a bidirectional control character (U+202E RIGHT-TO-LEFT OVERRIDE) in a " \
           "comment" in result.stderr
    assert "\u202e" not in result.stderr, "shown as a replacement character, not obeyed"
