"""`rolecast fmt`: one canonical layout, kept comments, the same Spec after formatting."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from compiler.andor.load import load_spec
from compiler.base.diagnostics import SpecError
from compiler.language.fmt import format_text

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted([*ROOT.glob("specs/*.asm"), *ROOT.glob("examples/*.asm")])
REFERENCE = ROOT / "docs" / "language.md"


_NOT_MEANING = {"span", "spans", "path", "sha256", "files", "part_span", "child_spans"}
_NOT_MEANING |= {"makes_span"}


def _strip(value: Any) -> Any:
    """A model dump without spans, paths and hashes: what formatting must not change."""
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in _NOT_MEANING}
    if isinstance(value, list | tuple):
        return [_strip(v) for v in value]
    return value


def fmt(text: str) -> str:
    """Format, and check on the way that formatting the result changes nothing."""
    once = format_text(text, "t.asm")
    assert format_text(once, "t.asm") == once, "fmt is not idempotent"
    return once


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_files_are_canonical(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert format_text(text, str(path)) == text


def _reflowed(text: str) -> str:
    """The same tokens laid out badly: no comments, a token per line or all on a few lines."""
    code = "\n".join(re.sub(r'#[^"\n]*$', "", line) for line in text.split("\n"))
    tokens = re.findall(r'"(?:\\.|[^"\\\n])*"|->|[^\s{}(),:=\[\]]+|[{}(),:=\[\]]', code)
    out = []
    for index, token in enumerate(tokens):
        out.append(token)
        out.append("\n" if index % 3 == 0 else "   ")
    return "".join(out)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_formatting_keeps_the_spec(path: Path, tmp_path: Path) -> None:
    """Parse -> format -> parse gives the same Spec, from the file and from a mangled copy."""
    original = load_spec(path)
    text = path.read_text(encoding="utf-8")
    for variant in (text, _reflowed(text)):
        formatted = fmt(variant)
        copy = tmp_path / path.name
        copy.write_text(formatted, encoding="utf-8")
        assert _strip(load_spec(copy).model_dump()) == _strip(original.model_dump())


def test_the_reference_example_is_already_canonical() -> None:
    """The whole spec of docs/language.md is written exactly as fmt writes it, and is the
    shipped example."""
    block = REFERENCE.read_text(encoding="utf-8").split("```asm\n", 1)[1].split("```\n", 1)[0]
    assert block.startswith("# The corner-joint frame")
    assert fmt(block) == block
    assert (ROOT / "examples" / "aluminium_frame.asm").read_text(encoding="utf-8") == block


def test_tables_of_poses_parts_and_agents() -> None:
    source = """
pose a=(0.5,0,0.1)
pose storage = (-0.25, -0.5, 0.05) yaw 90 deg
part SP "small" { mass 392 g }
part LONG_ONE { mass 1 kg }
agent cobot : panda { base (0, 0, 0) }
agent operator : worker { base (1.1, 0, -0.75) }
"""
    assert fmt(source) == (
        "pose a       = (  0.5,    0,  0.1)\n"
        "pose storage = (-0.25, -0.5, 0.05) yaw 90 deg\n"
        "\n"
        'part SP       "small" { mass 392 g }\n'
        "part LONG_ONE         { mass 1 kg }\n"
        "\n"
        "agent cobot    : panda  { base (0, 0, 0) }\n"
        "agent operator : worker { base (1.1, 0, -0.75) }\n"
    )


def test_a_blank_line_ends_a_table_and_extra_blank_lines_collapse() -> None:
    source = "\npose a = (1, 2, 3)\n\n\n\npose long_name = (10, 20, 30)\n"
    assert fmt(source) == "pose a = (1, 2, 3)\n\npose long_name = (10, 20, 30)\n"


def test_feeds_and_tasks_align_their_chains() -> None:
    source = """
assembly x {
  feed A: pickup A at p
  feed LONG: pickup LONG at p
  join A, LONG -> x { task t: hold A at p
  task longer: hold A at p }
}
"""
    assert fmt(source) == (
        "assembly x {\n"
        "  feed A:    pickup A at p\n"
        "  feed LONG: pickup LONG at p\n"
        "\n"
        "  join A, LONG -> x {\n"
        "    task t:      hold A at p\n"
        "    task longer: hold A at p\n"
        "  }\n"
        "}\n"
    )


def test_blocks_steps_and_blank_lines() -> None:
    source = """
robot r { urdf "panda" skills all
capacity 100 }
human h { }
assembly x { join a -> x { parallel { task t: hold a at p together { task u: hold a at p
task v: tool "key" at p } } } join a -> x {

task w: hold a at p } }
"""
    assert fmt(source) == (
        "robot r {\n"
        '  urdf "panda"\n'
        "  skills all\n"
        "  capacity 100\n"
        "}\n"
        "\n"
        "human h { }\n"
        "\n"
        "assembly x {\n"
        "  join a -> x {\n"
        "    parallel {\n"
        "      task t: hold a at p\n"
        "      together {\n"
        "        task u: hold a at p\n"
        '        task v: tool "key" at p\n'
        "      }\n"
        "    }\n"
        "  }\n"
        "  join a -> x {\n"
        "    task w: hold a at p\n"
        "  }\n"
        "}\n"
    )


def test_a_blank_line_between_joins_is_the_authors_choice() -> None:
    together = "\nassembly x {\n  join a -> x {\n    task t: hold a\n  }\n  join a -> x {\n"
    together += "    task u: hold a\n  }\n}\n"
    apart = together.replace("  }\n  join", "  }\n\n  join")
    assert fmt(together) == together[1:]
    assert fmt(apart) == apart[1:]


def test_settings_keep_their_lines() -> None:
    source = """
settings { reach radius 25 mm, samples 100 seed 7
objective cost,
makespan solver cpsat
time limit 30 s }
"""
    assert fmt(source) == (
        "settings {\n"
        "  reach radius 25 mm, samples 100, seed 7\n"
        "  objective cost, makespan, solver cpsat\n"
        "  time limit 30 s\n"
        "}\n"
    )


def test_numbers_keep_their_digits_and_units() -> None:
    source = "\npart A { mass 0392.50e-3 kg }\n"
    source += "agent a : t { capacity [1, 2.0, 3e1] threshold 5 % }\n"
    out = fmt(source)
    assert "mass 0392.50e-3 kg" in out
    assert "capacity [1, 2.0, 3e1]" in out
    assert "threshold 5 %" in out


def test_strings_keep_their_escapes() -> None:
    source = '\npart A "say \\"hi\\" \\\\ # not a comment" { mass 1 kg }\n'
    assert fmt(source) == 'part A "say \\"hi\\" \\\\ # not a comment" { mass 1 kg }\n'


def test_comments_on_their_own_lines_stay_before_their_code() -> None:
    source = """# header

# about poses
pose a = (1, 2, 3)
part A {
  # the mass, weighed
  mass 1 kg
}
assembly x {
  join A -> x {
    task t: hold A at a
    # before the closing brace
  }
}
# the end
"""
    assert fmt(source) == (
        "# header\n"
        "\n"
        "# about poses\n"
        "pose a = (1, 2, 3)\n"
        "\n"
        "part A {\n"
        "  # the mass, weighed\n"
        "  mass 1 kg\n"
        "}\n"
        "\n"
        "assembly x {\n"
        "  join A -> x {\n"
        "    task t: hold A at a\n"
        "    # before the closing brace\n"
        "  }\n"
        "}\n"
        "# the end\n"
    )


def test_a_lone_trailing_comment_sits_three_spaces_after_its_code() -> None:
    source = '\nimport "panda" # a\nimport "worker"           # b\n'
    assert fmt(source) == 'import "panda"   # a\nimport "worker"   # b\n'


def test_comments_written_in_one_column_stay_aligned() -> None:
    source = (
        "\nhuman h {\n"
        "  urdf \"x\"             # one\n"
        "  skills all\n"
        "  capacity 5           # two\n"
        "}\n"
    )
    assert fmt(source) == source[1:]
    # Formatting widens one of the lines past the column: the whole column moves with it.
    grown = '\nhuman h {\n  urdf "x"            # one\n  capacity [5,5,5,5]  # two\n}\n'
    assert fmt(grown) == (
        "human h {\n"
        '  urdf "x"                # one\n'
        "  capacity [5, 5, 5, 5]   # two\n"
        "}\n"
    )


def test_a_comment_inside_a_one_field_block_keeps_it_open() -> None:
    source = "\npart A {\n  mass 1 kg   # weighed\n}\npart B {\n  mass 2 kg\n}\n"
    assert fmt(source) == "part A {\n  mass 1 kg   # weighed\n}\n\npart B { mass 2 kg }\n"


def test_unparsable_text_is_a_spec_error() -> None:
    with pytest.raises(SpecError) as info:
        format_text("\npart A { mass 1 kg\n", "broken.asm")
    assert info.value.diagnostics[0].span.file == "broken.asm"
