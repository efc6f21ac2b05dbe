// Low-poly models for the first-person view (render/first_person.js): tiles, stations, objects,
// the robot, and text labels as sprites. Colours and labels come from render/palette.js, the
// same as the top-down view, so a grill, an onion or the robot looks the same in both.
//
// Units: one tile is one metre; y is up; a tile (x, y) of the grid is centred at (x + 0.5,
// y + 0.5) on the floor plane, so grid rows run along +z.

import * as THREE from "../../vendor/three/three.module.js";
import { COLORS, OBJECT_TAGS, STATIONS } from "./palette.js";

export const COUNTER_HEIGHT = 0.9;
const DIM = 0.35; // remembered (not currently seen) tiles are drawn at this brightness

/** Shared geometries and materials: built once per view, so a new frame allocates no GPU data. */
export class ModelKit {
  constructor() {
    this.materials = new Map();
    this.textures = new Map();
    this.geometries = {
      floor: new THREE.PlaneGeometry(1, 1).rotateX(-Math.PI / 2),
      counter: new THREE.BoxGeometry(1, COUNTER_HEIGHT, 1).translate(0, COUNTER_HEIGHT / 2, 0),
      box: new THREE.BoxGeometry(1, 1, 1),
      sphere: new THREE.IcosahedronGeometry(1, 1),
      dome: new THREE.SphereGeometry(1, 10, 5, 0, Math.PI * 2, 0, Math.PI / 2),
      disc: new THREE.CylinderGeometry(1, 1, 1, 14),
      ring: new THREE.TorusGeometry(1, 0.12, 4, 16).rotateX(Math.PI / 2),
    };
    this.floorTexture = floorTexture();
  }

  material(color, dim = false) {
    const k = `${color}|${dim}`;
    let m = this.materials.get(k);
    if (!m) {
      const c = new THREE.Color(color);
      if (dim) c.multiplyScalar(DIM);
      m = new THREE.MeshLambertMaterial({ color: c });
      this.materials.set(k, m);
    }
    return m;
  }

  floorMaterial(dim) {
    const k = `floor|${dim}`;
    let m = this.materials.get(k);
    if (!m) {
      m = new THREE.MeshLambertMaterial({ map: this.floorTexture, color: dim ? new THREE.Color(DIM, DIM, DIM) : 0xffffff });
      this.materials.set(k, m);
    }
    return m;
  }

  mesh(geometry, color, dim, [sx, sy, sz] = [1, 1, 1], [x, y, z] = [0, 0, 0]) {
    const m = new THREE.Mesh(this.geometries[geometry], this.material(color, dim));
    m.scale.set(sx, sy, sz);
    m.position.set(x, y, z);
    return m;
  }

  /** A camera-facing text label (cached texture per text and look). */
  label(text, { dark = false, width = 0.62, dim = false } = {}) {
    const k = `label|${text}|${dark}|${dim}`;
    let material = this.materials.get(k);
    if (!material) {
      material = new THREE.SpriteMaterial({ map: this.texture(k, () => labelCanvas(text, dark)), color: dim ? new THREE.Color(DIM, DIM, DIM) : 0xffffff });
      this.materials.set(k, material);
    }
    const sprite = new THREE.Sprite(material);
    sprite.scale.set(width, width / 4, 1);
    sprite.userData.labelSize = [width, width / 4]; // the view enlarges far labels (first_person.js)
    return sprite;
  }

  /** A progress bar with its text, as the top-down view draws it on a station. */
  progress(value, total, ready, text, dim) {
    const k = `progress|${value}|${total}|${ready}|${text}|${dim}`;
    let material = this.materials.get(k);
    if (!material) {
      material = new THREE.SpriteMaterial({ map: this.texture(k, () => progressCanvas(value, total, ready, text)), color: dim ? new THREE.Color(DIM, DIM, DIM) : 0xffffff });
      this.materials.set(k, material);
    }
    const sprite = new THREE.Sprite(material);
    sprite.scale.set(0.7, 0.25, 1);
    sprite.userData.labelSize = [0.7, 0.25];
    return sprite;
  }

  texture(k, draw) {
    let t = this.textures.get(k);
    if (!t) {
      t = new THREE.CanvasTexture(draw());
      t.colorSpace = THREE.SRGBColorSpace;
      this.textures.set(k, t);
    }
    return t;
  }

  dispose() {
    for (const g of Object.values(this.geometries)) g.dispose();
    for (const m of this.materials.values()) m.dispose();
    for (const t of this.textures.values()) t.dispose();
    this.floorTexture.dispose();
  }
}

function floorTexture() {
  const c = document.createElement("canvas");
  c.width = c.height = 64;
  const ctx = c.getContext("2d");
  ctx.fillStyle = COLORS.floor;
  ctx.fillRect(0, 0, 64, 64);
  ctx.strokeStyle = COLORS.floorLine;
  ctx.lineWidth = 3;
  ctx.strokeRect(1.5, 1.5, 61, 61);
  const t = new THREE.CanvasTexture(c);
  t.colorSpace = THREE.SRGBColorSpace;
  return t;
}

function roundRect(ctx, x, y, w, h, r) {
  ctx.beginPath();
  ctx.roundRect(x, y, w, h, r);
}

function labelCanvas(text, dark) {
  const c = document.createElement("canvas");
  c.width = 256;
  c.height = 64;
  const ctx = c.getContext("2d");
  roundRect(ctx, 3, 3, 250, 58, 14);
  ctx.fillStyle = dark ? "rgba(26, 26, 26, 0.85)" : "rgba(255, 255, 255, 0.9)";
  ctx.fill();
  ctx.lineWidth = 3;
  ctx.strokeStyle = COLORS.outline;
  ctx.stroke();
  ctx.font = "bold 38px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.fillStyle = dark ? COLORS.textOnDark : COLORS.text;
  ctx.fillText(text, 128, 34, 236);
  return c;
}

function progressCanvas(value, total, ready, text) {
  const c = document.createElement("canvas");
  c.width = 256;
  c.height = 92;
  const ctx = c.getContext("2d");
  ctx.fillStyle = "rgba(255, 255, 255, 0.9)";
  roundRect(ctx, 3, 3, 250, 86, 12);
  ctx.fill();
  ctx.font = "bold 34px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  ctx.fillStyle = COLORS.text;
  ctx.fillText(text, 128, 8, 236);
  const frac = total ? Math.min(1, value / total) : ready ? 1 : 0.5;
  ctx.fillStyle = "#FFFFFF";
  ctx.fillRect(16, 54, 224, 24);
  ctx.fillStyle = ready ? COLORS.ready : COLORS.progress;
  ctx.fillRect(16, 54, 224 * frac, 24);
  ctx.lineWidth = 3;
  ctx.strokeStyle = COLORS.outline;
  ctx.strokeRect(16, 54, 224, 24);
  return c;
}

/** An object (meat, onion, plates, dish, ...) as a small group standing on y = 0. */
export function objectModel(kit, name, dim = false) {
  const g = new THREE.Group();
  const add = (...args) => g.add(kit.mesh(...args));
  switch (name) {
    case "meat":
      add("sphere", COLORS.meat, dim, [0.17, 0.06, 0.12], [0, 0.06, 0]);
      add("sphere", "#FFFFFF", dim, [0.04, 0.04, 0.04], [0.12, 0.08, -0.03]); // the bone
      break;
    case "steak":
      add("sphere", COLORS.steak, dim, [0.16, 0.05, 0.11], [0, 0.05, 0]);
      break;
    case "onion":
      add("sphere", COLORS.onion, dim, [0.11, 0.11, 0.11], [0, 0.11, 0]);
      add("disc", COLORS.garnish, dim, [0.015, 0.08, 0.015], [0.02, 0.25, 0]);
      break;
    case "garnish":
      for (const [dx, dz] of [[-0.07, 0.02], [0.07, 0.02], [0, -0.07], [0, 0.07]]) add("sphere", COLORS.garnish, dim, [0.07, 0.035, 0.045], [dx, 0.04, dz]);
      break;
    case "plate":
    case "clean_plate":
    case "steak_plate":
    case "dish":
      add("disc", COLORS.plate, dim, [0.2, 0.03, 0.2], [0, 0.015, 0]);
      add("ring", name === "plate" ? COLORS.plateEdge : name === "clean_plate" ? COLORS.clean : COLORS.plateEdge, dim, [0.19, 0.2, 0.19], [0, 0.032, 0]);
      if (name === "plate") add("disc", COLORS.dirt, dim, [0.08, 0.01, 0.06], [0.03, 0.035, 0.02]);
      if (name === "steak_plate" || name === "dish") add("sphere", COLORS.steak, dim, [0.12, 0.04, 0.08], [0, 0.06, 0]);
      if (name === "dish") for (const dx of [-0.08, 0.08]) add("sphere", COLORS.garnish, dim, [0.05, 0.03, 0.035], [dx, 0.09, 0.06]);
      break;
    default:
      add("sphere", "#FFFFFF", dim, [0.1, 0.1, 0.1], [0, 0.1, 0]);
  }
  const tag = kit.label(OBJECT_TAGS[name] ?? String(name), { width: 0.36, dim });
  tag.position.set(0, 0.34, 0);
  g.add(tag);
  return g;
}

// What a grill, board or sink shows when busy, as in the top-down drawContents.
const CONTENTS = {
  grill: { done: "steak", pending: "meat", doneText: "READY", count: "", busy: "cooking" },
  board: { done: "garnish", pending: "onion", doneText: "garnish", count: "chop ", busy: "onion" },
  sink: { done: "clean_plate", pending: "plate", doneText: "clean", count: "rinse ", busy: "dirty" },
};

/**
 * One tile of a scene (render/scene.js cell) as a group centred on the tile, and the list of
 * what it draws ({kind, name}) for the debug hook.
 */
export function tileModel(kit, cell, dim = false) {
  const g = new THREE.Group();
  const drawn = [];
  const ch = cell.tile;
  const station = STATIONS[ch];
  const top = COUNTER_HEIGHT;
  if (!station) {
    const floor = new THREE.Mesh(kit.geometries.floor, kit.floorMaterial(dim));
    g.add(floor);
    drawn.push({ kind: "tile", name: "floor" });
    if (cell.object) {
      g.add(objectModel(kit, cell.object, dim));
      drawn.push({ kind: "object", name: cell.object });
    }
    return { group: g, drawn };
  }
  g.add(kit.mesh("counter", COLORS.counter, dim));
  drawn.push({ kind: "tile", name: station.kind });
  const add = (...args) => g.add(kit.mesh(...args));
  switch (station.kind) {
    case "grill":
      add("box", COLORS.grill, dim, [0.88, 0.05, 0.88], [0, top + 0.025, 0]);
      for (const dz of [-0.2, 0, 0.2]) add("box", COLORS.grillBars, dim, [0.64, 0.02, 0.04], [0, top + 0.06, dz]);
      break;
    case "board":
      add("box", COLORS.board, dim, [0.76, 0.04, 0.6], [0, top + 0.02, 0]);
      break;
    case "sink":
      add("box", COLORS.sinkEdge, dim, [0.8, 0.03, 0.64], [0, top + 0.015, 0]);
      add("box", COLORS.sink, dim, [0.7, 0.035, 0.54], [0, top + 0.02, 0]);
      break;
    case "meat_dispenser":
    case "onion_dispenser":
    case "plate_dispenser": {
      add("box", COLORS.crate, dim, [0.8, 0.22, 0.62], [0, top + 0.11, 0]);
      const what = { meat_dispenser: "meat", onion_dispenser: "onion", plate_dispenser: "plate" }[station.kind];
      const icon = objectModel(kit, what, dim);
      icon.children.pop(); // the crate's own label says what it holds
      icon.position.set(0, top + 0.22, 0);
      g.add(icon);
      break;
    }
    case "serving":
      add("box", COLORS.serving, dim, [0.88, 0.05, 0.88], [0, top + 0.025, 0]);
      add("dome", "#FFFFFF", dim, [0.18, 0.16, 0.18], [0, top + 0.05, 0]);
      break;
    default:
      break;
  }
  if (station.label) {
    const label = kit.label(station.label, { dark: ch === "P" || ch === "S", dim });
    label.position.set(0, top + 0.55, 0);
    g.add(label);
  }
  const look = CONTENTS[station.kind];
  const s = cell.station;
  if (look && s && s.value !== null && s.value !== undefined) {
    const ready = s.total ? s.value >= s.total : Boolean(s.ready);
    const name = ready ? look.done : look.pending;
    const obj = objectModel(kit, name, dim);
    obj.children.pop(); // the progress text names it
    obj.position.set(0, top + 0.05, 0);
    g.add(obj);
    const text = ready ? look.doneText : s.total ? `${look.count}${s.value}/${s.total}` : look.busy;
    const bar = kit.progress(s.value, s.total, ready, text, dim);
    bar.position.set(0, top + 0.32, 0);
    g.add(bar);
    drawn.push({ kind: "object", name, station: station.kind, progress: s.value });
  } else if (cell.object) {
    const obj = objectModel(kit, cell.object, dim);
    obj.position.set(0, top + 0.05, 0);
    g.add(obj);
    drawn.push({ kind: "object", name: cell.object });
  }
  return { group: g, drawn };
}

/** The robot: an orange body with a dark visor on its front (-z), and a ROBOT label. */
export function robotModel(kit) {
  const g = new THREE.Group();
  g.add(kit.mesh("box", COLORS.robot, false, [0.5, 0.75, 0.42], [0, 0.45, 0]));
  g.add(kit.mesh("box", COLORS.robot, false, [0.36, 0.3, 0.34], [0, 1.0, 0]));
  g.add(kit.mesh("box", COLORS.outline, false, [0.3, 0.1, 0.04], [0, 1.03, -0.18]));
  g.add(kit.mesh("disc", COLORS.outline, false, [0.22, 0.1, 0.22], [0, 0.05, 0]));
  const label = kit.label("ROBOT", { dark: true, width: 0.5 });
  label.position.set(0, 1.42, 0);
  g.add(label);
  return g;
}
