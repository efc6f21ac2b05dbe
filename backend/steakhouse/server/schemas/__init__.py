"""Request and response bodies, apart from the ORM tables (routes never return a table).

Participant-facing schemas never carry a trial's planner: the participant is blind to it.
"""
