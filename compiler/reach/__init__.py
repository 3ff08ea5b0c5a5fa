"""The reachability stage: the dexterity index D = R / N of eq. (2) for every (agent, pose).

problem.py (what an index is asked and answers, and its cache key), sampling.py (the sphere's
points and frames), solvers.py (the IK of one chain, built once per process), search.py (one
index, in batched rounds), pool.py (every index of a spec, in a process pool, through
cache.py, the on-disk cache).
"""
