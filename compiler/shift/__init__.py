"""A shift: one assembly repeated cycle after cycle, the team's fatigue carried between cycles
(`rolecast shift`).

breaks.py (the `--breaks` and `--takt` texts), clock.py (when each cycle starts: takt, breaks),
cycle.py (one cycle carried out from the team's state, by the cost stage's own fatigue
bookkeeping), simulate.py (the cycles and how the allocation adapts), routes.py (a node made by
another alternative than in the cycle before), records.py (what the shift file keeps, and what
is warned about), model.py (the shift file, version 1), files.py (reading and writing it),
story.py (what the shift says in words, for the terminal and the page alike).
"""
