// The researcher dashboard: hash routes so every view has a link and survives a reload.
//   #/studies            studies, load a config
//   #/study/<slug>       participants, counterbalance fill, exports, analysis
//   #/live/<trial_id>    a running trial, live
//   #/replay/<trial_id>  a finished trial from its stored events

import { ApiError } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
import { auth, setUnauthorizedHandler } from "./auth.js";
import { showLive } from "./live.js";
import { showLogin } from "./login.js";
import { showReplay } from "./replay.js";
import { showStudies, showStudy } from "./studies.js";

const app = document.getElementById("app");
const nav = document.getElementById("nav");
let current = null;
let shownHash = null; // the hash the current view was built for
let routing = Promise.resolve();

function parseHash() {
  const parts = location.hash.replace(/^#\/?/, "").split("/").map(decodeURIComponent);
  return { view: parts[0] || "studies", arg: parts[1] ?? null };
}

async function route(reason = "", force = true) {
  // A hashchange queued while an earlier route was still waiting (for the login, say) finds its
  // hash already shown: building the view again would reset it under the user's hands.
  if (!force && current && shownHash === location.hash) return;
  current?.destroy?.();
  current = null;
  shownHash = null;
  if (!auth.token) {
    nav.hidden = true;
    await showLogin(app, reason);
  }
  nav.hidden = false;
  const { view, arg } = parseHash();
  const hash = location.hash;
  try {
    if (view === "study" && arg) current = await showStudy(app, arg);
    else if (view === "live" && arg) current = await showLive(app, arg);
    else if (view === "replay" && arg) current = await showReplay(app, arg);
    else current = await showStudies(app);
    shownHash = hash;
  } catch (err) {
    if (err instanceof ApiError && err.status === 401) return; // the handler shows the login
    console.error(err);
    mount(app, h("section", { class: "card", role: "alert" }, h("h1", {}, "Could not load this page"), h("p", {}, err.message ?? String(err)), h("a", { class: "button", href: "#/studies" }, "Back to the studies")));
  }
}

function go(reason, force = true) {
  routing = routing.then(() => route(reason, force));
}

setUnauthorizedHandler(() => go("Your session ended or the token changed; log in again."));
document.getElementById("logout").addEventListener("click", () => {
  auth.clear();
  go("");
});
window.addEventListener("hashchange", () => go("", false));
go("");
