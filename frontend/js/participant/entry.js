// Entry from the recruitment link: read the study and the recruitment ids, enter (or resume).

import { ApiError, api } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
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
  return session;
}
