// Replay of a trial from its stored per-tick events: a scrubber, play/pause, speed, the same
// overlays as the live view, and markers on the timeline for subtask choices and interrupts.
//
// Step 0 is the start of the trial (sent by the server with the trial); step i > 0 is the world
// after the i-th stored tick, shown with that tick's FOV, KB, belief and planner latency, and
// the truth the server computed for it.

import { KitchenView } from "../render/kitchen.js";
import { fromWorld } from "../render/scene.js";
import { h, mount } from "../ui/dom.js";
import { subtaskLabel } from "../ui/labels.js";
import { adminApi } from "./auth.js";
import { ParticipantEyes } from "./eyes.js";
import { LatencyStats, Overlays, timingsText } from "./overlays.js";

const SPEEDS = [0.25, 0.5, 1, 2, 4, 8];
const BASE_HZ = 4; // 1x = the paper's pace, four ticks a second

async function allEvents(trialId) {
  const rows = [];
  let after = -1;
  for (;;) {
    const page = await adminApi.get(`/api/admin/trials/${encodeURIComponent(trialId)}/events?after_tick=${after}&limit=5000`);
    rows.push(...page.events.map((e) => ({ ...e.payload, truth: e.truth })));
    if (page.next_after_tick === null || page.next_after_tick === undefined || !page.events.length) break;
    after = page.next_after_tick;
  }
  rows.sort((a, b) => a.tick - b.tick);
  return rows;
}

export async function showReplay(app, trialId) {
  const trial = await adminApi.trial(trialId);
  const [layout, rows] = await Promise.all([adminApi.get(`/api/admin/layouts/${encodeURIComponent(trial.layout)}`), allEvents(trialId)]);
  const start = trial.start;
  const steps = [{ state: start.state, kb: start.kb, truth: start.truth, row: null }, ...rows.map((row) => ({ state: row.state, kb: row.kb ?? null, truth: row.truth, row }))];
  const last = steps.length - 1;
  // The FOV of each step, for the participant's eyes (step 0: the start's, from the server).
  const eyeSteps = steps.map((step) => ({ state: step.state, fov: step.row?.fov ?? start.fov ?? [] }));

  // Latency percentiles up to each step, so scrubbing shows what was known at that point.
  const stats = [];
  {
    const running = new LatencyStats();
    for (const step of steps) {
      if (step.row) running.add(step.row.planner_ms, step.row.deadline_miss);
      stats.push({ p50: running.quantile(0.5), p95: running.quantile(0.95), misses: running.misses });
    }
  }

  const canvas = h("canvas", { testid: "replay-canvas", role: "img", "aria-label": "The full kitchen at the chosen step; the participant's field of view is outlined" });
  const wrap = h("div", { class: "canvas-wrap" }, canvas);
  const overlays = new Overlays();
  const scrubber = h("input", { type: "range", min: "0", max: String(last), value: "0", step: "1", testid: "replay-scrubber", "aria-label": "Step", id: "replay-scrubber" });
  const play = h("button", { class: "primary", testid: "replay-play", "aria-pressed": "false" }, "▶ Play");
  const back = h("button", { class: "small", testid: "replay-back", "aria-label": "One step back" }, "◀ step");
  const fwd = h("button", { class: "small", testid: "replay-forward", "aria-label": "One step forward" }, "step ▶");
  const speed = h("select", { testid: "replay-speed", "aria-label": "Speed" }, SPEEDS.map((s) => h("option", { value: String(s), selected: s === 1 }, `${s}×`)));
  const tickText = h("span", { testid: "replay-tick", "aria-live": "off" });
  const markers = h(
    "div",
    { class: "markers", "aria-hidden": "true" },
    steps.flatMap((step, i) => {
      const row = step.row;
      if (!row || !last) return [];
      const left = `${(i / last) * 100}%`;
      const out = [];
      if (row.subtask_picked) out.push(h("span", { class: "marker subtask", style: { left }, title: `tick ${row.tick}: picked ${subtaskLabel(row.subtask_picked)}` }));
      if (row.interrupt) out.push(h("span", { class: "marker interrupt", style: { left }, title: `tick ${row.tick}: interrupt ${row.human_action}` }));
      return out;
    }),
  );
  const eyes = new ParticipantEyes({ topDown: wrap, fovDegrees: trial.fov_degrees, rememberSeen: trial.remember_seen, onToggle: () => show(index, false) });
  const picks = rows.filter((r) => r.subtask_picked).length;
  const interrupts = rows.filter((r) => r.interrupt).length;

  mount(
    app,
    h(
      "section",
      { class: "card", testid: "replay" },
      h("h1", {}, "Replay: trial ", h("code", {}, trial.trial_id)),
      h("p", {}, `${trial.planner} · ${trial.layout} · seed ${trial.seed} · ${trial.status} · ${rows.length} ticks stored`),
      rows.length ? null : h("p", { class: "message" }, "No events are stored for this trial yet."),
      h(
        "div",
        { class: "viewer" },
        h(
          "div",
          {},
          wrap,
          h("div", { class: "timeline" }, scrubber, markers),
          h("p", { class: "legend-inline" }, `▲ subtask chosen (${picks}) · ◆ interrupt (${interrupts}). Keys: Space play/pause, ← → step.`),
          eyes.wrap,
          h("div", { class: "replay-controls" }, play, back, fwd, h("label", {}, "Speed ", speed), eyes.toggle, tickText),
        ),
        overlays.element,
      ),
    ),
  );

  const view = new KitchenView(canvas, { container: wrap });
  let index = 0;
  let playing = false;
  let timer = 0;

  function show(i, animate) {
    const stepped = i === index + 1;
    index = Math.max(0, Math.min(last, i));
    scrubber.value = String(index);
    const { state, kb, truth, row } = steps[index];
    const ms = animate ? Math.min(250, 900 / (BASE_HZ * Number(speed.value))) : 0;
    view.show(fromWorld(layout, state, row?.fov ?? null), ms);
    eyes.show(layout, eyeSteps, index, ms, { stepped });
    tickText.textContent = `step ${index} of ${last}${row ? ` (tick ${row.tick})` : " (start)"}`;
    const s = stats[index];
    overlays.update({
      info: [
        ["step", `${index} / ${last}`],
        ["human did", row ? `${row.human_action}${row.interrupt ? " (interrupt)" : ""}` : "–"],
        ["robot did", row?.robot_action ?? "–"],
        ["human's subtask", subtaskLabel(row?.human_subtask ?? null)],
        ["picked this tick", row?.subtask_picked ? subtaskLabel(row.subtask_picked) : "–"],
        ["orders left", String(row?.orders_left ?? state.orders - state.delivered)],
        ["robot in FOV", row ? (row.robot_in_fov ? "yes" : "no") : "–"],
        ["station times", timingsText(start.timings)],
      ],
      kb,
      truth,
      belief: row?.robot_info?.belief ?? null,
      actual: row?.human_subtask ?? null,
      latency: row ? { now: row.deadline_miss ? null : row.planner_ms, fallback: row.fallback, ...s } : null,
    });
    window.__steakhouse = { replay: { index, last, tick: row?.tick ?? null, playing, eyes: eyes.on } };
  }

  function setPlaying(on) {
    playing = on && index < last;
    play.textContent = playing ? "❚❚ Pause" : "▶ Play";
    play.setAttribute("aria-pressed", String(playing));
    clearTimeout(timer);
    if (playing) schedule();
    if (window.__steakhouse?.replay) window.__steakhouse.replay.playing = playing;
  }

  function schedule() {
    timer = setTimeout(() => {
      if (!playing) return;
      show(index + 1, true);
      if (index >= last) setPlaying(false);
      else schedule();
    }, 1000 / (BASE_HZ * Number(speed.value)));
  }

  scrubber.addEventListener("input", () => {
    setPlaying(false);
    show(Number(scrubber.value), false);
  });
  play.addEventListener("click", () => {
    if (!playing && index >= last) show(0, false);
    setPlaying(!playing);
  });
  back.addEventListener("click", () => {
    setPlaying(false);
    show(index - 1, true);
  });
  fwd.addEventListener("click", () => {
    setPlaying(false);
    show(index + 1, true);
  });
  speed.addEventListener("change", () => {
    if (playing) setPlaying(true);
  });
  const onKey = (e) => {
    const tag = e.target?.tagName;
    if (tag === "INPUT" || tag === "SELECT" || tag === "TEXTAREA" || e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.key === " " && tag !== "BUTTON") {
      e.preventDefault();
      play.click();
    } else if (e.key === "ArrowRight") {
      e.preventDefault();
      fwd.click();
    } else if (e.key === "ArrowLeft") {
      e.preventDefault();
      back.click();
    }
  };
  document.addEventListener("keydown", onKey);
  show(0, false);
  return {
    destroy() {
      setPlaying(false);
      document.removeEventListener("keydown", onKey);
      view.destroy();
      eyes.destroy();
    },
  };
}
