// Colours: the Okabe–Ito palette (distinguishable under the common colour-vision deficiencies).
// Colour is never the only cue: every station carries a text label and an icon, every object a
// distinct shape and a short label, and the two agents differ in shape (circle vs square).

export const OKABE_ITO = {
  black: "#000000",
  orange: "#E69F00",
  skyBlue: "#56B4E9",
  bluishGreen: "#009E73",
  yellow: "#F0E442",
  blue: "#0072B2",
  vermillion: "#D55E00",
  reddishPurple: "#CC79A7",
};

export const COLORS = {
  hidden: "#000000", // outside the participant's FOV: pure black, as in the paper's study
  floor: "#F3EFE7",
  floorLine: "#DDD5C6",
  counter: "#C9B795",
  counterEdge: "#9C8762",
  grill: "#595959",
  grillBars: "#8F8F8F",
  board: "#D9A86C",
  boardEdge: "#A0703A",
  sink: OKABE_ITO.skyBlue,
  sinkEdge: "#2F7FB0",
  crate: "#A98457",
  crateEdge: "#6E5230",
  serving: OKABE_ITO.bluishGreen,
  servingEdge: "#00674C",
  text: "#1A1A1A",
  textOnDark: "#FFFFFF",
  human: OKABE_ITO.blue,
  robot: OKABE_ITO.orange,
  outline: "#222222",
  meat: OKABE_ITO.vermillion,
  steak: "#7A3B12",
  onion: OKABE_ITO.yellow,
  onionEdge: "#8C7F00",
  plate: "#FFFFFF",
  plateEdge: "#666666",
  dirt: "#8B6B4A",
  clean: OKABE_ITO.skyBlue,
  garnish: OKABE_ITO.bluishGreen,
  progress: OKABE_ITO.vermillion,
  ready: OKABE_ITO.bluishGreen,
  fovTint: "rgba(86, 180, 233, 0.22)",
  fovEdge: OKABE_ITO.blue,
  outsideFov: "rgba(0, 0, 0, 0.38)",
};

// Grid characters (Overcooked-AI convention) -> station kind and its on-tile label.
export const STATIONS = {
  X: { kind: "counter", label: "" },
  O: { kind: "onion_dispenser", label: "ONIONS" },
  M: { kind: "meat_dispenser", label: "MEAT" },
  D: { kind: "plate_dispenser", label: "PLATES" },
  W: { kind: "sink", label: "SINK" },
  B: { kind: "board", label: "BOARD" },
  P: { kind: "grill", label: "GRILL" },
  S: { kind: "serving", label: "SERVE" },
};

// Short on-canvas labels for objects (the side panel uses the longer ui/labels.js names).
export const OBJECT_TAGS = {
  meat: "meat",
  onion: "onion",
  plate: "dirty",
  clean_plate: "clean",
  steak_plate: "steak",
  dish: "dish",
  garnish: "garnish",
};
