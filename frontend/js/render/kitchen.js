// Canvas rendering of a kitchen scene, shared by the participant's game, the live view and the
// replay. It knows nothing about sockets or frames: callers build a scene (render/scene.js) and
// hand it to a KitchenView, which sizes the canvas, interpolates agent movement between scenes
// and draws.
//
// A scene: {width, height, cells: Map<"x,y", {tile, object, station}>, visible: Set<"x,y"> | null,
//           fov: Set<"x,y"> | null, agents: [{role, pos: [x, y], facing: [dx, dy], holding}]}
// visible = null draws every tile (admin); otherwise every tile not in it is drawn pure black.
// fov (admin only) tints the human's view and dims the rest, so a researcher sees what the
// participant sees on top of the full kitchen.

import { COLORS, OBJECT_TAGS, STATIONS } from "./palette.js";

export const key = (x, y) => `${x},${y}`;

const MIN_TILE = 20;
// Large enough that a full-HD window is filled (a 9x6 kitchen: 1440x960 px at 160), not half empty.
const MAX_TILE = 160;

/** Draw one complete scene; `agents` overrides scene.agents (interpolated positions). */
export function drawScene(ctx, scene, tile, agents = scene.agents) {
  const { width, height } = scene;
  ctx.save();
  ctx.clearRect(0, 0, width * tile, height * tile);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const k = key(x, y);
      const cell = scene.cells.get(k);
      if ((scene.visible && !scene.visible.has(k)) || !cell) continue;
      drawCell(ctx, cell, x * tile, y * tile, tile);
    }
  }
  if (scene.fov) drawFovOverlay(ctx, scene, tile);
  for (const agent of agents) {
    if (agent) drawAgent(ctx, agent, tile);
  }
  // The mask goes on last, so nothing (a label, an agent sliding in) can bleed into a hidden tile.
  ctx.fillStyle = COLORS.hidden;
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const k = key(x, y);
      if ((scene.visible && !scene.visible.has(k)) || !scene.cells.has(k)) {
        ctx.fillRect(x * tile, y * tile, tile, tile);
      }
    }
  }
  ctx.restore();
}

function drawCell(ctx, cell, px, py, t) {
  const ch = cell.tile;
  if (ch === " " || ch === "1" || ch === "2") {
    ctx.fillStyle = COLORS.floor;
    ctx.fillRect(px, py, t, t);
    ctx.strokeStyle = COLORS.floorLine;
    ctx.lineWidth = 1;
    ctx.strokeRect(px + 0.5, py + 0.5, t - 1, t - 1);
    if (cell.object) drawObject(ctx, cell.object, px + t / 2, py + t / 2, t * 0.3, true);
    return;
  }
  // Every station sits on a counter top.
  ctx.fillStyle = COLORS.counter;
  ctx.fillRect(px, py, t, t);
  ctx.strokeStyle = COLORS.counterEdge;
  ctx.lineWidth = Math.max(1, t / 24);
  ctx.strokeRect(px + 1, py + 1, t - 2, t - 2);
  const station = STATIONS[ch];
  switch (station?.kind) {
    case "grill":
      drawGrill(ctx, cell, px, py, t);
      break;
    case "board":
      drawBoard(ctx, cell, px, py, t);
      break;
    case "sink":
      drawSink(ctx, cell, px, py, t);
      break;
    case "meat_dispenser":
      drawCrate(ctx, px, py, t, "meat");
      break;
    case "onion_dispenser":
      drawCrate(ctx, px, py, t, "onion");
      break;
    case "plate_dispenser":
      drawCrate(ctx, px, py, t, "plate");
      break;
    case "serving":
      drawServing(ctx, px, py, t);
      break;
    default:
      // A plain counter: only what lies on it.
      if (cell.object) drawObject(ctx, cell.object, px + t / 2, py + t / 2, t * 0.3, true);
      return;
  }
  if (station.label) tileLabel(ctx, station.label, px, py, t, ch === "P" || ch === "S");
}

function tileLabel(ctx, text, px, py, t, onDark) {
  ctx.font = `bold ${Math.max(8, Math.round(t * 0.2))}px system-ui, sans-serif`;
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  ctx.fillStyle = onDark ? COLORS.textOnDark : COLORS.text;
  ctx.fillText(text, px + t / 2, py + t * 0.04, t * 0.95);
}

function progressBar(ctx, px, py, t, value, total, ready) {
  const x = px + t * 0.1;
  const y = py + t * 0.8;
  const w = t * 0.8;
  const hgt = Math.max(3, t * 0.11);
  ctx.fillStyle = "#FFFFFF";
  ctx.fillRect(x, y, w, hgt);
  ctx.fillStyle = ready ? COLORS.ready : COLORS.progress;
  const frac = total ? Math.min(1, value / total) : ready ? 1 : 0.5;
  ctx.fillRect(x, y, w * frac, hgt);
  ctx.strokeStyle = COLORS.outline;
  ctx.lineWidth = 1;
  ctx.strokeRect(x, y, w, hgt);
}

function stationText(ctx, text, px, py, t, onDark) {
  ctx.font = `bold ${Math.max(8, Math.round(t * 0.19))}px system-ui, sans-serif`;
  ctx.textAlign = "center";
  ctx.textBaseline = "bottom";
  ctx.fillStyle = onDark ? COLORS.textOnDark : COLORS.text;
  ctx.fillText(text, px + t / 2, py + t * 0.8, t * 0.95);
}

// What a grill, board or sink holds: its object (pending or done), a progress bar and a count,
// or whatever else lies there. `look` names the objects and texts of that station.
function drawContents(ctx, cell, px, py, t, look) {
  const s = cell.station;
  if (s && s.value !== null && s.value !== undefined) {
    const ready = s.total ? s.value >= s.total : Boolean(s.ready);
    drawObject(ctx, ready ? look.done : look.pending, px + t / 2, py + t * look.y, t * look.size, false);
    progressBar(ctx, px, py, t, s.value, s.total, ready);
    const text = ready ? look.doneText : s.total ? `${look.count}${s.value}/${s.total}` : look.busy;
    stationText(ctx, text, px, py, t, look.bold);
  } else if (cell.object) {
    drawObject(ctx, cell.object, px + t / 2, py + t * look.objectY, t * look.size, false);
  }
}

function drawGrill(ctx, cell, px, py, t) {
  ctx.fillStyle = COLORS.grill;
  roundRect(ctx, px + t * 0.06, py + t * 0.06, t * 0.88, t * 0.88, t * 0.1);
  ctx.fill();
  ctx.strokeStyle = COLORS.grillBars;
  ctx.lineWidth = Math.max(1, t / 20);
  for (let i = 1; i <= 3; i++) {
    const yy = py + t * (0.25 + i * 0.13);
    ctx.beginPath();
    ctx.moveTo(px + t * 0.18, yy);
    ctx.lineTo(px + t * 0.82, yy);
    ctx.stroke();
  }
  drawContents(ctx, cell, px, py, t, { done: "steak", pending: "meat", y: 0.48, size: 0.24, doneText: "READY", count: "", busy: "cooking", bold: true, objectY: 0.5 });
}

function drawBoard(ctx, cell, px, py, t) {
  ctx.fillStyle = COLORS.board;
  roundRect(ctx, px + t * 0.12, py + t * 0.26, t * 0.76, t * 0.6, t * 0.08);
  ctx.fill();
  ctx.strokeStyle = COLORS.boardEdge;
  ctx.lineWidth = Math.max(1, t / 24);
  ctx.stroke();
  drawContents(ctx, cell, px, py, t, { done: "garnish", pending: "onion", y: 0.5, size: 0.2, doneText: "garnish", count: "chop ", busy: "onion", bold: false, objectY: 0.55 });
}

function drawSink(ctx, cell, px, py, t) {
  ctx.fillStyle = COLORS.sink;
  roundRect(ctx, px + t * 0.12, py + t * 0.26, t * 0.76, t * 0.6, t * 0.2);
  ctx.fill();
  ctx.strokeStyle = COLORS.sinkEdge;
  ctx.lineWidth = Math.max(1, t / 18);
  ctx.stroke();
  drawContents(ctx, cell, px, py, t, { done: "clean_plate", pending: "plate", y: 0.52, size: 0.2, doneText: "clean", count: "rinse ", busy: "dirty", bold: false, objectY: 0.55 });
}

function drawCrate(ctx, px, py, t, obj) {
  ctx.fillStyle = COLORS.crate;
  ctx.fillRect(px + t * 0.1, py + t * 0.28, t * 0.8, t * 0.62);
  ctx.strokeStyle = COLORS.crateEdge;
  ctx.lineWidth = Math.max(1, t / 22);
  ctx.strokeRect(px + t * 0.1, py + t * 0.28, t * 0.8, t * 0.62);
  ctx.beginPath();
  ctx.moveTo(px + t * 0.1, py + t * 0.59);
  ctx.lineTo(px + t * 0.9, py + t * 0.59);
  ctx.stroke();
  drawObject(ctx, obj, px + t / 2, py + t * 0.6, t * 0.2, false);
}

function drawServing(ctx, px, py, t) {
  ctx.fillStyle = COLORS.serving;
  roundRect(ctx, px + t * 0.06, py + t * 0.06, t * 0.88, t * 0.88, t * 0.1);
  ctx.fill();
  ctx.strokeStyle = COLORS.servingEdge;
  ctx.lineWidth = Math.max(1, t / 20);
  ctx.stroke();
  // A service bell: a dome with a button on top.
  const cx = px + t / 2;
  const cy = py + t * 0.66;
  ctx.fillStyle = "#FFFFFF";
  ctx.beginPath();
  ctx.arc(cx, cy, t * 0.22, Math.PI, 0);
  ctx.closePath();
  ctx.fill();
  ctx.fillRect(cx - t * 0.28, cy, t * 0.56, t * 0.06);
  ctx.beginPath();
  ctx.arc(cx, cy - t * 0.25, t * 0.04, 0, Math.PI * 2);
  ctx.fill();
}

/**
 * Objects are told apart by shape first (oval, round with sprout, plate with rim, plate with a
 * dish on it), colour second, and an optional text tag under them.
 */
export function drawObject(ctx, name, cx, cy, r, withTag) {
  ctx.save();
  ctx.lineWidth = Math.max(1, r / 7);
  ctx.strokeStyle = COLORS.outline;
  switch (name) {
    case "meat":
      ctx.fillStyle = COLORS.meat;
      ctx.beginPath();
      ctx.ellipse(cx, cy, r, r * 0.68, -0.3, 0, Math.PI * 2);
      ctx.fill();
      ctx.stroke();
      // The bone: makes raw meat a different shape from the cooked steak on a plate.
      ctx.fillStyle = "#FFFFFF";
      ctx.beginPath();
      ctx.arc(cx + r * 0.45, cy - r * 0.15, r * 0.2, 0, Math.PI * 2);
      ctx.fill();
      ctx.stroke();
      break;
    case "steak":
      ctx.fillStyle = COLORS.steak;
      ctx.beginPath();
      ctx.ellipse(cx, cy, r, r * 0.65, -0.3, 0, Math.PI * 2);
      ctx.fill();
      ctx.stroke();
      ctx.strokeStyle = "#E8C9A0";
      for (const d of [-0.35, 0, 0.35]) {
        ctx.beginPath();
        ctx.moveTo(cx - r * 0.5, cy + r * d - r * 0.2);
        ctx.lineTo(cx + r * 0.5, cy + r * d + r * 0.2);
        ctx.stroke();
      }
      break;
    case "onion":
      ctx.fillStyle = COLORS.onion;
      ctx.beginPath();
      ctx.arc(cx, cy + r * 0.1, r * 0.82, 0, Math.PI * 2);
      ctx.fill();
      ctx.strokeStyle = COLORS.onionEdge;
      ctx.stroke();
      ctx.strokeStyle = COLORS.garnish;
      ctx.lineWidth = Math.max(1.5, r / 4);
      ctx.beginPath();
      ctx.moveTo(cx, cy - r * 0.7);
      ctx.lineTo(cx + r * 0.25, cy - r * 1.15);
      ctx.stroke();
      break;
    case "garnish":
      ctx.fillStyle = COLORS.garnish;
      for (const [dx, dy] of [[-0.4, 0.1], [0.4, 0.1], [0, -0.35], [0, 0.4]]) {
        ctx.beginPath();
        ctx.ellipse(cx + r * dx, cy + r * dy, r * 0.42, r * 0.24, dx * 2, 0, Math.PI * 2);
        ctx.fill();
        ctx.stroke();
      }
      break;
    case "plate":
    case "clean_plate":
    case "steak_plate":
    case "dish":
      drawPlate(ctx, name, cx, cy, r);
      break;
    default:
      // Unknown object: a question-mark disc, still labelled.
      ctx.fillStyle = "#FFFFFF";
      ctx.beginPath();
      ctx.arc(cx, cy, r * 0.8, 0, Math.PI * 2);
      ctx.fill();
      ctx.stroke();
      ctx.fillStyle = COLORS.text;
      ctx.font = `bold ${Math.round(r)}px system-ui, sans-serif`;
      ctx.textAlign = "center";
      ctx.textBaseline = "middle";
      ctx.fillText("?", cx, cy);
  }
  ctx.restore();
  if (withTag) objectTag(ctx, OBJECT_TAGS[name] ?? String(name), cx, cy + r * 1.05, r);
}

function drawPlate(ctx, name, cx, cy, r) {
  ctx.fillStyle = COLORS.plate;
  ctx.strokeStyle = COLORS.plateEdge;
  ctx.beginPath();
  ctx.arc(cx, cy, r, 0, Math.PI * 2);
  ctx.fill();
  ctx.stroke();
  ctx.beginPath();
  ctx.arc(cx, cy, r * 0.68, 0, Math.PI * 2);
  ctx.stroke();
  if (name === "plate") {
    // Dirt: irregular brown splotches.
    ctx.fillStyle = COLORS.dirt;
    for (const [dx, dy, s] of [[-0.3, -0.25, 0.2], [0.3, 0.1, 0.16], [-0.05, 0.35, 0.13]]) {
      ctx.beginPath();
      ctx.arc(cx + r * dx, cy + r * dy, r * s, 0, Math.PI * 2);
      ctx.fill();
    }
  } else if (name === "clean_plate") {
    // A sparkle: a four-pointed star in the clean colour.
    ctx.fillStyle = COLORS.clean;
    ctx.beginPath();
    for (let i = 0; i < 8; i++) {
      const a = (i * Math.PI) / 4;
      const rr = i % 2 === 0 ? r * 0.5 : r * 0.15;
      ctx.lineTo(cx + Math.cos(a) * rr, cy + Math.sin(a) * rr);
    }
    ctx.closePath();
    ctx.fill();
  } else {
    drawObject(ctx, "steak", cx, cy, r * 0.55, false);
    if (name === "dish") {
      ctx.fillStyle = COLORS.garnish;
      ctx.strokeStyle = COLORS.outline;
      ctx.lineWidth = 1;
      for (const [dx, dy] of [[0.45, -0.4], [0.55, 0.1], [0.3, 0.45]]) {
        ctx.beginPath();
        ctx.arc(cx + r * dx, cy + r * dy, r * 0.17, 0, Math.PI * 2);
        ctx.fill();
        ctx.stroke();
      }
    }
  }
}

function objectTag(ctx, text, cx, top, r) {
  const size = Math.max(8, Math.round(r * 0.62));
  ctx.font = `bold ${size}px system-ui, sans-serif`;
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  const w = ctx.measureText(text).width + 4;
  ctx.fillStyle = "rgba(255,255,255,0.85)";
  ctx.fillRect(cx - w / 2, top, w, size + 2);
  ctx.fillStyle = COLORS.text;
  ctx.fillText(text, cx, top + 1);
}

function drawAgent(ctx, agent, t) {
  const cx = (agent.pos[0] + 0.5) * t;
  const cy = (agent.pos[1] + 0.5) * t;
  const r = t * 0.32;
  const [fx, fy] = agent.facing ?? [0, -1];
  const isHuman = agent.role === "human";
  ctx.save();
  // Facing: a pointer outside the body, so direction never depends on colour.
  ctx.fillStyle = COLORS.outline;
  ctx.beginPath();
  const tipX = cx + fx * r * 1.42;
  const tipY = cy + fy * r * 1.42;
  const baseX = cx + fx * r * 0.85;
  const baseY = cy + fy * r * 0.85;
  ctx.moveTo(tipX, tipY);
  ctx.lineTo(baseX + fy * r * 0.45, baseY - fx * r * 0.45);
  ctx.lineTo(baseX - fy * r * 0.45, baseY + fx * r * 0.45);
  ctx.closePath();
  ctx.fill();
  ctx.fillStyle = isHuman ? COLORS.human : COLORS.robot;
  ctx.strokeStyle = COLORS.outline;
  ctx.lineWidth = Math.max(1.5, t / 22);
  ctx.beginPath();
  if (isHuman) ctx.arc(cx, cy, r, 0, Math.PI * 2);
  else roundRect(ctx, cx - r, cy - r, r * 2, r * 2, r * 0.3);
  ctx.fill();
  ctx.stroke();
  // The name sits back from the facing side when something is carried there.
  const back = agent.holding ? 0.28 * r : 0;
  ctx.font = `bold ${Math.max(7, Math.round(t * (isHuman ? 0.2 : 0.16)))}px system-ui, sans-serif`;
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.fillStyle = isHuman ? COLORS.textOnDark : COLORS.text;
  ctx.fillText(agent.label ?? (isHuman ? "YOU" : "ROBOT"), cx - fx * back, cy - fy * back, r * 1.9);
  ctx.restore();
  if (agent.holding) {
    // What it holds sits in front of it, on the facing side, on a white "hand" disc.
    const hx = cx + fx * r * 1.0;
    const hy = cy + fy * r * 1.0;
    ctx.save();
    ctx.fillStyle = "#FFFFFF";
    ctx.strokeStyle = COLORS.outline;
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.arc(hx, hy, t * 0.15, 0, Math.PI * 2);
    ctx.fill();
    ctx.stroke();
    ctx.restore();
    drawObject(ctx, agent.holding, hx, hy, t * 0.12, false);
  }
}

function drawFovOverlay(ctx, scene, t) {
  for (let y = 0; y < scene.height; y++) {
    for (let x = 0; x < scene.width; x++) {
      const inside = scene.fov.has(key(x, y));
      ctx.fillStyle = inside ? COLORS.fovTint : COLORS.outsideFov;
      ctx.fillRect(x * t, y * t, t, t);
    }
  }
  // The FOV's outline: edges between an inside and an outside tile.
  ctx.strokeStyle = COLORS.fovEdge;
  ctx.lineWidth = Math.max(2, t / 14);
  ctx.beginPath();
  for (const k of scene.fov) {
    const [x, y] = k.split(",").map(Number);
    for (const [dx, dy] of [[0, -1], [0, 1], [-1, 0], [1, 0]]) {
      if (scene.fov.has(key(x + dx, y + dy))) continue;
      const x0 = (x + (dx === 1 ? 1 : 0)) * t;
      const y0 = (y + (dy === 1 ? 1 : 0)) * t;
      if (dx === 0) {
        ctx.moveTo(x * t, y0);
        ctx.lineTo((x + 1) * t, y0);
      } else {
        ctx.moveTo(x0, y * t);
        ctx.lineTo(x0, (y + 1) * t);
      }
    }
  }
  ctx.stroke();
}

function roundRect(ctx, x, y, w, hgt, r) {
  ctx.beginPath();
  ctx.moveTo(x + r, y);
  ctx.arcTo(x + w, y, x + w, y + hgt, r);
  ctx.arcTo(x + w, y + hgt, x, y + hgt, r);
  ctx.arcTo(x, y + hgt, x, y, r);
  ctx.arcTo(x, y, x + w, y, r);
  ctx.closePath();
}

/**
 * A canvas that shows scenes. It fits the tile size to its container, keeps the backing store at
 * the device pixel ratio, and slides agents from where they are drawn to their new tile over
 * `durationMs`, so movement looks smooth even when frames arrive unevenly.
 */
export class KitchenView {
  constructor(canvas, { container = canvas.parentElement, maxTile = MAX_TILE } = {}) {
    this.canvas = canvas;
    this.container = container;
    this.maxTile = maxTile;
    this.ctx = canvas.getContext("2d");
    this.scene = null;
    this.tile = 40;
    this.dpr = 1;
    this.anim = null; // {from: Map(role -> pos), start, duration}
    this.raf = 0;
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
  }

  /** Show a new scene; agents glide from their drawn positions over durationMs (0 = jump). */
  show(scene, durationMs = 0) {
    const from = new Map();
    if (this.scene && durationMs > 0) {
      for (const agent of this.currentAgents(performance.now())) {
        if (agent) from.set(agent.role, agent.pos);
      }
    }
    const sizeChanged = !this.scene || this.scene.width !== scene.width || this.scene.height !== scene.height;
    this.scene = scene;
    this.anim = durationMs > 0 && from.size ? { from, start: performance.now(), duration: durationMs } : null;
    if (sizeChanged) this.resize();
    else this.requestDraw();
  }

  /** Agent positions at time `now`, between where the animation started and the scene's. */
  currentAgents(now) {
    const agents = this.scene?.agents ?? [];
    if (!this.anim) return agents;
    const f = Math.min(1, (now - this.anim.start) / this.anim.duration);
    const ease = f < 0.5 ? 2 * f * f : 1 - (-2 * f + 2) ** 2 / 2;
    return agents.map((agent) => {
      if (!agent) return agent;
      const from = this.anim.from.get(agent.role);
      // An agent that jumps further than a step (appears in view, resumes) is not slid.
      if (!from || Math.abs(from[0] - agent.pos[0]) + Math.abs(from[1] - agent.pos[1]) > 1.5) return agent;
      return {
        ...agent,
        pos: [from[0] + (agent.pos[0] - from[0]) * ease, from[1] + (agent.pos[1] - from[1]) * ease],
      };
    });
  }

  resize() {
    if (!this.scene) return;
    const box = this.container.getBoundingClientRect();
    const fit = Math.floor(Math.min(box.width / this.scene.width, (box.height || Infinity) / this.scene.height));
    this.tile = Math.max(MIN_TILE, Math.min(this.maxTile, Number.isFinite(fit) ? fit : this.maxTile));
    this.dpr = window.devicePixelRatio || 1;
    const w = this.scene.width * this.tile;
    const hgt = this.scene.height * this.tile;
    this.canvas.width = Math.round(w * this.dpr);
    this.canvas.height = Math.round(hgt * this.dpr);
    this.canvas.style.width = `${w}px`;
    this.canvas.style.height = `${hgt}px`;
    this.requestDraw();
  }

  requestDraw() {
    if (!this.raf) this.raf = requestAnimationFrame((now) => this.draw(now));
  }

  draw(now) {
    this.raf = 0;
    if (!this.scene) return;
    this.ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    drawScene(this.ctx, this.scene, this.tile, this.currentAgents(now));
    if (this.anim && now - this.anim.start < this.anim.duration) this.requestDraw();
    else this.anim = null;
  }

  /** Draw right now, without waiting for an animation frame (tests, screenshots). */
  flush() {
    if (this.raf) cancelAnimationFrame(this.raf);
    this.raf = 0;
    this.anim = null;
    this.draw(performance.now());
  }

  /** The centre of tile (x, y) in canvas backing-store pixels (for getImageData). */
  tileCentre(x, y) {
    return [Math.floor((x + 0.5) * this.tile * this.dpr), Math.floor((y + 0.5) * this.tile * this.dpr)];
  }

  destroy() {
    this.resizeObserver.disconnect();
    if (this.raf) cancelAnimationFrame(this.raf);
    this.raf = 0;
  }
}
