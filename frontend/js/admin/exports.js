// Exports and analysis of a study. The downloads need the admin token in the Authorization
// header, so they are fetched and saved as blobs rather than followed as links. While the export
// routes are not on the server (404), the panel says so instead of offering broken buttons.

import { ApiError } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
import { adminApi } from "./auth.js";

const FILES = [
  ["trials.csv", "Trials (one row per participant × trial)"],
  ["events.csv", "Events (one row per tick)"],
  ["questionnaires.csv", "Questionnaire answers"],
  ["participants.csv", "Participants"],
  ["codebook.md", "Codebook (every column)"],
];

function num(value, digits = 3) {
  if (value === null || value === undefined) return "–";
  if (typeof value !== "number") return String(value);
  return Math.abs(value) >= 1000 ? value.toFixed(0) : value.toFixed(digits);
}

function pText(p) {
  if (p === null || p === undefined) return "–";
  return p < 0.001 ? "< .001" : p.toFixed(3);
}

export function exportsPanel(slug) {
  const base = `/api/admin/studies/${encodeURIComponent(slug)}/export`;
  const status = h("p", { class: "message", role: "status" });
  const buttons = FILES.map(([name, label]) =>
    h(
      "button",
      {
        class: "secondary",
        testid: `export-${name.replace(".", "-")}`,
        title: label,
        onclick: async (e) => {
          const button = e.currentTarget;
          button.disabled = true;
          status.textContent = `Downloading ${name}…`;
          try {
            await adminApi.download(`${base}/${name}`, `${slug}-${name}`);
            status.textContent = "";
          } catch (err) {
            status.textContent = err instanceof ApiError && err.status === 404 ? `${name}: not available yet on this server.` : `${name}: ${err.message}`;
          } finally {
            button.disabled = false;
          }
        },
      },
      `⬇ ${name}`,
    ),
  );
  const box = h("div", { class: "exports" }, buttons);
  const section = h("section", { class: "card", testid: "exports" }, h("h2", {}, "Exports"), box, status);
  // Probe once: the codebook is small, and a 404 means the export routes are not there yet.
  adminApi.get(`${base}/codebook.md`).catch((err) => {
    if (err instanceof ApiError && err.status === 404) {
      for (const b of buttons) b.disabled = true;
      status.textContent = "Exports are not available yet on this server.";
      status.dataset.testid = "exports-unavailable";
    }
  });
  return section;
}

function effectsTable(result) {
  return h(
    "table",
    { class: "data" },
    h("thead", {}, h("tr", {}, ["Effect", "df1", "df2", "F", "p", "ε (GG)", "p (GG)", "η²p"].map((c) => h("th", { scope: "col" }, c)))),
    h(
      "tbody",
      {},
      Object.entries(result.effects ?? {}).map(([name, e]) =>
        h(
          "tr",
          {},
          h("th", { scope: "row" }, name.replace(":", " × ")),
          h("td", { class: "num" }, num(e.df1, 0)),
          h("td", { class: "num" }, num(e.df2, 0)),
          h("td", { class: "num" }, num(e.F, 2)),
          h("td", { class: "num" }, pText(e.p)),
          h("td", { class: "num" }, num(e.eps_gg, 3)),
          h("td", { class: "num" }, pText(e.p_gg)),
          h("td", { class: "num" }, num(e.np2, 3)),
        ),
      ),
    ),
  );
}

function simpleEffects(result) {
  const rows = result.simple_effects ?? [];
  if (!rows.length) return null;
  return h(
    "table",
    { class: "data" },
    h("caption", {}, "Simple main effects (paired t-tests)"),
    h("thead", {}, h("tr", {}, ["Within", "Comparison", "n", "Mean diff.", "t", "df", "p (Holm)", "dz"].map((c) => h("th", { scope: "col" }, c)))),
    h(
      "tbody",
      {},
      rows.map((s) =>
        h(
          "tr",
          {},
          h("td", {}, `${s.by} = ${s.by_level}`),
          h("td", {}, `${s.factor}: ${s.levels.join(" − ")}`),
          h("td", { class: "num" }, String(s.n)),
          h("td", { class: "num" }, num(s.mean_diff)),
          h("td", { class: "num" }, num(s.t, 2)),
          h("td", { class: "num" }, String(s.df)),
          h("td", { class: "num" }, pText(s.p_holm ?? s.p)),
          h("td", { class: "num" }, num(s.cohen_dz, 2)),
        ),
      ),
    ),
  );
}

function descriptives(result) {
  const rows = result.descriptives ?? [];
  if (!rows.length) return null;
  return h(
    "table",
    { class: "data" },
    h("caption", {}, "Cell means"),
    h("thead", {}, h("tr", {}, ["Cell", "n", "Mean", "SD"].map((c) => h("th", { scope: "col" }, c)))),
    h("tbody", {}, rows.map((c) => h("tr", {}, h("td", {}, Object.entries(c.levels).map(([k, v]) => `${k}=${v}`).join(", ")), h("td", { class: "num" }, String(c.n)), h("td", { class: "num" }, num(c.mean)), h("td", { class: "num" }, num(c.sd))))),
  );
}

/** The per-DV results inside whatever envelope the route uses ({dv: result} or {results: …}). */
function dvResults(body) {
  const inner = body?.results ?? body?.analysis ?? body;
  if (!inner || typeof inner !== "object") return [];
  return Object.entries(inner).filter(([, v]) => v && typeof v === "object" && v.effects);
}

/** An image behind the admin token: fetched as a blob, shown through an object URL. */
function authedImage(path, alt) {
  const img = h("img", { alt, class: "plot" });
  adminApi
    .blob(path)
    .then((blob) => {
      img.src = URL.createObjectURL(blob);
    })
    .catch(() => img.remove());
  return img;
}

/** One analysis (the study's or a pilot's): per DV the ANOVA, simple effects, cell means. */
function dvBlocks(dvs, plotBase) {
  return dvs.map(([dv, r]) =>
    h(
      "div",
      { dataset: { dv } },
      h("h3", {}, `${dv.replaceAll("_", " ")} (n = ${r.n_subjects})`),
      effectsTable(r),
      simpleEffects(r),
      descriptives(r),
      plotBase ? authedImage(`${plotBase}/${encodeURIComponent(dv)}.png`, `Interaction plot of ${dv}`) : null,
      (r.notes ?? []).length ? h("ul", { class: "muted" }, r.notes.map((n) => h("li", {}, n))) : null,
    ),
  );
}

function openReport(button, path) {
  return async () => {
    try {
      const blob = await adminApi.blob(path);
      window.open(URL.createObjectURL(blob), "_blank", "noopener");
    } catch (err) {
      button.after(h("span", { class: "message" }, ` ${err.message}`));
    }
  };
}

const PILOT_POLL_MS = 2000;

/** Run a simulated pilot of the study (model participants on a server of their own) and show
 * its analysis; the real data's analysis stays beside it. */
function pilotPanel(slug) {
  const n = h("input", { type: "number", min: 2, max: 200, value: 12, testid: "pilot-n", "aria-label": "participants" });
  const seed = h("input", { type: "number", min: 0, value: 0, testid: "pilot-seed", "aria-label": "seed" });
  // Who the model participants are (bots/frame_human.py): a model and its traits, TRAIT=MEAN:SD.
  const human = h(
    "select",
    { testid: "pilot-human", "aria-label": "simulated human" },
    ["greedy", "epsilon", "mismatch"].map((m) => h("option", { value: m }, m)),
  );
  const population = h("input", { type: "text", placeholder: "e.g. epsilon=0.1:0.05", testid: "pilot-population", "aria-label": "population" });
  const status = h("p", { class: "pilot-status", role: "status", testid: "pilot-status" });
  const body = h("div", { testid: "pilot-results" });
  const run = h("button", { testid: "pilot-run" }, "Run pilot");
  // The status line's look says how it went: info while running or done, an error in red.
  const say = (text, kind) => {
    status.textContent = text;
    status.dataset.kind = kind;
  };
  async function poll(id) {
    const pilot = await adminApi.get(`/api/admin/pilots/${encodeURIComponent(id)}`);
    if (pilot.status === "running") {
      run.disabled = true;
      say(`Running: ${pilot.participants_done}/${pilot.n} model participants done…`, "info");
      setTimeout(() => poll(id).catch((err) => say(err.message, "error")), PILOT_POLL_MS);
      return;
    }
    run.disabled = false;
    if (pilot.status === "failed") {
      say(`The pilot failed: ${pilot.error ?? "unknown error"}`, "error");
      return;
    }
    say(`Pilot of ${pilot.n} model participants (seed ${pilot.seed}): model of the human, not people.`, "done");
    const q = pilot.quality;
    const quality = q
      ? h(
          "p",
          { class: q.estimate ? "muted" : "message", testid: "pilot-quality" },
          `Deadline misses ${(100 * (q.deadline_miss_rate ?? NaN)).toFixed(2)} %, trials completed ` +
            `${(100 * (q.completion_rate ?? NaN)).toFixed(1)} % (${q.clock} clock). ` +
            (q.estimate ? "An estimate under the model participants." : `Not an estimate: ${q.problems.join("; ")}.`) +
            ` Participants: ${JSON.stringify(pilot.human ?? {})}.`,
        )
      : null;
    const report = h("button", { class: "secondary", testid: "pilot-report" }, "Open the pilot's report");
    report.onclick = openReport(report, `/api/admin/pilots/${encodeURIComponent(id)}/report.html`);
    mount(body, quality, h("p", {}, report), dvBlocks(dvResults(pilot), null));
  }
  const list = `/api/admin/studies/${encodeURIComponent(slug)}/pilots`;
  /** This server's latest pilot of the study (a reload finds the running one and its progress). */
  async function resume() {
    const [latest] = await adminApi.get(list);
    if (latest) await poll(latest.pilot_id);
  }
  run.onclick = async () => {
    run.disabled = true;
    say("Starting the pilot…", "info");
    try {
      const traits = population.value.split(/[\s,]+/).filter(Boolean);
      const pilot = await adminApi.post(list, { n: Number(n.value), seed: Number(seed.value), human: human.value, population: traits });
      await poll(pilot.pilot_id);
    } catch (err) {
      run.disabled = false;
      // 422 before anything started: the reason the pilot cannot run (checked by the server).
      say(err instanceof ApiError && (err.status === 409 || err.status === 422) && typeof err.body?.detail === "string" ? `Cannot run a pilot: ${err.body.detail}` : err.message, "error");
      if (err instanceof ApiError && err.status === 409) resume().catch(() => {});
    }
  };
  resume().catch((err) => say(err.message, "error"));
  return h(
    "div",
    { class: "pilot", testid: "pilot" },
    h("h3", {}, "Simulated pilot"),
    h(
      "div",
      { class: "actions" },
      h("label", {}, "n ", n),
      h("label", {}, "seed ", seed),
      h("label", {}, "human ", human),
      h("label", {}, "traits ", population),
      run,
    ),
    status,
    body,
  );
}

export function analysisPanel(slug) {
  const base = `/api/admin/studies/${encodeURIComponent(slug)}/analysis`;
  const body = h("div", {}, h("p", { class: "muted" }, "Loading the analysis…"));
  const report = h("button", { class: "secondary", testid: "analysis-report" }, "Open the full report");
  report.onclick = openReport(report, `${base}/report.html`);
  const real = h("div", { class: "real", testid: "analysis-real" }, h("h3", {}, "Real data"), body);
  const section = h(
    "section",
    { class: "card analysis", testid: "analysis" },
    h("h2", {}, "Analysis: repeated-measures ANOVA, planner × layout"),
    h("div", { class: "side-by-side" }, real, pilotPanel(slug)),
  );
  adminApi
    .get(base)
    .then((result) => {
      const dvs = dvResults(result);
      if (!dvs.length) {
        mount(body, h("p", {}, "No analysis results yet."), result?.message ? h("p", { class: "muted" }, result.message) : null);
        return;
      }
      mount(
        body,
        h("p", {}, `Trials used: ${result.trials_used ?? "–"}. `, report),
        (result.notes ?? []).length ? h("ul", { class: "muted" }, result.notes.map((n) => h("li", {}, n))) : null,
        dvBlocks(dvs, base),
      );
    })
    .catch((err) => {
      if (err instanceof ApiError && err.status === 404 && err.message === "Not Found") {
        mount(body, h("p", { testid: "analysis-unavailable" }, "The analysis is not available yet on this server."));
      } else {
        mount(body, h("p", { testid: "analysis-pending" }, `No analysis yet: ${err.message}`));
      }
    });
  return section;
}
