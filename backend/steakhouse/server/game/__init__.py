"""The real-time game: per-trial tick loops over websockets (see docs/architecture.md, websocket contract).

Pure parts (no I/O): messages (client message validation), frames (masked participant frame and
full admin frame), trial_runner (one trial's state machine), metrics (per-trial metrics from
event rows), memory_codec (planner memory <-> JSON). With I/O: planner_pool (worker processes),
connection (one socket's outbox and rate limit), live (one running trial and its tick),
storage (the database work, run in threads), manager (tick loops, sockets, pause/resume).
"""
