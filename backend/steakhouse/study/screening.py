"""The browser and connection check before consent: what a study requires, judged from the
figures a participant's browser measured.

Pure: the server measures nothing here. It passes in the window size, the round trips of the
check socket's pings, whether WebGL works and whether the only pointer is a touch screen, and
gets back every requirement that is not met, each with a reason and how to fix it, in the words
the participant reads.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from steakhouse.study.config import Requirements, StudyConfig

FailureCode = Literal["window_size", "round_trip", "webgl", "device"]


@dataclass(frozen=True, slots=True)
class Figures:
    window_width: int
    window_height: int
    rtt_ms: tuple[float, ...]  # one per answered ping; empty when the check socket failed
    webgl: bool | None  # None: not tested (the study does not need it)
    touch_only: bool  # a coarse pointer and no fine one: a phone or a tablet

    @property
    def rtt_median_ms(self) -> float | None:
        return statistics.median(self.rtt_ms) if self.rtt_ms else None


@dataclass(frozen=True, slots=True)
class Failure:
    code: FailureCode
    detail: str  # short and technical, for the researcher's export
    message: str  # for the participant: what is wrong
    fix: str  # for the participant: what to do about it


def needs_webgl(config: StudyConfig) -> bool:
    """WebGL is needed when asked for, or (auto) when any trial shows the first-person view."""
    mode = config.requirements.webgl
    if mode != "auto":
        return mode == "required"
    return "first_person" in views_of(config)


def views_of(config: StudyConfig) -> set[str]:
    """Every view a participant of the study may get: the check runs before assignment, so a
    between-subject view counts with all its levels."""
    views = {config.view_of(condition) for condition in config.conditions}
    if config.between is not None:
        views.update(config.between.view)
    if config.practice is not None and config.practice.view is not None:
        views.add(config.practice.view)
    return views


def evaluate(requirements: Requirements, figures: Figures, *, webgl_needed: bool) -> list[Failure]:
    """Every requirement the figures miss, in the order the participant should fix them."""
    failures: list[Failure] = []
    if requirements.desktop_only and figures.touch_only:
        failures.append(
            Failure(
                "device",
                "touch-only device, study is desktop only",
                "This study needs a computer: it is played with a keyboard or a mouse, on a "
                "larger screen than a phone or tablet has.",
                "Please open the same link on a laptop or desktop computer.",
            )
        )
    window = _window_failure(requirements, figures)
    if window is not None:
        failures.append(window)
    rtt = _round_trip_failure(requirements, figures)
    if rtt is not None:
        failures.append(rtt)
    if webgl_needed and not figures.webgl:
        failures.append(
            Failure(
                "webgl",
                "WebGL unavailable, study shows a first-person view" if figures.webgl is False else "WebGL not tested",
                "Your browser cannot show 3-D graphics (WebGL is switched off or not available), "
                "and this study shows the kitchen in 3-D.",
                "Use a recent Chrome, Firefox, Edge or Safari, and make sure hardware "
                "acceleration is on in its settings; then check again.",
            )
        )
    return failures


def _window_failure(req: Requirements, figures: Figures) -> Failure | None:
    w, h = figures.window_width, figures.window_height
    if w >= req.min_window_width and h >= req.min_window_height:
        return None
    message = (
        f"Your browser window is {w} × {h} pixels; this study needs at least "
        f"{req.min_window_width} × {req.min_window_height}, so the kitchen and every task "
        "button fit on the screen at once."
    )
    if h >= req.min_window_width and w >= req.min_window_height:  # it would fit turned round
        way = "upright (portrait)" if w > h else "sideways (landscape)"
        fix = f"Turn your phone or tablet {way}, then check again."
    else:
        fix = (
            "Make the browser window bigger (maximise it), or zoom out with Ctrl and − "
            "(⌘ and − on a Mac), then check again."
        )
    detail = f"window {w}x{h} < {req.min_window_width}x{req.min_window_height}"
    return Failure("window_size", detail, message, fix)


def _round_trip_failure(req: Requirements, figures: Figures) -> Failure | None:
    median = figures.rtt_median_ms
    if median is None:
        return Failure(
            "round_trip",
            "no websocket round trip measured",
            "Your browser could not keep a live connection (a websocket) to the study server; the game needs one.",
            "A firewall, proxy, VPN or browser extension may be blocking it: try another "
            "network or another browser, then check again.",
        )
    if median <= req.max_round_trip_ms:
        return None
    return Failure(
        "round_trip",
        f"median round trip {median:.0f} ms > {req.max_round_trip_ms:.0f} ms ({len(figures.rtt_ms)} pings)",
        f"Your connection took {median:.0f} ms to answer the study server (the middle of "
        f"{len(figures.rtt_ms)} tries); this study needs {req.max_round_trip_ms:.0f} ms or less, "
        "because the game runs in real time.",
        "Move closer to your Wi-Fi router or use a cable, pause downloads, streaming and video "
        "calls, switch off a VPN, then check again.",
    )


def reason_text(failures: Sequence[Failure]) -> str | None:
    """The stored reason, e.g. `round_trip: median round trip 412 ms > 250 ms (10 pings)`."""
    if not failures:
        return None
    return "; ".join(f"{f.code}: {f.detail}" for f in failures)
