// Studies: the list with a config loader, and one study's participants, counterbalance fill,
// exports and analysis. The study page refreshes itself every few seconds.

import { ApiError } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
import { adminApi } from "./auth.js";
import { analysisPanel, exportsPanel } from "./exports.js";

const REFRESH_MS = 4000;
const LIVE_STATUSES = new Set(["running", "paused", "interrupted"]);

function when(iso) {
  if (!iso) return "–";
  const d = new Date(iso);
  return d.toLocaleString(undefined, { dateStyle: "short", timeStyle: "short" });
}

function statusBadge(status) {
  return h("span", { class: `status ${status}` }, status.replaceAll("_", " "));
}

export async function showStudies(app) {
  const studies = await adminApi.get("/api/admin/studies");
  const rows = studies.map((s) =>
    h(
      "tr",
      { dataset: { study: s.slug } },
      h("td", {}, h("a", { href: `#/study/${encodeURIComponent(s.slug)}`, testid: `study-${s.slug}` }, s.slug)),
      h("td", {}, s.title),
      h("td", { class: "num" }, String(s.version)),
      h("td", { class: "num" }, String(s.participants)),
      h("td", { class: "num", testid: `screened-out-${s.slug}` }, String(s.screened_out)),
      h("td", {}, s.origin),
      h("td", {}, s.warnings.length ? h("ul", {}, s.warnings.map((w) => h("li", {}, w))) : "–"),
    ),
  );
  mount(
    app,
    h(
      "div",
      { class: "admin-grid" },
      h(
        "section",
        { class: "card" },
        h("h1", {}, "Studies"),
        studies.length
          ? h("table", { class: "data" }, h("thead", {}, h("tr", {}, ["Study", "Title", "Version", "Participants", "Screened out", "Loaded from", "Warnings"].map((c) => h("th", { scope: "col" }, c)))), h("tbody", {}, rows))
          : h("p", {}, "No studies yet: load a config below, or put a TOML file in studies/ and restart the server."),
      ),
      configLoader(() => showStudies(app)),
    ),
  );
  return null;
}

/** Load (or replace) a study config: TOML pasted or read from a file, PUT by its slug. */
function configLoader(onLoaded) {
  const text = h("textarea", { class: "config", id: "config-text", spellcheck: "false", testid: "config-text", "aria-label": "Study config (TOML)" });
  const file = h("input", { type: "file", accept: ".toml,text/plain", id: "config-file" });
  const status = h("div", { class: "message", role: "status" });
  file.addEventListener("change", async () => {
    if (file.files?.[0]) text.value = await file.files[0].text();
  });
  const submit = h("button", { type: "submit", class: "primary", testid: "config-load" }, "Load config");
  const form = h(
    "form",
    { class: "card" },
    h("h2", {}, "Load a study config"),
    h("p", { class: "muted" }, "The same TOML as in studies/. A changed config becomes a new version for new participants; those already enrolled keep theirs."),
    h("p", {}, h("label", { for: "config-file" }, "From a file: "), file),
    text,
    h("div", { class: "actions" }, submit),
    status,
  );
  form.addEventListener("submit", async (e) => {
    e.preventDefault();
    const slug = /^\s*slug\s*=\s*["']([^"']+)["']/m.exec(text.value)?.[1];
    if (!slug) {
      status.textContent = "The config needs a slug = \"...\" line.";
      return;
    }
    submit.disabled = true;
    status.textContent = "Loading…";
    try {
      const result = await adminApi.put(`/api/admin/studies/${encodeURIComponent(slug)}`, { toml: text.value });
      const what = result.created ? "created" : result.changed ? `updated to version ${result.version}` : "unchanged (same config)";
      status.replaceChildren(h("span", {}, `Study ${slug} ${what}.`), result.warnings.length ? h("ul", {}, result.warnings.map((w) => h("li", {}, w))) : null);
      status.classList.remove("message");
      setTimeout(onLoaded, 1200);
    } catch (err) {
      // A 422 lists every problem of the config ({loc, msg, type} each); other errors are a sentence.
      const problems = err instanceof ApiError && err.status === 422 && Array.isArray(err.body?.detail) ? err.body.detail.map((p) => p.msg) : null;
      status.replaceChildren(h("p", {}, problems ? "Invalid study config:" : err.message), problems ? h("ul", {}, problems.map((p) => h("li", {}, p))) : null);
    } finally {
      submit.disabled = false;
    }
  });
  return form;
}

function trialChip(trial) {
  const label = `${trial.position}${trial.practice ? " practice" : ""} · ${trial.planner} · ${trial.layout}`;
  const buttons = [];
  if (LIVE_STATUSES.has(trial.status)) {
    buttons.push(h("a", { class: "button small", href: `#/live/${encodeURIComponent(trial.trial_id)}`, testid: "trial-live" }, "Live"));
  }
  if (trial.status !== "pending") {
    buttons.push(h("a", { class: "button small", href: `#/replay/${encodeURIComponent(trial.trial_id)}`, testid: "trial-replay", dataset: { trial: trial.trial_id } }, "Replay"));
  }
  return h("span", { class: "trial-chip", dataset: { trial: trial.trial_id, status: trial.status } }, label, statusBadge(trial.status), buttons);
}

/** How many the browser check before consent turned away (they hold no order). */
function screenedOutNote(participants) {
  const out = participants.filter((p) => p.status === "screened_out").length;
  const text = out === 1 ? "1 participant screened out" : `${out} participants screened out`;
  return h("p", { class: "muted", testid: "screened-out-count", dataset: { count: out } }, `${text} by the browser check before consent (holding no order).`);
}

/** The browser check's figures: passed/failed, the median round trip, the reason of a failure. */
function checkCell(p) {
  if (!p.check_result) return h("span", { class: "muted" }, "–");
  const rtt = p.check_rtt_ms === null || p.check_rtt_ms === undefined ? "" : ` · ${Math.round(p.check_rtt_ms)} ms`;
  return [h("div", {}, `${p.check_result}${rtt}`), p.check_reason ? h("div", { class: "muted" }, p.check_reason) : null];
}

/** Exclude with a reason: the data stays (flagged in the export), the slot frees, analyses leave it out. */
function excludeControl(p, onChanged) {
  if (p.excluded || p.status === "screened_out") return null;
  const reason = h("input", { type: "text", maxlength: 200, placeholder: "reason", testid: "exclude-reason", "aria-label": `reason to exclude ${p.participant_id}` });
  const confirm = h("button", { class: "small", testid: "exclude-confirm" }, "Exclude");
  const error = h("span", { class: "message" });
  const form = h("span", { class: "exclude-form", hidden: true }, reason, confirm, error);
  const open = h("button", { class: "small secondary", testid: "exclude-open" }, "Exclude…");
  open.addEventListener("click", () => {
    form.hidden = false;
    open.hidden = true;
    reason.focus();
  });
  confirm.addEventListener("click", async () => {
    if (!reason.value.trim()) {
      error.textContent = " a reason is needed";
      return;
    }
    confirm.disabled = true;
    try {
      await adminApi.post(`/api/admin/participants/${encodeURIComponent(p.participant_id)}/exclude`, { reason: reason.value.trim() });
      onChanged();
    } catch (err) {
      confirm.disabled = false;
      error.textContent = ` ${err.message}`;
    }
  });
  return h("div", { class: "exclude" }, open, form);
}

function participantsTable(participants, onChanged, paused) {
  if (!participants.length) return h("p", {}, "No participants yet.");
  const columns = ["Participant", "Recruitment ids", "Status", "Order", "Progress", "Last seen", "Browser check", "Completed", "Trials", ""];
  return h(
    "table",
    { class: "data", testid: "participants-table" },
    h("thead", {}, h("tr", {}, columns.map((c) => h("th", { scope: "col" }, c)))),
    h(
      "tbody",
      {},
      participants.map((p) =>
        h(
          "tr",
          { dataset: { participant: p.participant_id, status: p.status }, testid: `participant-${p.participant_id}` },
          h("td", {}, h("code", {}, p.participant_id)),
          h("td", {}, Object.entries(p.external_ids).map(([k, v]) => h("div", {}, `${k}: ${v}`))),
          h(
            "td",
            {},
            statusBadge(p.status),
            p.excluded ? h("div", { class: "muted", testid: "exclusion-reason" }, p.exclusion_reason ?? "") : null,
          ),
          h("td", {}, p.order_index === null ? h("span", { class: "muted" }, "none") : [h("div", {}, `#${p.order_index}`), h("div", { class: "muted" }, p.order.join(" → "))]),
          h("td", { class: "num" }, `${p.trials_done}/${p.trials_total}`),
          h("td", { testid: "last-seen" }, when(p.last_active_at)),
          h("td", { testid: "check" }, checkCell(p)),
          h("td", {}, when(p.completed_at)),
          h("td", {}, h("div", { class: "trial-list" }, p.trials.map(trialChip))),
          h("td", { onfocusin: () => paused(true), onfocusout: () => paused(false) }, excludeControl(p, onChanged)),
        ),
      ),
    ),
  );
}

function fillTable(fill) {
  const most = Math.max(1, ...fill.orders.map((o) => o.counted));
  return h(
    "div",
    {},
    h("p", {}, `Scheme: ${fill.scheme.replaceAll("_", " ")} · version ${fill.version} · spread (max − min counted): ${fill.spread}`),
    h(
      "table",
      { class: "data", testid: "counterbalance" },
      h("thead", {}, h("tr", {}, ["Order", "Conditions", "Completed", "In progress", "Abandoned", "Excluded", "Fill"].map((c) => h("th", { scope: "col" }, c)))),
      h(
        "tbody",
        {},
        fill.orders.map((o) =>
          h(
            "tr",
            {},
            h("td", { class: "num" }, `#${o.order_index}`),
            h("td", {}, o.order.join(" → ")),
            h("td", { class: "num" }, String(o.completed)),
            h("td", { class: "num" }, String(o.in_progress)),
            h("td", { class: "num" }, String(o.abandoned)),
            h("td", { class: "num" }, String(o.excluded)),
            h(
              "td",
              { "aria-label": `${o.completed} completed, ${o.in_progress} in progress` },
              h("span", { class: "fill-bar", style: { width: `${(o.completed / most) * 8}rem` }, title: "completed" }),
              h("span", { class: "fill-bar in-progress", style: { width: `${(o.in_progress / most) * 8}rem` }, title: "in progress" }),
            ),
          ),
        ),
      ),
    ),
    h("p", { class: "legend-inline" }, "Solid: completed · striped: in progress. Assignment balances completed + in progress."),
  );
}

export async function showStudy(app, slug) {
  const base = `/api/admin/studies/${encodeURIComponent(slug)}`;
  const detail = await adminApi.get(base);
  const participantsBox = h("div", {});
  const fillBox = h("div", {});
  const updated = h("span", { class: "muted", "aria-live": "off" });
  const auto = h("input", { type: "checkbox", id: "auto-refresh", checked: true });
  // While the researcher types an exclusion reason, the automatic refresh holds the table still.
  let editing = false;
  const paused = (on) => {
    editing = on;
  };
  async function refresh() {
    const [participants, fill] = await Promise.all([adminApi.get(`${base}/participants`), adminApi.get(`${base}/counterbalance`)]);
    mount(participantsBox, screenedOutNote(participants), participantsTable(participants, () => refresh(), paused));
    mount(fillBox, fillTable(fill));
    updated.textContent = `updated ${new Date().toLocaleTimeString()}`;
  }
  await refresh();
  const configText = h("textarea", { class: "config", readonly: true, "aria-label": "current config" });
  configText.value = detail.source_text ?? JSON.stringify(detail.config, null, 2);
  mount(
    app,
    h(
      "div",
      { class: "admin-grid" },
      h(
        "section",
        { class: "card" },
        h("h1", {}, `${detail.title} `, h("span", { class: "muted" }, `(${detail.slug}, version ${detail.version})`)),
        // The recruitment link is a template, not a link: opening it would enrol the researcher.
        h("p", { testid: "participant-link" }, "Participant link (fill in the recruitment ids): ", h("code", {}, `${location.origin}/study/${detail.slug}?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}`)),
        h("div", { class: "actions" }, h("button", { class: "small", onclick: () => refresh() }, "Refresh"), h("label", { for: "auto-refresh" }, auto, " refresh automatically"), updated),
      ),
      h("section", { class: "card" }, h("h2", {}, "Participants"), participantsBox),
      h("section", { class: "card" }, h("h2", {}, "Counterbalancing"), fillBox),
      exportsPanel(slug),
      analysisPanel(slug),
      h("details", { class: "card" }, h("summary", {}, "Current config"), configText, h("p", { class: "muted" }, `Versions: ${detail.versions.map((v) => `v${v.version} (${v.participants} participants)`).join(", ")}`)),
    ),
  );
  const timer = setInterval(() => {
    if (auto.checked && !document.hidden && !editing) refresh().catch(() => {});
  }, REFRESH_MS);
  return { destroy: () => clearInterval(timer) };
}
