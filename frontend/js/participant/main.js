// The participant's path through a study, driven by the server's `next` step, so a reload always
// lands on the right page: entry -> consent -> instructions -> practice -> trials, each followed
// by its questionnaire -> completion code.

import { ApiError } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
import { showConsent, showDeclined } from "./consent.js";
import { showDone } from "./done.js";
import { enterStudy } from "./entry.js";
import { playTrial } from "./game.js";
import { showInstructions, showTrialIntro } from "./instructions.js";
import { showQuestionnaire } from "./questionnaire.js";

const FINISHED = new Set(["done", "abandoned"]);
const app = document.getElementById("app");
const titleEl = document.getElementById("study-title");
const progressEl = document.getElementById("progress-text");

function setHeader(progress) {
  if (progress?.study?.title) {
    titleEl.textContent = progress.study.title;
    document.title = progress.study.title;
  }
  if (!progress || !progress.trials) {  // before entry: no rounds to count yet
    progressEl.textContent = "";
    return;
  }
  // Measured rounds only, as the round cards count them ("Round 1 of 2"); practice says so itself.
  const measured = progress.trials.filter((t) => !t.practice);
  const done = measured.filter((t) => FINISHED.has(t.status)).length;
  const practising = progress.next.step === "trial" && progress.trials.some((t) => t.practice && t.trial_id === progress.next.trial_id);
  const text = practising ? `Practice · ${measured.length} ${measured.length === 1 ? "round" : "rounds"} to come` : `${done} of ${measured.length} rounds done`;
  progressEl.textContent = progress.next.step === "complete" ? "Finished" : text;
}

/** Progress, waiting briefly if the server has not yet recorded the end of `finishedTrial`. */
async function progressAfter(session, finishedTrial) {
  for (let i = 0; i < 40; i++) {
    const progress = await session.progress();
    if (!finishedTrial || progress.next.step !== "trial" || progress.next.trial_id !== finishedTrial) return progress;
    await new Promise((r) => setTimeout(r, 250));
  }
  return session.progress();
}

function showError(err) {
  const message = err instanceof ApiError ? err.message : String(err?.message ?? err);
  mount(
    app,
    h(
      "section",
      { class: "card", role: "alert" },
      h("h1", {}, "Something went wrong"),
      h("p", {}, message),
      h("p", {}, "Your progress is saved. Reloading the page continues where you left off."),
      h("button", { class: "primary", onclick: () => location.reload() }, "Reload"),
    ),
  );
}

async function run() {
  const ctx = { app, setHeader, session: null };
  ctx.session = await enterStudy(ctx);
  if (!ctx.session) return;
  let finished = null;
  for (;;) {
    const progress = await progressAfter(ctx.session, finished);
    finished = null;
    setHeader(progress);
    const step = progress.next.step;
    if (step === "consent") {
      if (await showConsent(ctx, progress)) {
        await ctx.session.consent();
      } else {
        const again = await showDeclined(ctx, progress);
        if (!again) return;
      }
    } else if (step === "trial") {
      const trial = progress.trials.find((t) => t.trial_id === progress.next.trial_id);
      if (trial.status === "pending") {
        const first = progress.trials.every((t) => t.status === "pending");
        if (first) await showInstructions(ctx, progress, trial);
        else await showTrialIntro(ctx, progress, trial);
      }
      await playTrial(ctx, progress, trial);
      finished = trial.trial_id;
    } else if (step === "questionnaire") {
      await showQuestionnaire(ctx, progress, progress.next.trial_id);
    } else {
      showDone(ctx, progress);
      return;
    }
  }
}

run().catch((err) => {
  console.error(err);
  showError(err);
});
