"""The execution stage: a plan carried out in simulated time, logged so a killed run resumes.

session.py (the Session, the driver that advances a run), with what it is made of:
state.py (the run's frozen state and its unchanging context), transitions.py (the one pure
transition: what an event does to a state), events.py (events, task states, the simulated
worker), allocation.py (what is being run and what a replan answers), structure.py (who waits
for whom), fatigue_track.py (eqs. 4-6 along the run, with each agent's model as the plan
carries it), clockwork.py (the next event by itself), actions.py (the event a person's key
makes), replanning.py (CP-SAT from the plan file alone); runlog.py (the append-only log),
start.py (what to run and the checks before), headless.py (`rolecast run --headless`).
"""
