"""The browser check's judgement: which requirement fails, with which reason and fix; the
`[requirements]` table's validation; browser families from user agents."""

from __future__ import annotations

import pytest
from steakhouse.server.services.screening import ua_family
from steakhouse.study.config import Requirements, parse_study_text
from steakhouse.study.errors import StudyError
from steakhouse.study.screening import Figures, evaluate, needs_webgl, reason_text

from tests.utils.studies import MINIMAL

GOOD = Figures(window_width=1280, window_height=720, rtt_ms=(20.0, 22.0, 400.0), webgl=None, touch_only=False)


def figures(**changes: object) -> Figures:
    return Figures(**{**{f: getattr(GOOD, f) for f in GOOD.__slots__}, **changes})  # type: ignore[arg-type]


def test_defaults_pass_a_desktop_and_a_phone_in_portrait() -> None:
    req = Requirements()
    assert evaluate(req, GOOD, webgl_needed=False) == []
    phone = figures(window_width=390, window_height=844, touch_only=True)
    assert evaluate(req, phone, webgl_needed=False) == []
    # The median, not the mean: one slow ping among fast ones does not fail the check.
    assert GOOD.rtt_median_ms == 22.0


def test_each_requirement_fails_with_its_own_reason() -> None:
    req = Requirements(min_window_width=1024, min_window_height=600, max_round_trip_ms=100, desktop_only=True)
    bad = figures(window_width=800, window_height=500, rtt_ms=(150.0, 160.0, 170.0), webgl=False, touch_only=True)
    failures = evaluate(req, bad, webgl_needed=True)
    assert [f.code for f in failures] == ["device", "window_size", "round_trip", "webgl"]
    assert "laptop or desktop" in failures[0].fix
    assert "800 × 500" in failures[1].message and "1024 × 600" in failures[1].message
    assert "160 ms" in failures[2].message and "100 ms" in failures[2].message
    assert "hardware acceleration" in failures[3].fix
    assert reason_text(failures) == (
        "device: touch-only device, study is desktop only; window_size: window 800x500 < 1024x600; "
        "round_trip: median round trip 160 ms > 100 ms (3 pings); "
        "webgl: WebGL unavailable, study shows a first-person view"
    )
    assert reason_text([]) is None


def test_no_round_trip_at_all_is_a_failure_that_names_websockets() -> None:
    (failure,) = evaluate(Requirements(), figures(rtt_ms=()), webgl_needed=False)
    assert failure.code == "round_trip" and "websocket" in failure.message
    assert failure.detail == "no websocket round trip measured"


def test_window_fix_says_which_way_to_turn_a_device() -> None:
    req = Requirements(min_window_width=360, min_window_height=500)
    (sideways,) = evaluate(req, figures(window_width=740, window_height=360), webgl_needed=False)
    assert "upright" in sideways.fix
    wide = Requirements(min_window_width=900, min_window_height=400)
    (upright,) = evaluate(wide, figures(window_width=420, window_height=900), webgl_needed=False)
    assert "sideways" in upright.fix
    (small,) = evaluate(req, figures(window_width=300, window_height=300), webgl_needed=False)
    assert "zoom out" in small.fix


def test_webgl_is_needed_when_asked_or_for_a_first_person_view() -> None:
    config = parse_study_text(MINIMAL)
    assert needs_webgl(config) is False
    assert needs_webgl(parse_study_text(MINIMAL + '[requirements]\nwebgl = "required"\n')) is True
    assert needs_webgl(parse_study_text(MINIMAL + '[requirements]\nwebgl = "not_required"\n')) is False
    assert needs_webgl(parse_study_text('view = "first_person"\n' + MINIMAL)) is True
    within = MINIMAL.replace('layout = ["island_1"]', 'layout = ["island_1"]\nview = ["top_down", "first_person"]')
    assert needs_webgl(parse_study_text(within)) is True
    between = MINIMAL + '[between]\nview = ["top_down", "first_person"]\n'
    assert needs_webgl(parse_study_text(between)) is True
    practice_only = MINIMAL + '[practice]\nlayout = "practice"\nview = "first_person"\n'
    assert needs_webgl(parse_study_text(practice_only)) is True
    assert (
        needs_webgl(parse_study_text('view = "first_person"\n' + MINIMAL + '[requirements]\nwebgl = "not_required"\n'))
        is False
    )


def test_requirements_table_is_validated_with_named_fields() -> None:
    with pytest.raises(StudyError) as info:
        parse_study_text(MINIMAL + "[requirements]\nmax_round_trip = 100\npings = 1\n", source="s.toml")
    problems = info.value.problems
    assert any("requirements.max_round_trip: unknown key (did you mean 'max_round_trip_ms'?)" in p for p in problems)
    assert any(p.startswith("s.toml: requirements.pings:") for p in problems)


WEBKIT = "AppleWebKit/537.36 (KHTML, like Gecko)"
SAFARI_KIT = "AppleWebKit/605.1.15 (KHTML, like Gecko)"


@pytest.mark.parametrize(
    ("agent", "family"),
    [
        (f"Mozilla/5.0 (Windows NT 10.0; Win64; x64) {WEBKIT} Chrome/131.0.0.0 Safari/537.36", "Chrome"),
        (f"Mozilla/5.0 (Windows NT 10.0; Win64; x64) {WEBKIT} Chrome/131.0.0.0 Safari/537.36 Edg/131.0.0.0", "Edge"),
        (f"Mozilla/5.0 (Macintosh; Intel Mac OS X 14_2) {SAFARI_KIT} Version/17.2 Safari/605.1.15", "Safari"),
        (
            f"Mozilla/5.0 (iPhone; CPU iPhone OS 17_2 like Mac OS X) {SAFARI_KIT} CriOS/131.0 Mobile Safari/604.1",
            "Chrome",
        ),
        ("Mozilla/5.0 (Android 14; Mobile; rv:133.0) Gecko/133.0 Firefox/133.0", "Firefox"),
        (
            f"Mozilla/5.0 (Linux; Android 14) {WEBKIT} SamsungBrowser/25.0 Chrome/121.0 Mobile Safari/537.36",
            "Samsung Internet",
        ),
        (f"Mozilla/5.0 (X11; Linux x86_64) {WEBKIT} HeadlessChrome/131.0.0.0 Safari/537.36", "Chrome Headless"),
        ("curl/8.5.0", "other"),
        (None, "other"),
    ],
)
def test_browser_family_from_the_user_agent(agent: str | None, family: str) -> None:
    assert ua_family(agent) == family
