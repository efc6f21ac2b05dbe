// The game: the participant's masked view from the server's frames, the side panel with the
// subtask buttons, and the keyboard interrupts. The socket (net/socket.js) reconnects by itself
// and the server resumes the same trial; inputs are never queued across a reconnect.

import { ReconnectingSocket, SocketState, wsUrl } from "../net/socket.js";
import { drawObject } from "../render/kitchen.js";
import { fromFrame } from "../render/scene.js";
import { h, mount } from "../ui/dom.js";
import { objectLabel, subtaskLabel } from "../ui/labels.js";
import { hasTouch, touchControls } from "./touch.js";
import { viewFactory } from "./views.js";

// Keys by physical position (event.code), so WASD/E work on AZERTY and other layouts too.
const MOVE_CODES = { KeyW: "up", KeyA: "left", KeyS: "down", KeyD: "right" };
const MOVE_KEYS = { ArrowUp: "up", ArrowDown: "down", ArrowLeft: "left", ArrowRight: "right" };
const END_PAUSE_MS = 1200;
// After a frame that says "done", how long to wait for the server's trial_end (with the summary).
const END_WAIT_MS = 3000;
// The round summary moves on by itself after this long (Continue goes at once).
const SUMMARY_MS = 8000;

/** Play one trial to its end; resolves when the participant should move on. */
export async function playTrial(ctx, progress, trial) {
  const detail = await ctx.session.trial(trial.trial_id);
  const makeView = await viewFactory(detail); // top-down or first person, by the trial's view
  return new Promise((resolve) => {
    const game = new Game(ctx, progress, detail, resolve, makeView);
    game.start();
  });
}

class Game {
  constructor(ctx, progress, detail, done, makeView) {
    this.ctx = ctx;
    this.makeView = makeView;
    this.progress = progress;
    this.detail = detail;
    this.done = done;
    this.tickMs = 1000 / (detail.tick_hz || 4);
    this.lastFrame = null;
    this.lastFrameAt = 0;
    this.sentTick = null; // tick of the last input sent: one input per tick
    this.pending = null; // the latest input typed after that, sent with the next frame
    this.subtaskNames = [];
    this.finished = false;
    this.stalled = false;
    this.waitingReady = false; // on the ready step: the round's clock has not started
    this.endSummary = null; // trial_end's summary: the team's result for the round summary
    this.onKey = (e) => this.handleKey(e);
    // Leaving or reloading the page: say so at once, so the server pauses the trial before the
    // reloaded page connects. (Chromium closes a dying page's socket only after the next page
    // has loaded, by which time the trial would have run on unseen for a few ticks.) This page
    // never cancels an unload, so beforeunload always means the page is going.
    this.onLeave = () => this.socket?.close(1000, "page closed");
  }

  start() {
    this.buildDom();
    this.view = this.makeView(this.canvas, this.canvasWrap, { onMessage: (text) => this.showMessage(text) });
    this.title.textContent = roundTitle(this.progress, this.detail);
    this.exposeForTests();
    document.addEventListener("keydown", this.onKey);
    window.addEventListener("beforeunload", this.onLeave);
    window.addEventListener("pagehide", this.onLeave);
    const token = encodeURIComponent(this.ctx.session.token);
    this.socket = new ReconnectingSocket(wsUrl(`/ws/trials/${encodeURIComponent(this.detail.trial_id)}?token=${token}`), {
      onMessage: (msg) => this.handleMessage(msg),
      onState: (state, info) => this.handleSocketState(state, info),
      onGiveUp: (reason) => this.handleGiveUp(reason),
    }, { staleMs: Math.max(5000, this.tickMs * 12) });
    this.socket.connect();
    this.canvas.focus();
    this.watchdog = setInterval(() => this.checkStall(), 250);
  }

  /**
   * Frames stopped arriving although the socket looks open (a flaky network holds them back):
   * show it, and refuse inputs until frames flow again, since the browser would otherwise
   * buffer them and deliver them late. After staleMs the socket reconnects by itself.
   */
  checkStall() {
    if (this.finished || !this.lastFrameAt || this.socket.state !== SocketState.OPEN) return;
    const stalled = performance.now() - this.lastFrameAt > Math.max(1500, this.tickMs * 6);
    if (stalled === this.stalled) return;
    this.stalled = stalled;
    this.reconnecting.hidden = !stalled;
    this.reconnecting.textContent = stalled ? "Connection slow… waiting for the game" : "Reconnecting…";
    this.root.classList.toggle("is-reconnecting", stalled);
    this.connText.textContent = stalled ? "slow connection" : "connected";
    this.connText.dataset.state = stalled ? "reconnecting" : SocketState.OPEN;
  }

  buildDom() {
    this.canvas = h("canvas", {
      testid: "game-canvas",
      tabindex: "0",
      role: "img",
      "aria-label": "The kitchen as you see it. Tiles you cannot see are black.",
    });
    this.reconnecting = h("div", { class: "overlay", testid: "reconnecting", role: "status", hidden: true }, "Reconnecting…");
    this.endOverlay = h("div", { class: "overlay end", role: "status", hidden: true }, "Round complete");
    this.readyOverlay = h("div", { class: "overlay ready", hidden: true });
    this.canvasWrap = h("div", { class: "canvas-wrap" }, this.canvas, this.reconnecting, this.endOverlay, this.readyOverlay);
    this.title = h("h1", { class: "round-title" });
    this.tickText = h("span", { class: "tick", testid: "game-tick" }, "");
    this.connText = h("span", { class: "conn", testid: "connection-state" }, "connecting");
    this.ordersText = h("p", { class: "big", testid: "orders-left" }, "–");
    this.holdingIcon = h("canvas", { width: 40, height: 40, "aria-hidden": "true" });
    this.holdingText = h("span", { testid: "holding" }, "nothing");
    this.subtaskText = h("p", { testid: "current-subtask" }, "none");
    this.buttons = h("div", { class: "subtasks", role: "group", "aria-label": "Tasks" });
    this.message = h("p", { class: "message", "aria-live": "polite" });
    // A chosen task that turned out impossible on arrival: what the participant now sees there.
    this.feedback = h("p", { class: "task-feedback", testid: "task-feedback", role: "status", hidden: true });
    this.touch = hasTouch();
    const panel = h(
      "aside",
      { class: "side-panel", "aria-label": "Your status and tasks" },
      h(
        "div",
        { class: "stats" },
        h("div", { class: "stat" }, h("h2", {}, "Orders left"), this.ordersText),
        h("div", { class: "stat" }, h("h2", {}, "You hold"), h("p", { class: "holding" }, this.holdingIcon, this.holdingText)),
        h("div", { class: "stat current-task" }, h("h2", {}, "Current task"), this.subtaskText),
      ),
      this.feedback,
      h("h2", { class: "choose" }, "Choose a task"),
      this.buttons,
      this.touch ? touchControls((action, e) => this.tapMove(action, e)) : null,
      this.message,
      h(
        "p",
        { class: "keys muted" },
        h("kbd", {}, "1–9"), " task · ", h("kbd", {}, "←↑→↓"), "/", h("kbd", {}, "WASD"), " step · ",
        h("kbd", {}, "Space"), " wait · ", h("kbd", {}, "E"), "/", h("kbd", {}, "Enter"), " use",
      ),
    );
    const main = h("div", { class: "game-main" }, h("div", { class: "game-status" }, this.title, this.tickText, this.connText), this.canvasWrap);
    this.root = h("section", { class: this.touch ? "game touch" : "game", testid: "game" }, main, panel);
    // The page is sized to the window while a trial runs (css: body.in-game), so nothing scrolls.
    document.body.classList.add("in-game");
    mount(this.ctx.app, this.root);
  }

  exposeForTests() {
    // Tests read the last frame and the tile geometry to check the FOV mask pixel by pixel.
    window.__steakhouse = {
      trialId: this.detail.trial_id,
      firstFrame: null, // the first frame of this page load (a resume starts here)
      lastFrame: null,
      frames: 0,
      inputsSent: 0,
      view: this.view,
      socketState: () => this.socket?.state,
    };
  }

  handleMessage(msg) {
    switch (msg.type) {
      case "frame":
        this.handleFrame(msg);
        break;
      case "round_ready":
        this.showReady(msg.timeout_s);
        break;
      case "round_start":
        this.hideReady();
        break;
      case "trial_end":
        this.endSummary = msg.summary ?? null;
        this.finish();
        break;
      case "error":
        this.lastError = msg.message ?? msg.code ?? "The server refused that.";
        this.showMessage(this.lastError);
        break;
      default:
        break; // pongs and anything newer: nothing to do
    }
  }

  handleFrame(frame) {
    const now = performance.now();
    if (this.lastFrame && frame.tick < this.lastFrame.tick) return; // a stale frame after a resume
    // Slide agents over about one tick, measured from the actual arrival rate on this network.
    if (this.lastFrameAt) {
      const gap = now - this.lastFrameAt;
      if (gap > 0 && gap < 4 * this.tickMs) this.tickMs = 0.8 * this.tickMs + 0.2 * gap;
    }
    const fresh = !this.lastFrame || frame.tick !== this.lastFrame.tick;
    this.lastFrame = frame;
    this.lastFrameAt = now;
    this.checkStall();
    window.__steakhouse.lastFrame = frame;
    window.__steakhouse.firstFrame ??= frame;
    window.__steakhouse.frames += 1;
    // The view's shape, so the layout can give the canvas exactly the room it needs.
    const aspect = `${frame.width} / ${frame.height}`;
    if (aspect !== this.aspect) {
      this.aspect = aspect;
      this.root.style.setProperty("--view-aspect", aspect);
    }
    this.view.show(fromFrame(frame), Math.min(this.tickMs * 0.9, 450));
    this.updatePanel(frame);
    if (fresh && frame.feedback) this.showFeedback(frame.feedback.message);
    if (fresh && this.pending && this.sentTick !== frame.tick) {
      const msg = this.pending;
      this.pending = null;
      this.sendInput(msg);
    }
    // The server's trial_end follows (with the summary); close anyway if it does not come.
    if (frame.status === "done") setTimeout(() => this.finish(), END_WAIT_MS);
  }

  updatePanel(frame) {
    const horizon = this.detail.horizon;
    this.tickText.textContent = horizon ? `step ${frame.tick} of ${horizon}` : `step ${frame.tick}`;
    this.ordersText.textContent = String(frame.orders_left ?? "–");
    const holding = frame.human?.holding ?? null;
    this.holdingText.textContent = objectLabel(holding);
    const ictx = this.holdingIcon.getContext("2d");
    ictx.clearRect(0, 0, 40, 40);
    if (holding) drawObject(ictx, holding, 20, 20, 13, false);
    this.holdingIcon.hidden = !holding;
    const current = frame.human?.subtask ?? null;
    this.subtaskText.textContent = subtaskLabel(current);
    const names = frame.subtasks ?? [];
    if (names.join() !== this.subtaskNames.join()) this.buildButtons(names);
    for (const button of this.buttons.children) {
      const active = button.dataset.name === current;
      button.classList.toggle("current", active);
      button.setAttribute("aria-pressed", String(active));
    }
  }

  buildButtons(names) {
    const hadFocus = this.buttons.contains(document.activeElement);
    this.subtaskNames = names;
    this.buttons.replaceChildren(
      ...names.map((name, i) =>
        h(
          "button",
          {
            class: "subtask",
            testid: `subtask-${name}`,
            dataset: { name },
            "aria-keyshortcuts": i < 9 ? String(i + 1) : null,
            onclick: (e) => {
              this.chooseSubtask(name);
              // A mouse click leaves focus on the button; give it back to the game so Space
              // and Enter mean "wait" and "use" again, not "press this button once more".
              if (e.detail > 0) this.canvas.focus();
            },
          },
          i < 9 ? h("kbd", {}, String(i + 1)) : null,
          h("span", {}, subtaskLabel(name)),
        ),
      ),
    );
    if (hadFocus) this.buttons.querySelector("button")?.focus();
  }

  chooseSubtask(name) {
    if (!this.subtaskNames.includes(name)) return;
    this.sendInput({ type: "subtask", name });
  }

  interrupt(action) {
    this.sendInput({ type: "interrupt", action });
  }

  /** A tap on the touch pad: a move like its key; focus goes back to the game, as after a click. */
  tapMove(action, e) {
    this.interrupt(action);
    if (e.detail > 0) this.canvas.focus({ preventScroll: true });
  }

  /** The ready step: what this round is, its controls, and Start (the server's clock waits). */
  showReady(timeoutS) {
    this.waitingReady = true;
    const start = h("button", { class: "primary", testid: "round-ready", onclick: () => this.sendReady() }, "Start");
    this.readyCountdown = h("p", { class: "muted countdown" });
    const what = this.detail.practice
      ? "A short practice round to try the controls. It is not scored."
      : "Work with the robot to deliver all the orders. You only see what is in front of you.";
    this.readyOverlay.replaceChildren(
      h("h2", {}, roundTitle(this.progress, this.detail)),
      h("p", { class: "ready-what" }, what),
      h(
        "p",
        { class: "ready-keys" },
        this.touch ? "Tap a task, or steer with the pad." : "Tasks: buttons or 1–9 · step: arrows/WASD · wait: Space · use: E",
      ),
      start,
      this.readyCountdown,
    );
    this.readyOverlay.hidden = false;
    this.readyDeadline = timeoutS > 0 ? performance.now() + timeoutS * 1000 : null;
    this.tickCountdown();
    clearInterval(this.countdownTimer);
    this.countdownTimer = setInterval(() => this.tickCountdown(), 500);
    start.focus();
  }

  tickCountdown() {
    if (!this.readyDeadline) return;
    const left = Math.max(0, Math.ceil((this.readyDeadline - performance.now()) / 1000));
    this.readyCountdown.textContent = `The round starts by itself in ${left} s.`;
  }

  sendReady() {
    if (!this.waitingReady || this.socket.state !== SocketState.OPEN) return;
    if (this.socket.send({ type: "ready" })) {
      for (const b of this.readyOverlay.querySelectorAll("button")) b.disabled = true;
    }
  }

  hideReady() {
    this.waitingReady = false;
    clearInterval(this.countdownTimer);
    this.readyOverlay.hidden = true;
    this.readyOverlay.replaceChildren();
    this.canvas.focus({ preventScroll: true });
  }

  /** One input per tick: a second one in the same tick waits for the next frame (latest wins). */
  sendInput(msg) {
    if (this.finished) return;
    if (this.waitingReady) {
      this.showMessage("Press Start when you are ready.");
      return;
    }
    if (this.socket.state !== SocketState.OPEN || !this.lastFrame || this.stalled) {
      this.showMessage("Not connected: that input was not sent.");
      return;
    }
    if (this.sentTick === this.lastFrame.tick) {
      this.pending = msg;
      return;
    }
    if (this.socket.send(msg)) {
      this.sentTick = this.lastFrame.tick;
      window.__steakhouse.inputsSent += 1;
    }
  }

  handleKey(e) {
    if (this.finished || e.ctrlKey || e.metaKey || e.altKey) return;
    if (this.waitingReady) {
      // Enter or Space on the ready step is Start (the button has focus, so it clicks itself).
      if ((e.key === "Enter" || e.key === " ") && !(e.target instanceof HTMLButtonElement)) {
        e.preventDefault();
        this.sendReady();
      }
      return;
    }
    const onButton = e.target instanceof HTMLButtonElement;
    let action = MOVE_KEYS[e.key] ?? MOVE_CODES[e.code] ?? null;
    if (!action && e.key === " " && !onButton) action = "stay";
    if (!action && (e.code === "KeyE" || (e.key === "Enter" && !onButton))) action = "interact";
    const digit = /^(?:Digit|Numpad)([1-9])$/.exec(e.code);
    if (!action && !digit) return;
    e.preventDefault(); // no page scrolling on arrows/space
    // A held key repeats: one press is one input, never a stream of them.
    if (e.repeat) return;
    if (digit) {
      const name = this.subtaskNames[Number(digit[1]) - 1];
      if (name) this.chooseSubtask(name);
      return;
    }
    this.interrupt(action);
  }

  handleSocketState(state, info) {
    if (this.finished) return;
    const down = state === SocketState.RECONNECTING;
    this.stalled = false;
    // A fresh connection gets a frame at once; do not call it stalled before that.
    if (state === SocketState.OPEN && this.lastFrameAt) this.lastFrameAt = performance.now();
    this.reconnecting.hidden = !down;
    this.reconnecting.textContent = "Reconnecting…";
    this.root.classList.toggle("is-reconnecting", down);
    this.connText.textContent = state === SocketState.OPEN ? "connected" : down ? "reconnecting…" : state;
    this.connText.dataset.state = state;
    if (state !== SocketState.OPEN) {
      // Whatever was waiting belongs to a tick that is gone: drop it, never replay it.
      this.pending = null;
    }
    if (down && info.attempt > 3) this.showMessage("The connection is slow; your round continues as soon as it is back.");
  }

  async handleGiveUp(reason) {
    if (this.finished) return;
    try {
      const progress = await this.ctx.session.progress();
      if (progress.next.step !== "trial" || progress.next.trial_id !== this.detail.trial_id) {
        this.finish();
        return;
      }
    } catch {
      // fall through to the message
    }
    this.reconnecting.hidden = false;
    this.reconnecting.replaceChildren(
      h("p", {}, `The connection was closed: ${this.lastError ?? reason}.`),
      h("button", { class: "primary", onclick: () => location.reload() }, "Reload to continue"),
    );
  }

  showFeedback(text) {
    this.feedback.textContent = text;
    this.feedback.hidden = false;
    clearTimeout(this.feedbackTimer);
    this.feedbackTimer = setTimeout(() => {
      this.feedback.hidden = true;
    }, 4000);
  }

  showMessage(text) {
    this.message.textContent = text;
    clearTimeout(this.messageTimer);
    this.messageTimer = setTimeout(() => {
      this.message.textContent = "";
    }, 4000);
  }

  finish() {
    if (this.finished) return;
    this.finished = true;
    this.waitingReady = false;
    clearInterval(this.watchdog);
    clearInterval(this.countdownTimer);
    this.readyOverlay.hidden = true;
    document.removeEventListener("keydown", this.onKey);
    window.removeEventListener("beforeunload", this.onLeave);
    window.removeEventListener("pagehide", this.onLeave);
    this.socket.close();
    this.reconnecting.hidden = true;
    this.endOverlay.hidden = false;
    for (const b of this.buttons.querySelectorAll("button")) b.disabled = true;
    const leave = () => {
      this.view.destroy();
      document.body.classList.remove("in-game");
      this.done();
    };
    if (this.detail.round_summary && this.endSummary) {
      this.showSummary(this.endSummary, leave);
      return;
    }
    setTimeout(leave, END_PAUSE_MS);
  }

  /** The end-of-round summary: the team's result (never anything about the robot's planner). */
  showSummary(summary, leave) {
    let gone = false;
    const once = () => {
      if (gone) return;
      gone = true;
      clearTimeout(timer);
      leave();
    };
    const timer = setTimeout(once, SUMMARY_MS);
    const next = h("button", { class: "primary", testid: "round-summary-continue", onclick: once }, "Continue");
    this.endOverlay.replaceChildren(
      h(
        "div",
        { class: "summary", testid: "round-summary", role: "status" },
        h("h2", {}, `${roundTitle(this.progress, this.detail)}: done`),
        h("p", {}, summaryText(summary)),
        next,
      ),
    );
    next.focus();
  }
}

/** "Practice round" or "Round 2 of 4" (measured rounds only, as the header counts them). */
function roundTitle(progress, detail) {
  if (detail.practice) return "Practice round";
  const measured = progress.trials.filter((t) => !t.practice);
  const number = measured.findIndex((t) => t.trial_id === detail.trial_id) + 1;
  return `Round ${number} of ${measured.length}`;
}

/** "3 of 4 orders delivered in 180 steps", from trial_end's summary. */
export function summaryText(summary) {
  const orders = summary.orders ?? 0;
  const delivered = summary.delivered ?? 0;
  const noun = orders === 1 ? "order" : "orders";
  const steps = `${summary.timesteps} ${summary.timesteps === 1 ? "step" : "steps"}`;
  if (summary.completed) return `All ${orders} ${noun} delivered in ${steps}.`;
  const why = summary.reason === "time_limit" ? " (time is up)" : summary.reason === "horizon" ? " (out of steps)" : "";
  return `${delivered} of ${orders} ${noun} delivered in ${steps}${why}.`;
}
