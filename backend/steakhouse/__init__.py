"""Steakhouse: FOV-aware human-robot collaboration study platform."""
