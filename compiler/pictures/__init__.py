"""Pictures of a plan and its cell: `rolecast report` (one self-contained HTML file) and
`rolecast view` (a 3D scene served on localhost).

Both read the plan through its one model (`compiler.plan.Plan`) and show its own numbers: no
cost, reachability index or configuration is recomputed here. The one thing a plan does not
carry, which of a reachability sphere's N points an agent reached, comes from the reachability
stage itself (`compiler.reach.problem.TcpReach.reached`, cached like every index).

Module by module: `figures` picks each figure's data out of the plan; `gestures` says which
tasks end on a worker's gesture; `graph_layout` places the AND/OR graph; `terms` names the terms
of eq. (7) and writes them with D and V; `text` makes every text from a file safe for the
renderers that read markup (viser's panels, plotly); `charts` draws the figures with plotly;
`report_html` assembles the report; `bodies` turns an agent's URDF into shapes and placed links
(its meshes read bounded); `cell` gathers everything the 3D scene shows; `label_layout` keeps
the scene's labels apart on the opening screen; `serve` puts the cell in viser; `localhost` is
viser's server bound here, for this machine's own pages only; `browser` drives a headless
Chromium (tests and the README's pictures); compiler/cli/picture_commands.py is the command
line. Nothing here imports plotly or viser at module level, so `rolecast` commands that draw
nothing never pay for them.
"""
