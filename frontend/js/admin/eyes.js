// The replay's "participant's eyes": any step of a trial drawn in first person, from the
// replay's stored events masked to that tick's FOV tiles (render/scene.js maskToFov), the same
// mask the server applied to the participant's live frame. three.js loads on first use.

import { fromWorld, maskToFov } from "../render/scene.js";
import { h } from "../ui/dom.js";

export class ParticipantEyes {
  /**
   * `topDown`: the element of the top-down view, hidden while the eyes are shown.
   * `fovDegrees`, `rememberSeen`: the study's. `onToggle()`: redraw the current step.
   */
  constructor({ topDown, fovDegrees, rememberSeen, onToggle }) {
    this.topDown = topDown;
    this.fovDegrees = fovDegrees;
    this.rememberSeen = rememberSeen;
    this.on = false;
    this.view = null;
    this.canvas = h("canvas", { testid: "replay-eyes-canvas", role: "img", "aria-label": "The kitchen through the participant's eyes at the chosen step: only what their field of view held" });
    this.wrap = h("div", { class: "canvas-wrap", hidden: true }, this.canvas);
    this.toggle = h("button", { class: "small", testid: "replay-eyes", "aria-pressed": "false", title: "Show this step in first person, as the participant saw it" }, "Participant's eyes");
    this.toggle.addEventListener("click", async () => {
      await this.setOn(!this.on);
      onToggle();
    });
  }

  async setOn(on) {
    if (on && !this.view) {
      const { FirstPersonView } = await import("../render/first_person.js");
      this.wrap.hidden = false; // sized before the view measures its container
      this.view = new FirstPersonView(this.canvas, { container: this.wrap, fovDegrees: this.fovDegrees, rememberSeen: this.rememberSeen });
      window.__fpvScene = () => ({ drawn: this.view.drawn(), eyes: this.view.eyes(), frames: this.view.frames });
      window.__fpvView = this.view; // tests and screenshots
    }
    this.on = on;
    this.wrap.hidden = !on;
    this.topDown.hidden = on;
    this.toggle.setAttribute("aria-pressed", String(on));
    this.toggle.textContent = on ? "Top-down view" : "Participant's eyes";
    if (on) this.view.resize();
  }

  /**
   * Show step `index` of `steps` ({state, fov}) when on. With remember_seen, the memory is
   * what the participant had seen by then: rebuilt from the earlier steps on a jump.
   */
  show(layout, steps, index, durationMs, { stepped = false } = {}) {
    if (!this.on) return;
    const scene = (i) => maskToFov(fromWorld(layout, steps[i].state, steps[i].fov ?? []));
    if (this.rememberSeen && !stepped) {
      this.view.forget();
      for (let i = 0; i < index; i++) this.view.remember(scene(i));
    }
    this.view.show(scene(index), durationMs);
  }

  destroy() {
    this.view?.destroy();
    if (this.view) {
      delete window.__fpvScene;
      delete window.__fpvView;
    }
  }
}
