"""Where to place an agent: `rolecast layout` compiles each candidate base placement on Dask,
D read from the reachability maps where they answer and computed exactly elsewhere.

Modules: `vary` (the candidates of `--vary AGENT.base x=A:B:STEP`), `search` (each candidate
compiled on the cluster, with the solver's reason for an infeasible one), `progress` (progress
lines off a terminal), `heatmap` (the cost over the varied coordinates: a rich table and a PNG).
"""
