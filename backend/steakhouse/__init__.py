"""Steakhouse: FOV-aware human-robot collaboration study platform."""

from steakhouse import _native

# The mypyc-compiled planner modules are used only while they match their sources (_native.py).
_native.install()
