// Human-readable names for subtasks and objects (the server speaks in contract names).

export const SUBTASK_LABELS = {
  pickup_meat: "Pick up meat",
  pickup_onion: "Pick up onion",
  pickup_plate: "Pick up dirty plate",
  chop_onion: "Chop onion",
  wash_plate: "Wash plate",
  pickup_clean_plate: "Pick up clean plate",
  place_meat: "Put meat on grill",
  place_onion: "Put onion on board",
  place_plate: "Put plate in sink",
  pickup_steak: "Plate the steak",
  pickup_garnish: "Add garnish",
  deliver_dish: "Deliver dish",
  place_on_counter: "Put down on counter",
};

export function subtaskLabel(name) {
  if (!name) return "none";
  return SUBTASK_LABELS[name] ?? name.replaceAll("_", " ");
}

export const OBJECT_LABELS = {
  meat: "raw meat",
  onion: "onion",
  plate: "dirty plate",
  clean_plate: "clean plate",
  steak_plate: "plated steak",
  dish: "finished dish",
  garnish: "garnish",
};

export function objectLabel(name) {
  if (!name) return "nothing";
  return OBJECT_LABELS[name] ?? name.replaceAll("_", " ");
}

export const ACTION_LABELS = {
  up: "up",
  down: "down",
  left: "left",
  right: "right",
  stay: "stay",
  interact: "interact",
};
