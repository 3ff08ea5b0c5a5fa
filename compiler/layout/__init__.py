"""Where to place an agent: `rolecast layout` compiles each candidate base placement with the
reachability maps, on Dask.

Modules: `vary` (the candidates of `--vary AGENT.base x=A:B:STEP`), `search` (each candidate
compiled on the cluster, with the solver's reason for an infeasible one), `heatmap` (the cost
over the varied coordinates: a rich table and a PNG).
"""
