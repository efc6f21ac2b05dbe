"""Model participants that use the real HTTP and websocket protocol (`steakhouse bots`, `pilot`).

mind.py decides from the masked frames alone (pure, seeded); participant.py walks one participant
from entry to the completion code; swarm.py runs many at once and summarises; headless.py plays
the same mind against the server's trial state machine without sockets (for `power`).
"""
