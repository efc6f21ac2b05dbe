// The browser and connection check before consent: window size, the round trip of a few pings
// over a websocket to the server, WebGL where the study needs it. The server judges the figures
// against the study's requirements; a pass enrols the participant (the answer carries the
// entry), a failure says why and how to fix it, and the participant may check again.

import { ApiError, api, withRetry } from "../net/api.js";
import { wsUrl } from "../net/socket.js";
import { h, mount } from "../ui/dom.js";

const PING_TIMEOUT_MS = 3000;
const OPEN_TIMEOUT_MS = 8000;

/** Round trips (ms) of `count` pings sent one after another; [] if the socket cannot open. */
export function measureRoundTrips(count) {
  return new Promise((resolve) => {
    const samples = [];
    let ws;
    let sentAt = 0;
    let timer = 0;
    const finish = () => {
      clearTimeout(timer);
      if (ws) {
        ws.onclose = null;
        ws.onmessage = null;
        try {
          ws.close(1000, "check done");
        } catch {
          // already closed
        }
      }
      resolve(samples);
    };
    const ping = () => {
      if (samples.length >= count) {
        finish();
        return;
      }
      sentAt = performance.now();
      ws.send(JSON.stringify({ type: "ping", seq: samples.length }));
      clearTimeout(timer);
      // A ping that never comes back ends the measurement with what was answered so far.
      timer = setTimeout(finish, PING_TIMEOUT_MS);
    };
    try {
      ws = new WebSocket(wsUrl("/ws/check"));
    } catch {
      resolve(samples);
      return;
    }
    timer = setTimeout(finish, OPEN_TIMEOUT_MS);
    ws.onopen = ping;
    ws.onmessage = (event) => {
      let msg;
      try {
        msg = JSON.parse(event.data);
      } catch {
        return;
      }
      if (msg.type !== "pong" || msg.seq !== samples.length) return;
      samples.push(Math.round((performance.now() - sentAt) * 10) / 10);
      ping();
    };
    ws.onclose = finish;
  });
}

/** True when a WebGL context can be made (a throw-away canvas, released at once). */
export function webglWorks() {
  try {
    const canvas = document.createElement("canvas");
    const gl = canvas.getContext("webgl2") || canvas.getContext("webgl");
    if (!gl) return false;
    gl.getExtension("WEBGL_lose_context")?.loseContext();
    return true;
  } catch {
    return false;
  }
}

/** A phone or tablet: a coarse pointer and no fine one (a mouse or a trackpad). */
export function touchOnly() {
  return matchMedia("(pointer: coarse)").matches && !matchMedia("(any-pointer: fine)").matches;
}

/** The figures the server judges (it reads the browser family from the request itself). */
async function measure(requirements) {
  const rtt = await measureRoundTrips(requirements.pings);
  return {
    window_width: window.innerWidth,
    window_height: window.innerHeight,
    rtt_ms: rtt,
    webgl: requirements.webgl ? webglWorks() : null,
    touch_only: touchOnly(),
  };
}

function checkingCard(requirements) {
  return h(
    "section",
    { class: "card check", testid: "browser-check", "aria-busy": "true" },
    h("h1", {}, "Checking your browser"),
    h("p", {}, "A few seconds: we check that the game fits your window and that your connection is quick enough for a game that runs in real time."),
    h("p", { class: "muted", role: "status" }, requirements.webgl ? "Measuring the connection and testing 3-D graphics…" : "Measuring the connection…"),
  );
}

function failedCard(result, onRetry) {
  // A phone on a desktop-only study: nothing to fix on this device, so no "check again".
  const deviceOnly = result.reasons.every((r) => r.code === "device");
  const retry = deviceOnly ? null : h("button", { class: "primary", testid: "check-retry", onclick: onRetry }, "Check again");
  const figures = [
    `window ${result.window_width} × ${result.window_height}`,
    result.rtt_ms === null ? "no connection measured" : `round trip ${Math.round(result.rtt_ms)} ms`,
    result.ua_family,
  ].join(" · ");
  const section = h(
    "section",
    { class: "card check failed", testid: "check-failed", role: "alert", tabindex: "-1" },
    h("h1", {}, deviceOnly ? "This study is for computers" : "Your browser is not ready for this study yet"),
    h("p", {}, deviceOnly ? "Thank you for your interest. Nothing has started, and no place in the study was used." : "Nothing has started, and no place in the study was used. Please fix what is listed below, then check again."),
    h(
      "ul",
      { class: "check-reasons" },
      result.reasons.map((r) => h("li", { dataset: { code: r.code }, testid: `check-reason-${r.code}` }, h("p", { class: "reason" }, r.message), h("p", { class: "fix" }, h("strong", {}, "How to fix it: "), r.fix))),
    ),
    h("p", { class: "muted figures" }, `Measured: ${figures}.`),
    retry ? h("div", { class: "actions" }, retry) : null,
    h("p", { class: "muted" }, "If you cannot fix it, please return the study on the recruitment platform so your place goes to someone else."),
  );
  return { section, retry };
}

/**
 * Run the check until it passes; resolves with the entry (participant id, token, trials) the
 * server gives on a pass. `post(figures)` sends the figures and returns the server's verdict.
 */
export async function runCheck(ctx, requirements, post) {
  for (;;) {
    mount(ctx.app, checkingCard(requirements));
    const figures = await measure(requirements);
    const result = await post(figures);
    if (result.passed) return result.entry;
    await new Promise((resolve) => {
      const { section, retry } = failedCard(result, resolve);
      mount(ctx.app, section);
      (retry ?? section).focus();
    });
  }
}

/** POST the figures for this study and these recruitment ids. */
export function postCheck(slug, externalIds) {
  return (figures) =>
    withRetry(() => api.post(`/api/studies/${encodeURIComponent(slug)}/checks`, { external_ids: externalIds, ...figures })).catch((err) => {
      if (err instanceof ApiError && err.status === 404) throw new ApiError(404, "This study does not exist or has been closed.", err.body);
      throw err;
    });
}
