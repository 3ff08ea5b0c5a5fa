"""What a shift says in words, read from the shift file's model alone: the summary's lines, what
moved in a cycle, the comparison with `adapt never`, the breaks taken and not taken.

One source for the terminal (compiler.report.shift) and the page (compiler.pictures.shift_html),
so that every line and every caveat the one prints, the other shows.
"""

from __future__ import annotations

from compiler.shift.breaks import clock
from compiler.shift.model import Shift, ShiftCycle


def clock_short(seconds: float) -> str:
    """h:mm:ss from the shift's start."""
    whole = int(round(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}"


def moved(cycle: ShiftCycle) -> list[str]:
    """The tasks that changed agent and the nodes made another way, one short item each."""
    return ([f"{m.task} {m.from_}→{m.to}" for m in cycle.moves]
            + [f"{r.node}: {r.from_}→{r.to}" for r in cycle.routes])


def plan_words(cycle: ShiftCycle, min_saving: float = 0.0) -> str:
    """Solved or kept, how the solve fell short, whether its plan was declined (it saved less
    than `min_saving`), a missed takt."""
    words = "solved" if cycle.solved else "kept"
    if cycle.solver is not None:
        words += "".join(f" ({why})" for why in cycle.solver.shortfalls())
    if cycle.declined_cost is not None:
        words += (f", plan kept: the one found ({cycle.declined_cost:.3f}) saves under "
                  f"{min_saving:.1%}")
    if cycle.takt_missed:
        words += ", missed takt"
    return words


def _percent(new: float | None, old: float | None) -> str:
    if new is None or old is None or old == 0:
        return ""
    return f" ({100 * (new - old) / old:+.1f} %)"


def _cost(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"


def comparison(shift: Shift) -> str | None:
    """The trade of adapting, against the same shift with the first plan kept: mean cost per
    cycle, throughput and every agent's peak V, side by side."""
    never, s = shift.summary.never, shift.summary
    if never is None:
        return None
    mean = None if s.cost is None or not s.cycles_completed else s.cost / s.cycles_completed
    base = (None if never.cost is None or not never.cycles_completed
            else never.cost / never.cycles_completed)
    peaks = ", ".join(f"{a} {v.peak:.3f} vs {never.peak.get(a, 0.0):.3f}"
                      for a, v in s.V.items())
    return (f"against adapt never (the first plan all shift): cost per cycle {_cost(mean)} vs "
            f"{_cost(base)}{_percent(mean, base)}, throughput {s.throughput_per_hour:.2f} vs "
            f"{never.throughput_per_hour:.2f} cycles per hour"
            f"{_percent(s.throughput_per_hour, never.throughput_per_hour)}, peak V {peaks}")


def breaks_lines(shift: Shift) -> list[str]:
    """The breaks taken (or none, when some were asked for), and every one not taken."""
    lines = []
    if shift.breaks:
        lines.append(f"breaks taken: {len(shift.breaks)} ("
                     + ", ".join(f"{clock_short(b.start)}-{clock_short(b.end)}"
                                 for b in shift.breaks[:6])
                     + (", ..." if len(shift.breaks) > 6 else "") + ")")
    elif shift.settings.break_rules:
        lines.append("breaks taken: none")
    lines.extend(f"break not taken: {b.rule}, {b.why}" for b in shift.breaks_not_taken)
    return lines


def summary_lines(shift: Shift) -> list[str]:
    """Cycles completed, throughput, peak and mean V per agent, how often the plan changed, the
    comparison with `never`, the breaks, and every warning of the file (V near 1 of an agent or
    a joint, a task beyond its agent, solves short of proven, the shift stopped)."""
    s = shift.summary
    settings = shift.settings
    lines = [
        f"cycles completed: {s.cycles_completed} of {s.cycles_requested} in "
        f"{clock(round(s.duration))} ({clock_short(s.duration)}); throughput "
        f"{s.throughput_per_hour:.2f} cycles per hour",
        f"allocation changed in {s.changes} cycle{'s' if s.changes != 1 else ''} "
        f"(adapt {settings.adapt}"
        + (f" {settings.threshold:g}" if settings.threshold is not None else "")
        + (f", --min-saving {settings.min_saving:.1%}" if settings.min_saving else "")
        + ")",
    ]
    for agent, v in s.V.items():
        lines.append(f"{agent}: V peak {v.peak:.3f}, mean at cycle ends {v.mean:.3f}, "
                     f"at the shift's end {v.end:.3f}")
    against = comparison(shift)
    if against is not None:
        lines.append(against)
    if s.missed_takt:
        lines.append(f"cycles that missed the takt: {', '.join(map(str, s.missed_takt))}")
    lines.extend(breaks_lines(shift))
    lines.extend(f"warning: {w}" for w in s.warnings)
    return lines
