"""Use cases behind the routes: each takes a session and typed arguments, and commits."""
