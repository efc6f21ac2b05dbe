// On-screen controls for the six direct moves (the keyboard's arrows, Space and E), shown on
// touch screens. A tap is one input, like one key press; the game's one-input-per-tick rule
// applies to both alike (Game.sendInput).

import { h } from "../ui/dom.js";

/** A touch screen is present (phones, tablets, touch laptops). */
export function hasTouch() {
  return matchMedia("(any-pointer: coarse)").matches || navigator.maxTouchPoints > 0;
}

// [action, label, spoken name, grid area]
const PADS = [
  ["up", "↑", "Step up", "up"],
  ["left", "←", "Step left", "left"],
  ["stay", "Wait", "Wait one step", "stay"],
  ["right", "→", "Step right", "right"],
  ["down", "↓", "Step down", "down"],
  ["interact", "Use", "Use what is in front of you", "use"],
];

/** The control pad; `onAction(action, event)` gets "up" | "down" | "left" | "right" | "stay" | "interact". */
export function touchControls(onAction) {
  return h(
    "div",
    { class: "touch-controls", role: "group", "aria-label": "Move directly" },
    PADS.map(([action, label, name, area]) =>
      h(
        "button",
        {
          type: "button",
          class: `pad pad-${area}`,
          testid: `touch-${action}`,
          "aria-label": name,
          // click, not pointerdown: it also comes from a keyboard or a mouse, and only once per tap.
          onclick: (event) => onAction(action, event),
        },
        label,
      ),
    ),
  );
}
