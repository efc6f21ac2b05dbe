// Live view of a running trial: the full kitchen with the participant's FOV as an overlay, the
// human's KB next to the truth, the robot's belief and the planner's latency, from the admin
// socket (WS /ws/admin/trials/{id}?token=ADMIN), which sends an `admin_frame` every tick.

import { ReconnectingSocket, SocketState, wsUrl } from "../net/socket.js";
import { KitchenView } from "../render/kitchen.js";
import { fromAdminFrame } from "../render/scene.js";
import { h, mount } from "../ui/dom.js";
import { subtaskLabel } from "../ui/labels.js";
import { auth, adminApi } from "./auth.js";
import { LatencyStats, Overlays, timingsText } from "./overlays.js";

export async function showLive(app, trialId) {
  const trial = await adminApi.trial(trialId);
  const canvas = h("canvas", { testid: "live-canvas", role: "img", "aria-label": "The full kitchen; the participant's field of view is outlined" });
  const wrap = h("div", { class: "canvas-wrap" }, canvas);
  const status = h("p", { class: "muted", testid: "live-status", "aria-live": "polite" }, "connecting…");
  const overlays = new Overlays();
  mount(
    app,
    h(
      "section",
      { class: "card" },
      h("h1", {}, "Live: trial ", h("code", {}, trial.trial_id)),
      h("p", {}, `${trial.planner} · ${trial.layout} · seed ${trial.seed}`),
      status,
      h("div", { class: "viewer" }, h("div", {}, wrap, h("p", { class: "legend-inline" }, "Blue outline and tint: what the participant sees now; dimmed: outside their view.")), overlays.element),
      h("div", { class: "actions" }, h("a", { class: "button", href: `#/replay/${encodeURIComponent(trial.trial_id)}` }, "Replay from the start"), h("a", { class: "button", href: "javascript:history.back()" }, "Back")),
    ),
  );
  const view = new KitchenView(canvas, { container: wrap });
  const latency = new LatencyStats();
  let lastTick = -1;
  let tickMs = 250;
  let lastFrameAt = performance.now();
  let ended = false;

  function onFrame(frame) {
    lastFrameAt = performance.now();
    tickMs = frame.tick_hz ? 1000 / frame.tick_hz : tickMs;
    const fresh = frame.tick !== lastTick;
    lastTick = frame.tick;
    view.show(fromAdminFrame(frame), Math.min(tickMs * 0.9, 400));
    // planner_ms: this tick's decision, null when the planner missed its deadline.
    const hasLatency = "planner_ms" in frame;
    if (fresh && hasLatency) latency.add(frame.planner_ms, frame.planner_ms === null);
    if (typeof frame.deadline_misses === "number") latency.misses = frame.deadline_misses;
    overlays.update({
      info: [
        ["tick", String(frame.tick)],
        ["status", frame.status + (frame.connected === false ? " (participant disconnected)" : "")],
        ["orders left", String(frame.orders_left)],
        ["human's subtask", subtaskLabel(frame.human?.subtask)],
        ["robot's subtask", subtaskLabel(frame.robot?.subtask)],
        ["ticks left", String(frame.ticks_left ?? "–")],
        ["tick lateness", frame.lateness_ms === null || frame.lateness_ms === undefined ? "–" : `${frame.lateness_ms.toFixed(1)} ms`],
        ["station times", timingsText(trial.start.timings)],
      ],
      kb: frame.kb ?? null,
      truth: frame.truth ?? null, // computed by the server's perception code
      belief: frame.robot_info?.belief ?? null,
      actual: frame.human?.subtask ?? null,
      latency: { ...latency.summary(hasLatency ? frame.planner_ms : undefined, frame.fallback), instanceRate: frame.instance_fallback_rate },
    });
    status.textContent = `watching · tick ${frame.tick}`;
  }

  const socket = new ReconnectingSocket(wsUrl(`/ws/admin/trials/${encodeURIComponent(trialId)}?token=${encodeURIComponent(auth.token)}`), {
    onMessage: (msg) => {
      if (msg.type === "admin_frame") onFrame(msg);
      else if (msg.type === "admin_status" || msg.type === "trial_end") {
        status.replaceChildren(`This trial is ${msg.status} (tick ${msg.tick ?? "–"}). `, h("a", { href: `#/replay/${encodeURIComponent(trialId)}` }, "Open the replay"));
      } else if (msg.type === "error") status.textContent = `server: ${msg.message}`;
    },
    onState: (state) => {
      if (state === SocketState.RECONNECTING) status.textContent = "reconnecting…";
    },
    onGiveUp: (reason) => {
      status.textContent = `The live connection closed: ${reason}`;
    },
  });
  socket.connect();
  // The server stops broadcasting when a trial ends or pauses: after a quiet spell, ask it.
  const watchdog = setInterval(async () => {
    if (ended || performance.now() - lastFrameAt < 2000) return;
    try {
      const now = await adminApi.get(`/api/admin/trials/${encodeURIComponent(trialId)}`);
      if (now.status === "running") return;
      const replay = h("a", { href: `#/replay/${encodeURIComponent(trialId)}`, testid: "live-open-replay" }, "Open the replay");
      const why = now.status === "paused" ? "paused (the participant is disconnected)" : now.status;
      status.replaceChildren(`This trial is ${why} at tick ${now.last_tick ?? "–"}. `, replay);
      ended = now.status !== "paused";
    } catch {
      // the next round tries again
    }
  }, 1000);
  return {
    destroy() {
      clearInterval(watchdog);
      socket.close();
      view.destroy();
    },
  };
}
