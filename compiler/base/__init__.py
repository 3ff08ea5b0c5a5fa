"""The bottom layer: what every stage leans on and nothing above it owns.

Source spans and diagnostics, bounded reading and atomic writing of files, one writer per file
(lock.py), the one way to a Dask cluster (cluster.py, a scheduler's first answer checked by
cluster_probe.py), where the shipped files live, the units of the language, the one pydantic
base of every model, and the one definition of every choice (solver names, objectives, agent
kinds...) and every default. Nothing here imports another package of the compiler.
"""
