// Consent: the study's own text; declining ends politely (and can be undone).

import { focusFirst, h, mount, paragraphs } from "../ui/dom.js";

/** Resolves true on "I agree", false on "I do not agree". */
export function showConsent(ctx, progress) {
  return new Promise((resolve) => {
    const section = h(
      "section",
      { class: "card consent", "aria-labelledby": "consent-title" },
      h("h1", { id: "consent-title" }, "Consent to take part"),
      h("div", { class: "study-text" }, paragraphs(progress.study.consent)),
      h(
        "div",
        { class: "actions" },
        h("button", { class: "primary", testid: "consent-accept", onclick: () => resolve(true) }, "I agree, continue"),
        h("button", { class: "secondary", testid: "consent-decline", onclick: () => resolve(false) }, "I do not agree"),
      ),
    );
    mount(ctx.app, section);
    focusFirst(section, "button");
  });
}

/** The polite ending; resolves true if the participant changes their mind. */
export function showDeclined(ctx) {
  return new Promise((resolve) => {
    const section = h(
      "section",
      { class: "card", testid: "consent-declined" },
      h("h1", {}, "Thank you"),
      h("p", {}, "You chose not to take part. Nothing from this session will be used, and you can close this tab now."),
      h("p", {}, "If you came from a recruitment platform, please return the study there so your place goes to someone else."),
      h("button", { class: "secondary", onclick: () => resolve(true) }, "I changed my mind: show the consent again"),
    );
    mount(ctx.app, section);
    focusFirst(section, "button");
  });
}
