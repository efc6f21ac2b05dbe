// Instructions before the practice round (a picture of the kitchen, what is what, the recipe and
// the controls), and the short page before each later round.

import { drawObject, drawScene, key } from "../render/kitchen.js";
import { fromWorld } from "../render/scene.js";
import { focusFirst, h, mount, paragraphs } from "../ui/dom.js";
import { hasTouch } from "./touch.js";

// An illustration only (the practice kitchen, mid-game); the rounds themselves come from the server.
const PICTURE_LAYOUT = {
  grid: ["XXXXXBOWX", "X       X", "XS      D", "XS      P", "XX      M", "XXXXXXXXX"],
  cook_time: 10,
  chop_time: 2,
  wash_time: 2,
};
const PICTURE_STATE = {
  agents: [
    { pos: [3, 2], facing: [1, 0], holding: "onion" },
    { pos: [6, 3], facing: [1, 0], holding: "plate" },
  ],
  grills: [4],
  boards: [1],
  sinks: [null],
  counters: [[[2, 5], "meat"]],
};

/** Tiles of a 120° cone (for the picture; the game's FOV is computed by the server). */
function pictureFov(layout, agent, degrees = 120) {
  const out = [];
  const [ax, ay] = agent.pos;
  const [fx, fy] = agent.facing;
  const half = (degrees / 2) * (Math.PI / 180);
  layout.grid.forEach((row, y) => {
    for (let x = 0; x < row.length; x++) {
      const dx = x - ax;
      const dy = y - ay;
      if (dx === 0 && dy === 0) out.push([x, y]);
      else if (Math.acos((dx * fx + dy * fy) / Math.hypot(dx, dy)) <= half + 1e-9) out.push([x, y]);
    }
  });
  return out;
}

function picture(masked) {
  const scene = fromWorld(PICTURE_LAYOUT, PICTURE_STATE);
  if (masked) scene.visible = new Set(pictureFov(PICTURE_LAYOUT, PICTURE_STATE.agents[0]).map(([x, y]) => key(x, y)));
  const tile = 44;
  const canvas = h("canvas", { width: scene.width * tile, height: scene.height * tile, class: "picture" });
  drawScene(canvas.getContext("2d"), scene, tile);
  return canvas;
}

function swatch(draw, label) {
  const canvas = h("canvas", { width: 44, height: 44, "aria-hidden": "true" });
  draw(canvas.getContext("2d"));
  return h("li", {}, canvas, h("span", {}, label));
}

function stationSwatch(ch, label) {
  return swatch((ctx) => {
    const scene = fromWorld({ grid: [ch], cook_time: 10, chop_time: 2, wash_time: 2 }, { agents: [null, null], grills: [null], boards: [null], sinks: [null], counters: [] });
    scene.agents = [];
    drawScene(ctx, scene, 44);
  }, label);
}

function objectSwatch(name, label) {
  return swatch((ctx) => drawObject(ctx, name, 22, 22, 14, false), label);
}

function legend() {
  return h(
    "div",
    { class: "legend" },
    h("h3", {}, "Stations"),
    h(
      "ul",
      { class: "swatches" },
      stationSwatch("M", "meat: take raw meat"),
      stationSwatch("O", "onions: take an onion"),
      stationSwatch("D", "plates: take a dirty plate"),
      stationSwatch("P", "grill: meat cooks by itself"),
      stationSwatch("B", "board: chop the onion into garnish"),
      stationSwatch("W", "sink: wash the dirty plate"),
      stationSwatch("S", "serve: deliver finished dishes"),
      stationSwatch("X", "counter: put things down"),
    ),
    h("h3", {}, "Things you carry"),
    h(
      "ul",
      { class: "swatches" },
      objectSwatch("meat", "raw meat"),
      objectSwatch("onion", "onion"),
      objectSwatch("plate", "dirty plate"),
      objectSwatch("clean_plate", "clean plate"),
      objectSwatch("steak_plate", "plated steak"),
      objectSwatch("dish", "dish (steak + garnish)"),
    ),
  );
}

function controls() {
  // On a touch screen the pad under the task buttons does what the keys do.
  const pad = (label) => (hasTouch() ? [" · on screen: ", h("strong", {}, label)] : null);
  return h(
    "table",
    { class: "controls" },
    h("caption", {}, "Controls"),
    h("tbody", {},
      h("tr", {}, h("th", { scope: "row" }, "Task buttons or keys 1–9"), h("td", {}, "Choose what to do next; you walk there and do it by yourself.")),
      h("tr", {}, h("th", { scope: "row" }, h("kbd", {}, "←↑→↓"), " or ", h("kbd", {}, "W A S D"), pad("← ↑ → ↓")), h("td", {}, "Take one step yourself (this stops the current task).")),
      h("tr", {}, h("th", { scope: "row" }, h("kbd", {}, "Space"), pad("Wait")), h("td", {}, "Wait one step.")),
      h("tr", {}, h("th", { scope: "row" }, h("kbd", {}, "E"), " or ", h("kbd", {}, "Enter"), pad("Use")), h("td", {}, "Use what you are facing: pick up, put down, chop, wash.")),
    ),
  );
}

function recipe() {
  return h(
    "ol",
    { class: "recipe" },
    h("li", {}, "Put raw meat on the grill; it cooks by itself."),
    h("li", {}, "Put an onion on the board and chop it into garnish."),
    h("li", {}, "Put a dirty plate in the sink and wash it."),
    h("li", {}, "Take the clean plate to the grill to plate the cooked steak."),
    h("li", {}, "Take the plated steak to the board to add the garnish."),
    h("li", {}, "Deliver the dish at the serving counter. The robot helps with all of it."),
  );
}

/** Resolves when the participant starts the practice (or first) round. */
export function showInstructions(ctx, progress, trial) {
  return new Promise((resolve) => {
    const section = h(
      "section",
      { class: "card instructions", "aria-labelledby": "instr-title" },
      h("h1", { id: "instr-title" }, "How to play"),
      h("div", { class: "study-text" }, paragraphs(progress.study.instructions)),
      h(
        "div",
        { class: "pictures" },
        h("figure", {}, picture(false), h("figcaption", {}, "The kitchen. You are the blue circle (YOU), the robot is the orange square. The pointer shows which way each of you faces.")),
        h("figure", {}, picture(true), h("figcaption", {}, "What you see: only what is in front of you (about 120°). Everything else is black.")),
      ),
      h("div", { class: "columns" }, h("div", {}, h("h2", {}, "The recipe"), recipe(), controls()), legend()),
      h(
        "div",
        { class: "actions" },
        h("button", { class: "primary", testid: "start-trial", onclick: (e) => { e.currentTarget.disabled = true; resolve(); } }, trial.practice ? "Start the practice round" : "Start the first round"),
      ),
    );
    mount(ctx.app, section);
    focusFirst(section, "[data-testid=start-trial]");
  });
}

/** The page before a later round; the instructions can be looked at again from here. */
export function showTrialIntro(ctx, progress, trial) {
  return new Promise((resolve) => {
    const measured = progress.trials.filter((t) => !t.practice);
    const number = measured.findIndex((t) => t.trial_id === trial.trial_id) + 1;
    const title = trial.practice ? "Practice round" : `Round ${number} of ${measured.length}`;
    const section = h(
      "section",
      { class: "card" },
      h("h1", {}, title),
      h("p", {}, trial.practice ? "A short round to try the controls." : "A new kitchen and the robot again. Work together to deliver all the orders."),
      h(
        "div",
        { class: "actions" },
        h("button", { class: "primary", testid: "start-trial", onclick: (e) => { e.currentTarget.disabled = true; resolve(); } }, `Start ${trial.practice ? "the practice round" : `round ${number}`}`),
        h("button", { class: "secondary", onclick: () => showInstructions(ctx, progress, trial).then(resolve) }, "Show the instructions again"),
      ),
    );
    mount(ctx.app, section);
    focusFirst(section, "[data-testid=start-trial]");
  });
}
