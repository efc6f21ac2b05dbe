// Which renderer draws a trial: the top-down map, or the first-person view for trials whose
// `view` (from the server's trial data) is "first_person". Both get the same masked frames.
// three.js is loaded only for first-person trials, so top-down participants never fetch it.

import { KitchenView } from "../render/kitchen.js";

/** A function (canvas, container, {onMessage}) -> view, for this trial's `detail`. */
export async function viewFactory(detail) {
  if (detail.view !== "first_person") return (canvas, container) => new KitchenView(canvas, { container });
  const [{ FirstPersonView }, { vrButton }] = await Promise.all([import("../render/first_person.js"), import("../render/xr.js")]);
  return (canvas, container, { onMessage = () => {} } = {}) => {
    const view = new FirstPersonView(canvas, { container, fovDegrees: detail.fov_degrees, rememberSeen: Boolean(detail.remember_seen) });
    vrButton(container, view, { onError: onMessage });
    // Debug hook for the browser tests and for researchers checking a study: what is drawn.
    const hook = () => ({ drawn: view.drawn(), eyes: view.eyes(), frames: view.frames });
    window.__fpvScene = hook;
    const destroy = view.destroy.bind(view);
    view.destroy = () => {
      if (window.__fpvScene === hook) delete window.__fpvScene; // a later top-down trial has none
      destroy();
    };
    return view;
  };
}
