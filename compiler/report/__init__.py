"""The report stage: what a person reads of a cost table or a plan in a terminal.

tables.py (Table II, the hyperarcs, a timeline, what the solver proved), figures.py (the
paper's Fig. 4 and Fig. 5, shared with the dashboard), progress.py (the CLI's progress bar).
"""
