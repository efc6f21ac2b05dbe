// The questionnaire after a trial: the study's items (scales as radio groups, text as text
// areas), validated here for a quick hint and by the server for real (its problems are shown
// next to each item).

import { ApiError } from "../net/api.js";
import { focusFirst, h, mount } from "../ui/dom.js";

function scaleItem(item) {
  const points = [];
  for (let v = item.min; v <= item.max; v += item.step) points.push(v);
  const name = `q_${item.id}`;
  const options = points.map((v, i) => {
    const id = `${name}_${v}`;
    const anchor = item.anchors && (i === 0 ? item.anchors[0] : i === points.length - 1 ? item.anchors[1] : null);
    return h(
      "label",
      { class: "point", for: id },
      h("input", { type: "radio", name, id, value: String(v), testid: `q-${item.id}-${v}` }),
      h("span", { class: "value" }, String(v)),
      anchor ? h("span", { class: "anchor" }, anchor) : null,
    );
  });
  return h(
    "fieldset",
    { class: `item scale${points.length > 9 ? " wide" : ""}`, dataset: { item: item.id } },
    h("legend", {}, item.prompt, item.required ? null : h("span", { class: "muted" }, " (optional)")),
    h("div", { class: "points" }, options),
    h("p", { class: "problem", role: "alert" }),
  );
}

function textItem(item) {
  const id = `q_${item.id}`;
  return h(
    "div",
    { class: "item text", dataset: { item: item.id } },
    h("label", { for: id }, item.prompt, item.required ? null : h("span", { class: "muted" }, " (optional)")),
    h("textarea", { id, name: id, rows: "3", maxlength: String(item.max_length), testid: `q-${item.id}` }),
    h("p", { class: "problem", role: "alert" }),
  );
}

function readAnswers(form, items) {
  const answers = {};
  const missing = [];
  for (const item of items) {
    let value = null;
    if (item.kind === "text") {
      const text = form.querySelector(`#q_${item.id}`).value.trim();
      value = text === "" ? null : text;
    } else {
      const checked = form.querySelector(`input[name="q_${item.id}"]:checked`);
      value = checked ? Number(checked.value) : null;
    }
    if (value === null && item.required) missing.push(item.id);
    answers[item.id] = value;
  }
  return { answers, missing };
}

function showProblems(form, problems) {
  for (const el of form.querySelectorAll(".item")) {
    const problem = problems[el.dataset.item];
    el.classList.toggle("invalid", Boolean(problem));
    el.querySelector(".problem").textContent = problem ? (problem === "required" ? "Please answer this question." : problem) : "";
  }
  form.querySelector(".item.invalid input, .item.invalid textarea")?.focus();
}

// A 422 lists problems {loc: ["body", "answers", <item id>], msg}: item id -> msg, or null.
function itemProblems(detail) {
  if (!Array.isArray(detail)) return null;
  const out = {};
  for (const p of detail) if (p.loc?.[1] === "answers" && p.loc.length > 2) out[p.loc[2]] = p.msg;
  return Object.keys(out).length ? out : null;
}

/** Resolves once the answers are stored. */
export async function showQuestionnaire(ctx, progress, trialId) {
  const detail = await ctx.session.trial(trialId);
  const items = detail.questionnaire_items ?? [];
  return new Promise((resolve) => {
    const status = h("p", { class: "message", "aria-live": "polite" });
    const submit = h("button", { type: "submit", class: "primary", testid: "questionnaire-submit" }, "Submit answers");
    const form = h(
      "form",
      { class: "card questionnaire", novalidate: true, "aria-labelledby": "q-title" },
      h("h1", { id: "q-title" }, "About the round you just played"),
      h("p", { class: "muted" }, "There are no right or wrong answers."),
      items.map((item) => (item.kind === "text" ? textItem(item) : scaleItem(item))),
      h("div", { class: "actions" }, submit, status),
    );
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      const { answers, missing } = readAnswers(form, items);
      if (missing.length) {
        showProblems(form, Object.fromEntries(missing.map((id) => [id, "required"])));
        status.textContent = "Some questions still need an answer.";
        return;
      }
      showProblems(form, {});
      submit.disabled = true;
      status.textContent = "Saving…";
      try {
        await ctx.session.submitAnswers(trialId, answers);
        resolve();
      } catch (err) {
        submit.disabled = false;
        const problems = err instanceof ApiError ? itemProblems(err.body?.detail) : null;
        if (problems && typeof problems === "object") {
          showProblems(form, problems);
          status.textContent = "Please check the marked answers.";
        } else if (err instanceof ApiError && err.status === 409) {
          // Already answered (e.g. a second tab): move on.
          resolve();
        } else {
          status.textContent = `Could not save: ${err.message}. Please try again.`;
        }
      }
    });
    mount(ctx.app, form);
    focusFirst(form, "input, textarea");
  });
}
