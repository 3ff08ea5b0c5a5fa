"""The language as docs/language.md describes it: what valid specs mean once lowered.

The invalid side (every diagnostic, with its position) is tests/test_corpus.py.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from compiler.andor.graph import build_graph
from compiler.andor.load import load_spec
from compiler.base.diagnostics import SpecError
from compiler.base.units import UNITS
from compiler.language.lexer import UNIT_WORDS
from compiler.language.spec import DEFAULT_DURATION_S, SKILLS, Spec, TogetherStep

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "language.md"
SHIPPED = sorted([*ROOT.glob("specs/*.asm"), *ROOT.glob("examples/*.asm")])

CELL = """
import "panda"
import "worker"
pose p = (0.4, 0, 0.1)
pose q = (0.5, 0.1, 0.1)
agent r : panda { base (0, 0, 0) }
agent h : worker { base (1.1, 0, -0.75) yaw 180 deg }
"""


def load(tmp_path: Path, text: str, name: str = "spec.asm") -> Spec:
    """Write a spec (after a blank line, so no position can pass at 1:1) and load it."""
    path = tmp_path / name
    path.write_text("\n" + text, encoding="utf-8")
    return load_spec(path)


def one_task(tmp_path: Path, chain: str, parts: str = "part A { mass 2 kg }") -> Spec:
    """A spec whose goal is made, from every part in `parts`, by one task with this chain."""
    children = ", ".join(re.findall(r"part (\w+)", parts))
    return load(
        tmp_path, CELL + parts + f"\nassembly X {{ join {children} -> X {{ task t: {chain} }} }}"
    )


# -- the reference itself ------------------------------------------------------------------------


def _asm_blocks() -> list[str]:
    return re.findall(r"^```asm\n(.*?)^```$", DOCS.read_text(encoding="utf-8"), re.M | re.S)


def test_the_reference_has_whole_specs() -> None:
    assert len(_asm_blocks()) >= 4


@pytest.mark.parametrize("index", range(len(_asm_blocks())))
def test_every_asm_block_of_the_reference_checks_clean(index: int, tmp_path: Path) -> None:
    path = tmp_path / f"block{index}.asm"
    path.write_text(_asm_blocks()[index], encoding="utf-8")
    build_graph(load_spec(path))


def test_the_reference_lists_every_skill_with_its_default_duration() -> None:
    rows = dict(re.findall(r"^\| `(\w+)` \| [^|]+ \| (\d+) s \|", DOCS.read_text(), re.M))
    assert rows == {skill: f"{DEFAULT_DURATION_S[skill]:g}" for skill in SKILLS}


def test_the_grammar_and_the_reference_have_the_units_of_units_py() -> None:
    assert set(UNIT_WORDS) == set(UNITS)
    grammar = (ROOT / "compiler" / "language" / "grammar.lark").read_text(encoding="utf-8")
    unit_rule = next(line for line in grammar.splitlines() if line.startswith("!unit:"))
    assert set(re.findall(r'"([^"]+)"', unit_rule)) == set(UNITS)
    table = DOCS.read_text(encoding="utf-8").split("| dimension | units |")[1].split("\n\n")[0]
    assert set(re.findall(r"`([^`]+)`", table)) == set(UNITS)


# -- shipped files ----------------------------------------------------------------------------


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_files_check_clean(path: Path) -> None:
    spec = load_spec(path)
    build_graph(spec)


def test_a_module_has_no_assembly_and_an_empty_graph() -> None:
    spec = load_spec(ROOT / "specs" / "panda.asm")
    assert spec.types["panda"].kind == "robot"
    assert spec.agents == {} and spec.assembly.name == ""
    graph = build_graph(spec)
    assert graph.nodes == {} and graph.tasks == {}


def test_the_new_examples_cover_what_issue_2_asks() -> None:
    examples = [load_spec(p) for p in sorted(ROOT.glob("examples/*.asm"))]
    new = [s for s in examples if not s.path.endswith("aluminium_frame.asm")]
    assert len(new) >= 2
    graphs = [build_graph(s) for s in new]
    assert any(
        sum(arc.kind == "join" for arc in (g.hyperarcs[a] for a in g.nodes[n].hyperarcs)) > 1
        for g in graphs
        for n in g.or_nodes()
    ), "alternatives: several joins to one node"
    assert any(_has_parallel(s) for s in new), "a parallel step"
    assert all(len(s.agents) >= 3 for s in new)
    heavy_long_holds = [
        (s.parts[use.part].mass, use.duration)
        for s in new
        for task in s.tasks()
        for use in task.chain
        if use.skill == "hold" and use.part and use.duration
    ]
    assert any(mass >= 5 and duration >= 90 for mass, duration in heavy_long_holds)
    for spec in examples:
        for task in spec.tasks():
            able = [
                a
                for a in spec.agents.values()
                if all(use.skill in a.skills for use in task.chain)
            ]
            assert able, f"{spec.path}: no agent has the skills of task {task.name}"
        for agent in spec.agents.values():
            if agent.kind == "robot":
                assert not {"align", "tool"} & set(agent.skills)
                assert agent.urdf and Path(agent.urdf).is_file(), agent.urdf


def _has_parallel(spec: Spec) -> bool:
    return any(step.kind == "parallel" for join in spec.assembly.joins for step in join.steps)


def test_the_ur5_example_uses_the_shipped_ur5() -> None:
    spec = load_spec(ROOT / "examples" / "control_box.asm")
    ur = spec.agents["ur"]
    assert ur.type == "ur5" and ur.tcp == ("tool0",)
    assert Path(ur.urdf or "").resolve() == (ROOT / "robots" / "ur5.urdf").resolve()
    assert ur.capacity == (150, 150, 150, 28, 28, 28)


# -- lexical rules ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("written", "si"),
    [
        ("392 g", 0.392),
        ("392g", 0.392),
        ("1.5 kg", 1.5),
        ("1.5", 1.5),
        ("2e-1 kg", 0.2),
    ],
)
def test_masses(tmp_path: Path, written: str, si: float) -> None:
    spec = load(tmp_path, f"part A {{ mass {written} }}")
    assert spec.parts["A"].mass == pytest.approx(si)


@pytest.mark.parametrize(
    ("written", "si"),
    [("1 m", 1.0), ("25 cm", 0.25), ("5 mm", 0.005), ("-0.45", -0.45), (".5", 0.5)],
)
def test_lengths(tmp_path: Path, written: str, si: float) -> None:
    spec = load(tmp_path, f"pose p = ({written}, 0, 0)")
    assert spec.poses["p"].placement.position[0] == pytest.approx(si)


@pytest.mark.parametrize(
    ("written", "si"), [("90 deg", math.pi / 2), ("1 rad", 1.0), ("0.5", 0.5)]
)
def test_angles(tmp_path: Path, written: str, si: float) -> None:
    spec = load(tmp_path, f"pose p = (0, 0, 0) yaw {written}")
    assert spec.poses["p"].placement.rpy == pytest.approx((0.0, 0.0, si))
    assert spec.poses["p"].oriented


@pytest.mark.parametrize(("written", "si"), [("2 min", 120.0), ("500 ms", 0.5), ("7 s", 7.0)])
def test_times(tmp_path: Path, written: str, si: float) -> None:
    spec = one_task(tmp_path, f"hold A at p for {written}")
    assert spec.tasks()[0].chain[0].duration == pytest.approx(si)


def test_forces_torques_and_ratios(tmp_path: Path) -> None:
    spec = one_task(tmp_path, "insert A at p force 30 N")
    assert spec.tasks()[0].chain[0].force == 30.0
    spec = load(tmp_path, CELL + "agent g : worker { base (1.1, 0.5, -0.75) threshold 5 % }")
    assert spec.agents["g"].threshold.unit == "%"
    assert spec.agents["g"].threshold.value == pytest.approx(0.05)
    spec = load(tmp_path, CELL + "agent g : worker { base (1.1, 0.5, -0.75) threshold 2 }")
    assert (spec.agents["g"].threshold.unit, spec.agents["g"].threshold.value) == ("Nm", 2.0)


def test_rpy_orientation(tmp_path: Path) -> None:
    spec = load(tmp_path, "pose p = (0, 0, 0) rpy (10 deg, 0.5, 0)\npose q = (1, 2, 3)")
    assert spec.poses["p"].placement.rpy == pytest.approx((math.radians(10), 0.5, 0.0))
    assert not spec.poses["q"].oriented


def test_newlines_are_whitespace_and_comments_are_ignored(tmp_path: Path) -> None:
    text = CELL + "part A { mass 1 kg } # c\n"
    text += "assembly X { join A -> X { task t: hold A at p,\n pickup A at q } }"
    one_line = re.sub(r"#[^\n]*", "", text).replace("\n", " ")
    a, b = load(tmp_path, text, "a.asm"), load(tmp_path, one_line, "b.asm")
    assert {u.span.line for u in b.tasks()[0].chain} == {2}  # all on the line after the blank
    assert [u.model_dump(exclude={"span", "spans"}) for u in a.tasks()[0].chain] == [
        u.model_dump(exclude={"span", "spans"}) for u in b.tasks()[0].chain
    ]
    assert len(a.tasks()[0].chain) == 2


def test_names_may_be_used_before_they_are_declared(tmp_path: Path) -> None:
    spec = load(
        tmp_path,
        "assembly X { join A -> X { task t: hold A at late } }\n"
        'agent r : later_type { base (0, 0, 0) }\nrobot later_type { urdf "panda" skills hold '
        "capacity 10 }\npose late = (0.5, 0, 0)\npart A { mass 1 kg }\n",
    )
    assert spec.agents["r"].type == "later_type"
    assert spec.tasks()[0].chain[0].pose == "late"


def test_keywords_are_contextual(tmp_path: Path) -> None:
    """A part may be called `base`; a name may start with a keyword (`parts_bin`, `format`)."""
    spec = one_task(
        tmp_path,
        "pickup base at parts_bin, place base at format",
        parts="part base { mass 1 kg }\npose parts_bin = (0, 0.4, 0)\npose format = (0.5, 0, 0)\n"
        "part A { mass 1 kg }",
    )
    assert [use.part for use in spec.tasks()[0].chain] == ["base", "base"]
    assert spec.tasks()[0].chain[1].pose == "format"


def test_string_escapes(tmp_path: Path) -> None:
    spec = load(tmp_path, r'part A "a \"quoted\" \\ label # not a comment" { mass 1 kg }')
    assert spec.parts["A"].label == 'a "quoted" \\ label # not a comment'


# -- imports ------------------------------------------------------------------------------------


def test_imports_relative_plain_and_twice(tmp_path: Path) -> None:
    (tmp_path / "cells").mkdir()
    (tmp_path / "cells" / "bench.asm").write_text(
        '\nimport "panda"\npose bench = (0.55, 0, 0.1)\nagent r : panda { base (0, 0, 0) }\n',
        encoding="utf-8",
    )
    (tmp_path / "team.asm").write_text(
        '\nimport "worker"\nimport "cells/bench"\n'
        "agent h : worker { base (1.1, 0, -0.75) yaw 180 deg }\n",
        encoding="utf-8",
    )
    spec = load(
        tmp_path,
        'import "cells/bench.asm"\nimport "team"\nimport "panda"\nimport "team"\n'
        "part A { mass 1 kg }\nassembly X { join A -> X { task t: hold A at bench } }",
    )
    assert set(spec.agents) == {"r", "h"}
    assert Path(spec.files[0]).name == "spec.asm"
    names = [Path(f).name for f in spec.files]
    assert sorted(names) == ["bench.asm", "panda.asm", "spec.asm", "team.asm", "worker.asm"]
    panda = next(f for f in spec.files if f.endswith("panda.asm"))
    assert Path(panda).resolve() == (ROOT / "specs" / "panda.asm").resolve()


def test_a_spec_and_its_sha_cover_every_file(tmp_path: Path) -> None:
    (tmp_path / "poses.asm").write_text("\npose p = (0.5, 0, 0)\n", encoding="utf-8")
    text = CELL.replace("pose p = (0.4, 0, 0.1)\n", 'import "poses"\n')
    text += "part A { mass 1 kg }\nassembly X { join A -> X { task t: hold A at p } }"
    first = load(tmp_path, text).sha256
    (tmp_path / "poses.asm").write_text("\npose p = (0.6, 0, 0)\n", encoding="utf-8")
    assert load(tmp_path, text).sha256 != first


# -- agents -------------------------------------------------------------------------------------


def test_agent_fields_merge_over_their_type_and_take_defaults(tmp_path: Path) -> None:
    spec = load(
        tmp_path,
        'import "worker"\nrobot arm { urdf "panda" skills pickup, hold capacity [1, 2, 3] '
        "weights { effort 2 } }\n"
        "agent a : arm { base (0, 0, 0) skills hold }\n"
        "agent b : arm { base (0, 1, 0) rpy (0, 0, 90 deg) tcp panda_hand_tcp recovery 0.5 }\n"
        "human guy { skills all capacity 40 }\n"
        "agent g : guy { base (1.1, 0, -0.75) }\n"
        "agent w : worker { base (1.1, 1, -0.75) body height 1.60 m, mass 55 kg }\n",
    )
    a, b, g, w = (spec.agents[n] for n in "abgw")
    assert a.skills == ("hold",) and b.skills == ("pickup", "hold")
    assert a.capacity == (1.0, 2.0, 3.0)
    assert a.weights.effort == 2 and a.weights.dexterity == 1 and a.weights.complexity == 1
    assert a.recovery == 1 and b.recovery == 0.5
    assert a.threshold.value == 0 and a.threshold.unit == "Nm"
    assert a.tcp == () and b.tcp == ("panda_hand_tcp",)
    assert a.urdf and Path(a.urdf).name == "panda.urdf"
    assert b.base.rpy == pytest.approx((0, 0, math.pi / 2))
    assert g.kind == "human" and g.skills == SKILLS and g.body is not None
    assert (g.body.height, g.body.mass) == (1.75, 75.0)
    assert w.body is not None and (w.body.height, w.body.mass) == (1.60, 55.0)
    assert w.tcp == ("left_hand", "right_hand") and w.capacity == (50.0,)


# -- skills and the AND/OR graph ---------------------------------------------------------------


@pytest.mark.parametrize("skill", SKILLS)
def test_default_durations(skill: str, tmp_path: Path) -> None:
    spec = one_task(tmp_path, f"{skill} A" + ("" if skill == "transport" else " at p"))
    use = spec.tasks()[0].chain[0]
    assert use.duration is None
    assert use.nominal_duration == DEFAULT_DURATION_S[skill]


@pytest.mark.parametrize(
    ("chain", "loads"),
    [
        ("pickup A at p, transport A, place A at q", ["A", "A", "A"]),
        ("align A with B at p", ["A"]),
        ("insert B into A at p", ["B"]),
        ("hold A at p", ["A"]),
        ('tool "key" at p, drill A at p, retract A at p', [None, None, None]),
    ],
)
def test_the_load_of_each_skill(chain: str, loads: list[str | None], tmp_path: Path) -> None:
    spec = one_task(tmp_path, chain, parts="part A { mass 1 kg }\npart B { mass 2 kg }")
    assert [use.load_part() for use in spec.tasks()[0].chain] == loads


def test_load_and_force_modifiers(tmp_path: Path) -> None:
    spec = one_task(tmp_path, "hold A at p for 90 s load 3.1 kg, slide A onto A at q force 20 N")
    hold, slide = spec.tasks()[0].chain
    assert (hold.load, hold.duration, hold.part) == (3.1, 90.0, "A")
    assert (slide.relation, slide.other, slide.force) == ("onto", "A", 20.0)


def test_names_the_compiler_gives(tmp_path: Path) -> None:
    text = (
        CELL
        + "part A { mass 1 kg }\npart B { mass 1 kg }\n"
        + "assembly X {\n"
        + "  feed A: pickup A at p, place A at q\n"
        + "  feed A: pickup A at q, place A at p\n"
        + "  join A, B -> X {\n"
        + "    task: hold A at p\n"
        + "  }\n"
        + "  join B, A -> X { task t: hold A at p }\n"
        + "}\n"
    )
    spec = load(tmp_path, text)
    graph = build_graph(spec)
    line = ("\n" + text).split("\n").index("    task: hold A at p") + 1
    assert [t.name for t in spec.tasks()] == ["feed_A", "feed_A_2", f"task_{line}", "t"]
    assert not spec.tasks()[2].named and spec.tasks()[3].named
    assert set(graph.hyperarcs) == {"feed_A", "feed_A_2", "join_X", "join_X_2"}
    assert graph.nodes["A"].hyperarcs == ("feed_A", "feed_A_2")
    assert graph.nodes["B"].hyperarcs == ()
    assert sorted(graph.or_nodes()) == ["A", "X"]


def test_steps_become_stages(tmp_path: Path) -> None:
    spec = load(
        tmp_path,
        CELL
        + "part A { mass 1 kg }\nassembly X { join A -> X {\n"
        + "  task a: hold A at p\n"
        + '  together { task b: hold A at p task c: tool "k" at p }\n'
        + "  parallel { task d: hold A at p\n"
        + '    together { task e: hold A at p task f: tool "k" at p } }\n'
        + "} }",
    )
    arc = build_graph(spec).hyperarcs["join_X"]
    assert arc.stages == ((("a",),), (("b", "c"),), (("d",), ("e", "f")))
    assert arc.first_tasks == ("a",) and arc.last_tasks == ("d", "e", "f")
    assert isinstance(spec.assembly.joins[0].steps[1], TogetherStep)


def test_precedence_between_a_child_and_its_parent(tmp_path: Path) -> None:
    spec = load(
        tmp_path,
        CELL
        + "part A { mass 1 kg }\npart B { mass 1 kg }\nassembly X {\n"
        + "  feed A: pickup A at p\n"
        + "  join A, B -> H { task h1: hold A at p task h2: hold A at q }\n"
        + "  join H -> X { task x1: hold A at p }\n}",
    )
    graph = build_graph(spec)
    links = set(graph.child_precedence())
    assert ("feed_A", "h1", "feed_A") in links and ("h2", "x1", "join_H") in links
    assert ("h1", "h2") in set(graph.stage_precedence())
    assert graph.topological_nodes().index("H") < graph.topological_nodes().index("X")
    assert graph.nodes["X"].parts == frozenset({"A", "B"})


# -- settings -----------------------------------------------------------------------------------


def test_settings_defaults_and_values(tmp_path: Path) -> None:
    base = CELL + "part A { mass 1 kg }\nassembly X { join A -> X { task t: hold A at p } }\n"
    defaults = load(tmp_path, base).settings
    assert (defaults.reach_radius, defaults.samples, defaults.seed) == (0.025, 100, 7)
    assert defaults.step == pytest.approx(math.radians(60))
    assert defaults.objective == ("cost", "makespan") and defaults.solver == "cpsat"
    assert defaults.fatigue == "independent" and defaults.effort == "external"
    assert defaults.time_limit == 30
    spec = load(
        tmp_path,
        base + "settings { radius 3 cm samples 20, step 30 deg seed 0\n"
        "objective makespan, cost solver astar fatigue accumulated effort body time limit 2 min }",
    )
    s = spec.settings
    assert (s.reach_radius, s.samples, s.seed) == (pytest.approx(0.03), 20, 0)
    assert s.step == pytest.approx(math.radians(30))
    assert s.objective == ("makespan", "cost") and s.solver == "astar"
    assert (s.fatigue, s.effort, s.time_limit) == ("accumulated", "body", 120.0)


def test_one_objective(tmp_path: Path) -> None:
    base = CELL + "part A { mass 1 kg }\nassembly X { join A -> X { task t: hold A at p } }\n"
    assert load(tmp_path, base + "settings { objective makespan }").settings.objective == (
        "makespan",
    )


def test_an_invalid_spec_is_a_spec_error_not_a_crash(tmp_path: Path) -> None:
    with pytest.raises(SpecError):
        load(tmp_path, "part A { mass 1 kg")


@pytest.mark.parametrize(("written", "warned"), [
    ("yaw 180", True), ("yaw 180 deg", False), ("yaw 3.1", False), ("yaw -7", True),
    ("rpy (0, 0, 90)", True), ("yaw 7 rad", False)])
def test_a_bare_angle_of_more_than_a_turn_warns_with_the_fix(tmp_path: Path, written: str,
                                                             warned: bool) -> None:
    """Issue 22: `yaw 180` silently meant 180 rad; the warning names the fix."""
    spec = load(tmp_path, CELL.replace("yaw 180 deg", written) + "part A { mass 1 kg }\n"
                "assembly X { join A -> X { task t: hold A at p for 5 s } }\n")
    found = [w for w in spec.warnings if "a bare angle is in radians" in w.message]
    assert bool(found) == warned
    if warned:
        assert "more than a full turn" in found[0].message
        number = written.split()[-1].strip("()")
        (hint,) = found[0].hints
        assert f"write `{number} deg` if degrees were meant" in hint
        # the fix the hint gives is a spec that loads without the warning
        cell = CELL.replace("yaw 180 deg", written.replace(number, f"{number} deg"))
        fixed = load(tmp_path, cell + "part A { mass 1 kg }\n"
                     "assembly X { join A -> X { task t: hold A at p for 5 s } }\n",
                     name="fixed.asm")
        assert not [w for w in fixed.warnings if "bare angle" in w.message]
