"""Scripted participants that use the real HTTP and websocket protocol (`steakhouse bots`).

policy.py picks subtasks from what the masked frames showed (pure); participant.py walks one
participant from entry to the completion code; swarm.py runs many at once and summarises.
"""
