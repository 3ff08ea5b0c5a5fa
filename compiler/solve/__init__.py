"""The solve stage: from an AND/OR graph and a cost table to a plan's choices and times.

api.py (`solve()`, the entry point) returns a `Solution` (solution.py) or raises one of
errors.py; problem.py is the common, integer-scaled reading of the input every solver shares;
dp.py proves the optimal cost; cpsat.py (with its model in cpsat_model.py) and astar.py are the
two ways of finding the plan, and raw.py, schedule.py and scope.py what they share. Nothing is
imported here, so `compiler.solve.errors` loads without OR-Tools.
"""
