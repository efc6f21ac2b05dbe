// The researcher's overlays beside the full kitchen, shared by the live view and the replay:
// the human's KB next to the truth, the robot's belief over the human's subtask, and the
// planner's latency. Differences are marked with a symbol and bold text, not colour alone.
// Every status shown comes from the server (the KB and the world's truth alike, written by
// perception/knowledge.py): nothing here derives a status from the state.

import { h, mount } from "../ui/dom.js";
import { objectLabel, subtaskLabel } from "../ui/labels.js";

/** "cook 10 · chop 2 · wash 2": the station timings the server sent with the trial. */
export function timingsText(timings) {
  if (!timings) return "–";
  return `cook ${timings.cook_time} · chop ${timings.chop_time} · wash ${timings.wash_time}`;
}

function varLabel(k) {
  if (k === "robot_holding") return "robot holds";
  const [kind, pos] = k.split("@");
  return `${kind} (${pos})`;
}

function statusLabel(k, v) {
  if (v === undefined || v === null) return "–";
  if (k === "robot_holding") return objectLabel(v === "nothing" ? null : v);
  return v.replace(":", " ");
}

export class Overlays {
  constructor() {
    this.kbBox = h("div", {});
    this.beliefBox = h("div", {});
    this.latencyBox = h("div", {});
    this.infoBox = h("div", {});
    this.element = h(
      "aside",
      { class: "side-panel", "aria-label": "What the human knows and what the robot believes" },
      this.infoBox,
      h("h2", {}, "Human's knowledge vs truth"),
      this.kbBox,
      h("h2", {}, "Robot's belief: the human's subtask"),
      this.beliefBox,
      h("h2", {}, "Planner"),
      this.latencyBox,
    );
  }

  /**
   * info: [[label, value], ...]; kb, truth: {key: status} as the server sent them; belief: {subtask: p};
   * actual: the human's subtask; latency: {now, p50, p95, misses, fallback, instanceRate}
   */
  update({ info = [], kb = null, truth = null, belief = null, actual = null, latency = null }) {
    mount(this.infoBox, h("dl", { class: "kv" }, info.map(([k, v]) => [h("dt", {}, k), h("dd", {}, v)])));
    this.renderKb(kb, truth);
    this.renderBelief(belief, actual);
    this.renderLatency(latency);
  }

  renderKb(kb, truth) {
    if (!kb || !truth) {
      mount(this.kbBox, h("p", { class: "muted" }, "No KB recorded for this tick."));
      return;
    }
    const keys = [...new Set([...Object.keys(kb), ...Object.keys(truth)])];
    const gap = keys.filter((k) => kb[k] !== truth[k]).length;
    mount(
      this.kbBox,
      h("p", { testid: "kb-gap" }, `KB gap: ${gap} of ${keys.length}`),
      h(
        "table",
        { class: "data kb-table", testid: "kb-table" },
        h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Variable"), h("th", { scope: "col" }, "Human knows"), h("th", { scope: "col" }, "Truth"))),
        h(
          "tbody",
          {},
          keys.map((k) => {
            const diff = kb[k] !== truth[k];
            return h(
              "tr",
              {},
              h("th", { scope: "row" }, varLabel(k)),
              h("td", { class: diff ? "diff" : "" }, statusLabel(k, kb[k])),
              h("td", {}, statusLabel(k, truth[k])),
            );
          }),
        ),
      ),
    );
  }

  renderBelief(belief, actual) {
    const entries = Object.entries(belief ?? {}).sort((a, b) => b[1] - a[1]);
    if (!entries.length) {
      mount(this.beliefBox, h("p", { class: "muted" }, "This planner keeps no belief over the human (or none at this tick)."));
      return;
    }
    const top = entries[0][0];
    mount(
      this.beliefBox,
      h(
        "div",
        { class: "bars", testid: "belief" },
        entries.map(([name, p]) =>
          h(
            "div",
            { class: `bar-row${name === top ? " top" : ""}`, dataset: { subtask: name } },
            h("span", {}, subtaskLabel(name), name === actual ? " ◀ actual" : ""),
            h("span", {}, h("span", { class: "bar", style: { width: `${Math.round(p * 100)}%`, display: "block" } })),
            h("span", { class: "val" }, p.toFixed(2)),
          ),
        ),
      ),
      actual && !belief[actual] ? h("p", { class: "legend-inline" }, `Actual: ${subtaskLabel(actual)} (belief below 0.05)`) : null,
    );
  }

  renderLatency(latency) {
    if (!latency) {
      mount(this.latencyBox, h("p", { class: "muted" }, "–"));
      return;
    }
    const ms = (v) => (v === null || v === undefined ? "–" : `${v.toFixed(1)} ms`);
    mount(
      this.latencyBox,
      h(
        "dl",
        { class: "kv", testid: "planner-latency" },
        h("dt", {}, "this decision"),
        h("dd", {}, latency.now === undefined ? "–" : latency.now === null ? `missed (fallback: ${latency.fallback ?? "–"})` : ms(latency.now)),
        h("dt", {}, "median so far"),
        h("dd", {}, ms(latency.p50)),
        h("dt", {}, "95th percentile"),
        h("dd", {}, ms(latency.p95)),
        h("dt", {}, "deadline misses"),
        h("dd", {}, String(latency.misses ?? 0)),
        // Every live trial on this server, over its last 1000 decisions: a loaded machine shows here.
        h("dt", {}, "fallbacks, whole server"),
        h("dd", { testid: "instance-fallback-rate" }, typeof latency.instanceRate === "number" ? `${(100 * latency.instanceRate).toFixed(1)} % of the last 1000 decisions` : "–"),
      ),
    );
  }
}

/** Running latency statistics over decisions (p50/p95 over everything seen so far). */
export class LatencyStats {
  constructor() {
    this.values = [];
    this.misses = 0;
  }

  add(ms, missed) {
    if (missed) this.misses += 1;
    else if (typeof ms === "number") this.values.push(ms);
  }

  quantile(q) {
    if (!this.values.length) return null;
    const sorted = [...this.values].sort((a, b) => a - b);
    const pos = (sorted.length - 1) * q;
    const lo = Math.floor(pos);
    const hi = Math.ceil(pos);
    return sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo);
  }

  summary(now, fallback) {
    return { now, fallback, p50: this.quantile(0.5), p95: this.quantile(0.95), misses: this.misses };
  }
}
