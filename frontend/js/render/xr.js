// "Enter VR" for the first-person view: offered only where the browser says an immersive VR
// session is supported (navigator.xr.isSessionSupported("immersive-vr")), absent everywhere else.
// The headset only moves the camera inside the view's rig (render/first_person.js); the game's
// facing comes from the server's frames alone, so looking around never changes what the server
// masks. Keys and task buttons keep working while in VR (on the computer's keyboard).

import { h } from "../ui/dom.js";

const SESSION = "immersive-vr";
const OPTIONS = { optionalFeatures: ["local-floor"] };

/** Whether this browser offers immersive VR (false when there is no WebXR at all). */
export async function vrSupported(xr = navigator.xr) {
  if (!xr || typeof xr.isSessionSupported !== "function") return false;
  try {
    return Boolean(await xr.isSessionSupported(SESSION));
  } catch {
    return false; // e.g. blocked by a permissions policy
  }
}

/**
 * A hidden button placed in `parent`; shown once support is confirmed. Clicking it starts a
 * session on `view` (a FirstPersonView); clicking again (or the headset's own exit) ends it.
 */
export function vrButton(parent, view, { onError = () => {} } = {}) {
  const button = h("button", { class: "small vr-button", testid: "enter-vr", hidden: true, style: { position: "absolute", right: "0.5rem", bottom: "0.5rem" } }, "Enter VR");
  let session = null;
  button.addEventListener("click", async (e) => {
    if (e.detail > 0) button.blur();
    if (session) {
      await session.end();
      return;
    }
    try {
      session = await navigator.xr.requestSession(SESSION, OPTIONS);
      session.addEventListener("end", () => {
        session = null;
        button.textContent = "Enter VR";
      });
      await view.useXrSession(session);
      button.textContent = "Exit VR";
    } catch (err) {
      session = null;
      onError(`VR could not start: ${err?.message ?? err}`);
    }
  });
  parent.append(button);
  vrSupported().then((ok) => {
    button.hidden = !ok;
  });
  return button;
}
