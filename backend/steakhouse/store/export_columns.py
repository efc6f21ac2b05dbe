"""The columns of the CSV exports: name, type, unit and how each value is computed.

One list per file, in the order the file writes them (that order is stable: new columns are
appended, except where docs/architecture.md's trials.csv contract places them: the paper's measures follow
`interruptions`). The codebook is generated from these same specs, so a column cannot be
exported without being documented. Columns that depend on the study (recruitment ids,
questionnaire items) are built by the `*_columns` functions from an `ExportContext`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import Literal

Kind = Literal["text", "integer", "number", "boolean", "datetime", "json"]

# Raw NASA-TLX: the unweighted mean of the six subscales (Hart 2006), when all six were asked.
TLX_ITEMS: tuple[str, ...] = (
    "tlx_mental",
    "tlx_physical",
    "tlx_temporal",
    "tlx_performance",
    "tlx_effort",
    "tlx_frustration",
)
TLX_RAW = "q_tlx_raw"


@dataclass(frozen=True, slots=True)
class Column:
    name: str
    kind: Kind
    description: str
    unit: str = ""


@dataclass(frozen=True, slots=True)
class ItemInfo:
    """A questionnaire item as the codebook describes it (from the study config)."""

    id: str
    prompt: str
    kind: str = "scale"
    min: int | None = None
    max: int | None = None
    step: int | None = None
    anchors: tuple[str, str] | None = None

    @property
    def scale(self) -> str:
        if self.kind != "scale":
            return "free text"
        text = f"{self.min}–{self.max}"
        if self.step and self.step != 1:
            text += f" in steps of {self.step}"
        if self.anchors:
            text += f" ({self.anchors[0]} … {self.anchors[1]})"
        return text


@dataclass(frozen=True, slots=True)
class ExportContext:
    """What the exports need to know about the study beyond its rows.

    Built by the caller (CLI, admin route) from the study config, so the storage layer does not
    depend on the study layer. `active_since`: unfinished participants idle since before it
    count as abandoned (the study's session timeout), as in the admin API.
    """

    study_slug: str
    study_id: int
    active_since: datetime
    items: tuple[ItemInfo, ...] = ()
    external_keys: tuple[str, ...] = field(default=())

    @property
    def has_tlx(self) -> bool:
        ids = {item.id for item in self.items}
        return all(item in ids for item in TLX_ITEMS)


def external_column(key: str) -> str:
    """Recruitment id key → column name (keys are already [A-Za-z][A-Za-z0-9_]*)."""
    return "ext_" + re.sub(r"[^A-Za-z0-9_]", "_", key)


def item_column(item_id: str) -> str:
    return f"q_{item_id}"


STUDY = Column("study", "text", "Study slug.")
PARTICIPANT_ID = Column("participant_id", "text", "Random participant id (p_…), the subject key of every file.")
TRIAL_ID = Column("trial_id", "text", "Random trial id (t_…); joins trials, events, answers.")
POSITION = Column("position", "integer", "Place of the trial in the participant's sequence, from 0 (practice).")
PRACTICE = Column(
    "practice",
    "boolean",
    "true for the practice trial; `steakhouse analyze` leaves these rows out by default.",
)
PLANNER = Column("planner", "text", "Planner condition the trial was assigned (within factor).")
LAYOUT = Column("layout", "text", "Kitchen layout of the trial (within factor).")
VIEW = Column(
    "view",
    "text",
    "How the participant saw the trial: top_down (the masked map) | first_person (the same "
    "masked frames in 3D from the human's eyes). A within or between factor when the study "
    "varies it (`factors.view` / `between.view`), else the study's one view.",
)


def _external_columns(context: ExportContext) -> list[Column]:
    return [
        Column(
            external_column(key),
            "text",
            f"Recruitment id `{key}` as given in the entry URL (empty if not given).",
        )
        for key in context.external_keys
    ]


# The browser and connection check before consent: its latest attempt (empty: never checked,
# e.g. a participant that entered through the API, like `steakhouse bots`).
CHECK_COLUMNS: tuple[Column, ...] = (
    Column("check_result", "text", "passed | failed: the latest browser check before consent."),
    Column(
        "check_reason",
        "text",
        "Why the check failed, `code: detail` joined by `; ` (codes: window_size, round_trip, "
        "webgl, device); empty when it passed.",
    ),
    Column(
        "check_rtt_ms",
        "number",
        "Median round trip of the check's websocket pings to the server (empty: none answered).",
        "ms",
    ),
    Column("check_window_width", "integer", "Browser window (viewport) width at the check.", "CSS px"),
    Column("check_window_height", "integer", "Browser window (viewport) height at the check.", "CSS px"),
    Column("check_webgl", "boolean", "WebGL worked (empty: not tested, the study does not need it)."),
    Column("check_touch_only", "boolean", "The only pointer was a touch screen (phone or tablet)."),
    Column("check_ua_family", "text", "Browser family from the User-Agent header (Chrome, Firefox, Safari, …)."),
    Column("check_attempts", "integer", "Checks made (a failed one may be retried)."),
    Column("checked_at", "datetime", "Time of the latest check.", "UTC"),
)


def participant_columns(context: ExportContext) -> list[Column]:
    return [
        STUDY,
        PARTICIPANT_ID,
        Column(
            "external_key",
            "text",
            "The identifying recruitment id, `KEY:value`: entering again with it resumes.",
        ),
        *_external_columns(context),
        Column("study_version", "integer", "Study config version the participant enrolled under."),
        Column(
            "order_index",
            "integer",
            "Index of the counterbalanced condition order assigned at enrolment, from 0 "
            "(empty: screened out, no order held).",
        ),
        Column("order_key", "text", "That order as text: `planner/layout` cells, in play order."),
        Column(
            "status",
            "text",
            "consent_pending | in_progress | completed | abandoned (idle longer than the "
            "study's session timeout without finishing) | excluded (flagged by a researcher) | "
            "screened_out (failed the browser check before consent; see check_reason).",
        ),
        Column("excluded", "boolean", "true when a researcher excluded the participant."),
        Column("exclusion_reason", "text", "The researcher's reason for the exclusion."),
        Column("created_at", "datetime", "Enrolment time.", "UTC"),
        Column("consented_at", "datetime", "Consent time (empty: not yet).", "UTC"),
        Column("completed_at", "datetime", "Time the completion code was issued.", "UTC"),
        Column("last_active_at", "datetime", "Last request or tick of this participant.", "UTC"),
        Column("trials_total", "integer", "Trials assigned, practice included."),
        Column("trials_done", "integer", "Trials finished (done or abandoned)."),
        *CHECK_COLUMNS,
    ]


# Metrics of a finished trial: the game loop computes them with
# `steakhouse.server.game.metrics.trial_metrics` over the trial's events (events.csv); the
# paper's measures in it are `steakhouse.sim.measures.trial_measures`, the function simulation
# uses, so a simulated episode and a participant's trial are measured alike.
METRIC_COLUMNS: tuple[Column, ...] = (
    Column(
        "completed",
        "boolean",
        "Every order delivered (orders_left = 0 on the last tick). Empty while unfinished.",
    ),
    Column(
        "end_reason",
        "text",
        "completed | horizon (tick limit) | time_limit (wall-clock limit); from the last tick.",
    ),
    Column("timesteps", "integer", "Ticks played (rows in events.csv).", "ticks"),
    Column("delivered", "integer", "Orders delivered by the end.", "orders"),
    Column("orders_left", "integer", "Orders not delivered at the end.", "orders"),
    Column(
        "interruptions",
        "integer",
        "Ticks where the human abandoned or changed its subtask before finishing it "
        "(events.interrupt = true): a direct command (arrow keys / interact) applied, or a new "
        "subtask picked while the current one was unfinished (paper Sec. VII-A).",
        "ticks",
    ),
    Column(
        "interruption_rate",
        "number",
        "interruptions per 100 timesteps (100 × interruptions / timesteps).",
        "per 100 ticks",
    ),
    Column(
        "redundant_actions",
        "integer",
        "The human's non-stay actions taken while pursuing a subtask that was later abandoned "
        "(ended by an interrupt, not completed): steps spent on work that was undone.",
        "actions",
    ),
    Column(
        "actions",
        "integer",
        "human_actions + robot_actions: the paper's total low-level actions.",
        "actions",
    ),
    Column("human_actions", "integer", "The human's non-stay actions (moves and interacts).", "actions"),
    Column("robot_actions", "integer", "The robot's non-stay actions (moves and interacts).", "actions"),
    Column(
        "subtask_picks",
        "integer",
        "Subtasks the participant picked (events with a subtask_picked).",
        "picks",
    ),
    Column(
        "subtask_changes",
        "integer",
        "Ticks where the subtask driving the human differs from the last one that drove it.",
        "changes",
    ),
    Column(
        "kb_gap_mean",
        "number",
        "Mean over ticks of the KB gap: tracked variables where the human's knowledge base "
        "differs from the world after the step (events.kb_gap).",
        "variables",
    ),
    Column("kb_gap_max", "integer", "Largest KB gap of any tick.", "variables"),
    Column(
        "robot_in_fov_ticks",
        "integer",
        "Ticks the robot stood inside the human's field of view.",
        "ticks",
    ),
    Column(
        "robot_in_fov_fraction",
        "number",
        "robot_in_fov_ticks / timesteps.",
        "fraction",
    ),
    Column(
        "planner_ms_p50",
        "number",
        "Median planner latency over the decisions answered in time, request to answer as the "
        "server saw it (linear-interpolated percentile).",
        "ms",
    ),
    Column("planner_ms_p95", "number", "95th percentile of the same latencies.", "ms"),
    Column(
        "deadline_misses",
        "integer",
        "Ticks where the planner had not answered in time and the robot made its fallback move.",
        "ticks",
    ),
    Column(
        "lateness_ms_p50",
        "number",
        "Median lateness of the tick loop against its schedule (server load indicator).",
        "ms",
    ),
    Column("lateness_ms_p99", "number", "99th percentile of the tick lateness.", "ms"),
    Column("lateness_ms_max", "number", "Largest tick lateness.", "ms"),
    Column("pauses", "integer", "Pauses (disconnects, restarts) that ended during the trial."),
    Column("paused_s", "number", "Total length of those pauses.", "s"),
)


def questionnaire_score_columns(context: ExportContext) -> list[Column]:
    columns = [
        Column(
            item_column(item.id),
            "text" if item.kind == "text" else "number",
            f"Answer to “{item.prompt}” ({item.scale}) after this trial; empty if not asked or not answered.",
        )
        for item in context.items
    ]
    if context.has_tlx:
        columns.append(
            Column(
                TLX_RAW,
                "number",
                "Raw NASA-TLX: unweighted mean of the six tlx_* answers (empty unless all six "
                "were answered). Higher is more workload (performance runs perfect → failure).",
                "0–100",
            )
        )
    return columns


def trial_columns(context: ExportContext) -> list[Column]:
    return [
        STUDY,
        PARTICIPANT_ID,
        Column("external_key", "text", "The participant's identifying recruitment id."),
        *_external_columns(context),
        Column("order_index", "integer", "The participant's counterbalanced order (see participants.csv)."),
        Column("participant_status", "text", "The participant's status (see participants.csv)."),
        Column(
            "participant_excluded",
            "boolean",
            "true when a researcher excluded the participant; filter these rows out.",
        ),
        TRIAL_ID,
        POSITION,
        PRACTICE,
        PLANNER,
        LAYOUT,
        Column("seed", "integer", "Seed of the trial's randomness (same seed + inputs = same trial)."),
        Column(
            "status",
            "text",
            "pending | running | paused | interrupted | done | abandoned. Metrics are filled for "
            "done and abandoned trials; an abandoned trial's metrics cover the ticks played.",
        ),
        Column("started_at", "datetime", "First tick.", "UTC"),
        Column("ended_at", "datetime", "End of the trial.", "UTC"),
        Column("duration_s", "number", "ended_at − started_at.", "s"),
        *METRIC_COLUMNS,
        *questionnaire_score_columns(context),
        VIEW,  # appended last: existing column positions stay as they were
    ]


TRIAL_KEY_COLUMNS: tuple[Column, ...] = (
    STUDY,
    PARTICIPANT_ID,
    TRIAL_ID,
    POSITION,
    PRACTICE,
    PLANNER,
    LAYOUT,
)


def _agent_columns(agent: str, who: str) -> list[Column]:
    return [
        Column(f"{agent}_x", "integer", f"{who}'s column after the step (x grows right).", "tiles"),
        Column(f"{agent}_y", "integer", f"{who}'s row after the step (y grows down).", "tiles"),
        Column(f"{agent}_facing_x", "integer", f"x of {who}'s facing unit vector."),
        Column(f"{agent}_facing_y", "integer", f"y of {who}'s facing unit vector."),
        Column(f"{agent}_holding", "text", f"What {who} holds after the step (empty: nothing)."),
    ]


# Payload keys copied as they are, in this order; the flattened agent columns come from
# `state`. Every other payload key is kept in the `extra` JSON column, so nothing is lost.
EVENT_PAYLOAD_COLUMNS: tuple[Column, ...] = (
    Column("human_action", "text", "Human's action this tick: up|down|left|right|stay|interact."),
    Column("robot_action", "text", "Robot's action this tick (same set)."),
    Column(
        "interrupt",
        "boolean",
        "true when the human abandoned or changed its subtask before finishing it: a direct "
        "command (arrow keys / interact; then human_subtask is empty), or a new subtask picked "
        "while the current one was unfinished.",
    ),
    Column("human_subtask", "text", "Subtask that produced the human's action (empty: none)."),
    Column("subtask_picked", "text", "Subtask the participant picked since the previous tick."),
    Column("subtask_outcome", "text", "Progress of that subtask after the step (active, done, …)."),
    Column("subtask_after", "text", "The human's current subtask after the step."),
)
EVENT_TAIL_COLUMNS: tuple[Column, ...] = (
    Column(
        "kb_gap",
        "integer",
        "KB gap after the step: tracked variables where the human's KB differs from the world.",
        "variables",
    ),
    Column("robot_in_fov", "boolean", "true when the robot stood in the human's FOV after the step."),
    Column("fov_tiles", "integer", "Number of tiles in the human's FOV after the step.", "tiles"),
    Column(
        "planner_ms",
        "number",
        "Planner latency for this tick's decision, request to answer (empty when missed).",
        "ms",
    ),
    Column("planner_compute_ms", "number", "Time the decision took inside the planner worker.", "ms"),
    Column("deadline_miss", "boolean", "true when the planner did not answer in time."),
    Column("fallback", "text", "The robot's fallback on a miss: last_plan | stay."),
    Column("planner_error", "text", "Planner error message, if one occurred."),
    Column("lateness_ms", "number", "How late this tick ran against the schedule.", "ms"),
    Column("elapsed_s", "number", "Trial time played so far (pauses excluded).", "s"),
    Column("delivered", "integer", "Orders delivered after the step.", "orders"),
    Column("orders_left", "integer", "Orders not yet delivered after the step.", "orders"),
    Column("done", "boolean", "true on the trial's last tick."),
    Column("end_reason", "text", "Why the trial ended (last tick only)."),
    Column("digest", "text", "Hash of the world state after the step (replay check)."),
    Column("kb", "json", "The human's KB after the step: variable → believed value."),
    Column(
        "kb_watch",
        "json",
        "KB variables in view but not yet acknowledged: variable → [status seen, ticks seen].",
    ),
    Column("fov", "json", "Tiles in the human's FOV after the step, as [[x, y], …]."),
    Column("events", "json", "Domain events of the step (pickups, deliveries, …)."),
    Column("robot_info", "json", "Planner diagnostics: belief over the human's subtask, plan, …"),
    Column("pauses", "json", "Pauses that ended before this tick: [{seconds, reason, …}]."),
    Column("state", "json", "The full world state after the step (agents, stations, counters, …)."),
    Column("extra", "json", "Any further payload fields this server version logs."),
    Column("recorded_at", "datetime", "When the row was written (batched, ≈1 s).", "UTC"),
)


def event_columns() -> list[Column]:
    return [
        *TRIAL_KEY_COLUMNS,
        Column("tick", "integer", "Tick number of the step, from 0.", "ticks"),
        *EVENT_PAYLOAD_COLUMNS,
        *_agent_columns("human", "the human"),
        *_agent_columns("robot", "the robot"),
        *EVENT_TAIL_COLUMNS,
    ]


def questionnaire_columns() -> list[Column]:
    return [
        *TRIAL_KEY_COLUMNS,
        Column("item_id", "text", "Questionnaire item (see the items table below)."),
        Column("item_kind", "text", "scale | text (empty: the item is not in the study config)."),
        Column("value_number", "number", "The answer on a scale item (empty with value_text: the item was skipped)."),
        Column(
            "value_text",
            "text",
            "The answer to a free-text item; control characters the participant sent appear as Unicode "
            "control pictures (NUL as U+2400), reversibly (docs/reliability.md).",
        ),
        Column("answered_at", "datetime", "When the answer was submitted.", "UTC"),
    ]


def names(columns: Sequence[Column]) -> list[str]:
    return [c.name for c in columns]
