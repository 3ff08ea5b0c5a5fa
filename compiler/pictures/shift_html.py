"""The plot of a shift (`rolecast shift -o SHIFT.json` writes it beside the file as SHIFT.html):
V of every agent over the whole shift, each cycle's cost and makespan, and the table of cycles,
in one HTML page that opens offline, drawn with the report's plotly setup
(compiler.pictures.report_html).

Every number is the shift file's own: the V curve is its `curve`, the breaks its `breaks`, the
bars its cycles' `cost` and `makespan`; nothing is recomputed. Every name and reason is text:
escaped for the page's HTML (`_e`) and for plotly's strings (compiler.pictures.text.plotly).
The summary's lines, the caveats with them, are the terminal's (compiler.shift.story).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from compiler.base.atomic import write_text_atomic
from compiler.base.version import __version__
from compiler.pictures.charts import PALETTE, TEMPLATE
from compiler.pictures.report_html import STYLE, _cell, _chart, _e, _plotly_js, _table
from compiler.pictures.text import plotly
from compiler.shift.model import Shift
from compiler.shift.story import plan_words, summary_lines

if TYPE_CHECKING:
    import plotly.graph_objects as go


def fatigue_over_shift(shift: Shift) -> go.Figure:
    """One line per agent: V (eq. 6) along the shift, in hours; breaks shaded; the V from which
    the shift warns drawn as a dashed line."""
    import plotly.graph_objects as go

    fig = go.Figure()
    for k, (agent, points) in enumerate(shift.curve.items()):
        fig.add_trace(go.Scatter(
            name=plotly(agent), mode="lines", x=[t / 3600.0 for t, _ in points],
            y=[v for _, v in points], line={"color": PALETTE[k % len(PALETTE)], "width": 1.5},
            customdata=[[t, plotly(agent)] for t, _ in points],
            hovertemplate="t = %{customdata[0]:.0f} s<br>V = %{y:.4f}"
            "<extra>%{customdata[1]}</extra>", meta={"role": "V", "agent": agent}))
    for b in shift.breaks:
        fig.add_vrect(x0=b.start / 3600.0, x1=b.end / 3600.0, fillcolor="#2ca02c", opacity=0.12,
                      line_width=0, annotation_text="break", annotation_position="top left")
    fig.add_hline(y=shift.settings.near_one, line_dash="dash", line_color="#b22222",
                  annotation_text=f"V = {shift.settings.near_one:g}: not sustainable",
                  annotation_position="bottom right")
    fig.update_layout(template=TEMPLATE, height=420, xaxis_title="hours from the shift's start",
                      yaxis={"title": "V (eq. 6)", "range": [0, 1.02]},
                      legend={"orientation": "h", "y": 1.08}, margin={"t": 40})
    return fig


def cycles_figure(shift: Shift) -> go.Figure:
    """Each cycle's cost (eq. 7 summed) and makespan; a cycle whose allocation changed is
    marked."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fig = make_subplots(specs=[[{"secondary_y": True}]])
    index = [c.index for c in shift.cycles]
    fig.add_trace(go.Bar(
        name="cost", x=index, y=[c.cost for c in shift.cycles],
        marker={"color": ["#ff7f0e" if c.changed else "#1f77b4" for c in shift.cycles]},
        customdata=[[plotly(c.why)] for c in shift.cycles],
        hovertemplate="cycle %{x}: cost %{y:.3f}<br>%{customdata[0]}<extra></extra>",
        meta={"role": "cost"}), secondary_y=False)
    fig.add_trace(go.Scatter(
        name="makespan (s)", mode="lines+markers", x=index,
        y=[c.makespan for c in shift.cycles], line={"color": "#7f7f7f"},
        meta={"role": "makespan"}), secondary_y=True)
    fig.update_layout(template=TEMPLATE, height=320, xaxis_title="cycle",
                      legend={"orientation": "h", "y": 1.12}, margin={"t": 40})
    fig.update_yaxes(title_text="cost (orange: allocation changed)", secondary_y=False)
    fig.update_yaxes(title_text="makespan (s)", secondary_y=True)
    return fig


def _cycle_rows(shift: Shift) -> list[str]:
    agents = [a.name for a in shift.agents]
    rows = []
    for c in shift.cycles:
        moved = "; ".join([f"{m.task} {m.from_} → {m.to}: {m.why}" for m in c.moves]
                          + [f"route changed: {r.why}" for r in c.routes]) or "-"
        cells = [f'<td class="num">{c.index}</td>', f'<td class="num">{c.start:.0f}</td>',
                 f'<td class="num">{c.makespan:.1f}</td>', _cell(c.cost, c.reason),
                 *(f'<td class="num">{c.V[a]:.3f}</td>' for a in agents),
                 f"<td>{_e(plan_words(c, shift.settings.min_saving))}</td>",
                 f"<td>{_e(moved)}</td>"]
        rows.append(f"<tr>{''.join(cells)}</tr>")
    return rows


def shift_html(shift: Shift, title: str | None = None) -> str:
    name = title or shift.spec.path
    s = shift.summary
    agents = [a.name for a in shift.agents]
    lines = summary_lines(shift)
    summary = ('<ul class="summary">' + "".join(
        f"<li>{_e(line)}</li>" for line in lines if not line.startswith("warning: "))
        + "</ul>")
    warnings = "".join(f'<p class="note">{_e(line)}</p>' for line in lines
                       if line.startswith("warning: "))
    per_agent = _table(["agent", "peak V", "mean V at cycle ends", "V at the end"], [
        f'<tr><td>{_e(a)}</td><td class="num">{v.peak:.3f}</td><td class="num">{v.mean:.3f}'
        f'</td><td class="num">{v.end:.3f}</td></tr>' for a, v in s.V.items()])
    sections = [
        f"<h1>{_e(name)}: a shift of {s.cycles_completed} cycles</h1>",
        f'<p class="meta">spec {_e(shift.spec.path)} (sha256 {_e(shift.spec.sha256[:12])}…) · '
        f"adapt {_e(shift.settings.adapt)} · {s.throughput_per_hour:.2f} cycles per hour · "
        f"allocation changed in {s.changes} cycles · rolecast {_e(__version__)}</p>",
        warnings,
        '<h2 id="summary">Summary</h2>',
        summary,
        '<h2 id="fatigue">Fatigue V over the shift</h2>',
        _chart(fatigue_over_shift(shift), "chart-shift-fatigue"),
        per_agent,
        '<h2 id="cycles">Cost and makespan per cycle</h2>',
        _chart(cycles_figure(shift), "chart-shift-cycles"),
        _table(["cycle", "start (s)", "makespan (s)", "cost",
                *(f"V {a}" for a in agents), "plan", "moved, and why"], _cycle_rows(shift)),
    ]
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>{_e(name)}: rolecast shift</title>"
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<style>{STYLE}</style>"
        f'<script type="text/javascript">{_plotly_js()}</script>'
        "</head><body><main>\n" + "\n".join(sections) + "\n</main></body></html>\n"
    )


def plot_path(shift_path: str | Path) -> Path:
    """SHIFT.html beside SHIFT.json (or beside a file of any other name)."""
    path = Path(shift_path)
    return path.with_name(path.name.removesuffix(".json") + ".html")


def write_shift_html(shift: Shift, path: str | Path) -> None:
    """Written atomically, as every file rolecast writes."""
    write_text_atomic(path, shift_html(shift))
