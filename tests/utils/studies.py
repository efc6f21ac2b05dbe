"""Small study configs for tests that need a live trial to poke at."""

from __future__ import annotations

from pathlib import Path

# The smallest valid study config (the study tests edit it into the cases they check).
MINIMAL = """
slug = "mini"
title = "Mini"
consent = "ok?"
instructions = "play"
[factors]
planner = ["greedy"]
layout = ["island_1"]
[completion]
code = "MINI1"
"""


def one_trial_study(slug: str, *, layout: str = "island_1", extra: str = "") -> str:
    """One greedy-robot trial on `layout` with a horizon that never ends it, no questionnaire;
    `extra` adds top-level keys (e.g. `disconnect_grace_s = 30`)."""
    return f"""
slug = "{slug}"
title = "{slug} test"
horizon = 100000
consent = "Test consent."
instructions = "Test instructions."
{extra}

[factors]
planner = ["greedy"]
layout = ["{layout}"]

[questionnaire]
preset = "none"

[completion]
code = "{slug.upper()}-OK"
"""


def studies_dir(root: Path, **configs: str) -> Path:
    """A studies folder under `root` holding `<slug>.toml` for each config given."""
    folder = root / "studies"
    folder.mkdir(exist_ok=True)
    for slug, text in configs.items():
        (folder / f"{slug}.toml").write_text(text, encoding="utf-8")
    return folder
