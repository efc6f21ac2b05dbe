// The last page: the completion code, and the way back to the recruitment platform if configured.

import { focusFirst, h, mount } from "../ui/dom.js";

const REDIRECT_SECONDS = 10;

export function showDone(ctx, progress) {
  const code = progress.completion_code ?? "";
  const copied = h("span", { class: "muted", "aria-live": "polite" });
  const copy = h("button", {
    class: "secondary",
    onclick: async () => {
      try {
        await navigator.clipboard.writeText(code);
        copied.textContent = "Copied.";
      } catch {
        copied.textContent = "Select the code and copy it by hand.";
      }
    },
  }, "Copy code");
  const parts = [
    h("h1", {}, "All done, thank you!"),
    h("p", {}, "Your completion code is:"),
    h("p", { class: "completion-code", testid: "completion-code" }, code),
    h("div", { class: "actions" }, copy, copied),
  ];
  if (progress.redirect_url) {
    const countdown = h("span", {}, String(REDIRECT_SECONDS));
    let left = REDIRECT_SECONDS;
    const timer = setInterval(() => {
      left -= 1;
      countdown.textContent = String(left);
      if (left <= 0) {
        clearInterval(timer);
        location.assign(progress.redirect_url);
      }
    }, 1000);
    const stay = h("button", {
      class: "secondary",
      onclick: () => {
        clearInterval(timer);
        note.textContent = "Automatic return cancelled.";
      },
    }, "Stay on this page");
    const note = h("p", { "aria-live": "polite" }, "Returning you to the recruitment platform in ", countdown, " s.");
    parts.push(
      note,
      h("div", { class: "actions" }, h("a", { class: "button primary", href: progress.redirect_url, testid: "completion-redirect" }, "Return to the recruitment platform now"), stay),
    );
  } else {
    parts.push(h("p", {}, "Please enter this code on the recruitment platform. You can close this tab afterwards."));
  }
  const section = h("section", { class: "card done" }, parts);
  mount(ctx.app, section);
  focusFirst(section, "a, button");
}
