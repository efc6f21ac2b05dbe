// Entry from the recruitment link: read the study and the recruitment ids, check the browser
// (a pass enrols), or enter (or resume) directly when the study asks for no check.

import { ApiError, api } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
import { postCheck, runCheck } from "./check.js";
import { Session, externalIds, studySlug } from "./session.js";

/** The participant's Session, or null after showing why the study cannot be entered. */
export async function enterStudy(ctx) {
  const slug = studySlug();
  if (!slug) {
    mount(ctx.app, h("section", { class: "card", role: "alert" }, h("h1", {}, "No study in this link"), h("p", {}, "Please use the link from the recruitment page.")));
    return null;
  }
  mount(ctx.app, h("section", { class: "card" }, h("p", { class: "muted" }, "Preparing your session…")));
  try {
    const study = await api.get(`/api/studies/${encodeURIComponent(slug)}`);
    ctx.study = study;
    ctx.setHeader({ study, trials_total: study.trials_total, trials_done: 0, next: { step: "consent" } });
  } catch (err) {
    if (err instanceof ApiError && err.status === 404) {
      mount(ctx.app, h("section", { class: "card", role: "alert" }, h("h1", {}, "Study not found"), h("p", {}, "This study does not exist or has been closed. Please check the link.")));
      return null;
    }
    throw err;
  }
  const session = new Session(slug, externalIds());
  // The browser check comes before consent, once: a reload with a saved token has passed it.
  if (ctx.study.requirements?.check && !session.token) {
    session.adopt(await runCheck(ctx, ctx.study.requirements, postCheck(slug, session.ids)));
  }
  return session;
}
