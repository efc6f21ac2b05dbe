// Scenes for render/kitchen.js, built from what the server sends:
// - fromFrame: a participant frame (only the tiles in the FOV; everything else stays black);
// - fromWorld: the full world state plus the layout (admin live view and replay).

import { key } from "./kitchen.js";

const STATION_KINDS = { P: "grill", B: "board", W: "sink" };

/**
 * A station's progress from a frame tile: the server sends `station` = {kind, status, progress,
 * total} (server/game/frames.py), status "empty" meaning nothing on it.
 */
function stationOf(entry) {
  const s = entry.station;
  if (!s || typeof s !== "object") return null;
  const kind = s.kind ?? STATION_KINDS[entry.tile];
  if (s.status === "empty" || s.progress === null || s.progress === undefined) return { kind, value: null, total: s.total ?? null };
  return { kind, value: s.progress, total: s.total ?? null, ready: ["ready", "garnish", "clean"].includes(s.status) };
}

function agentOf(role, a) {
  if (!a) return null;
  return { role, pos: [...a.pos], facing: [...(a.facing ?? [0, -1])], holding: a.holding ?? null };
}

/** The participant's view: the frame's visible tiles only. */
export function fromFrame(frame) {
  const cells = new Map();
  const visible = new Set();
  for (const entry of frame.visible ?? []) {
    const k = key(entry.pos[0], entry.pos[1]);
    visible.add(k);
    // A station's `object` is its state as one string; the renderer draws `station` instead.
    const station = stationOf(entry);
    cells.set(k, { tile: entry.tile, object: station ? null : (entry.object ?? null), station });
  }
  return {
    width: frame.width,
    height: frame.height,
    cells,
    visible,
    fov: null,
    agents: [agentOf("human", frame.human), agentOf("robot", frame.robot)].filter(Boolean),
  };
}

/** The full kitchen from an admin live frame (server/game/frames.py admin_frame). */
export function fromAdminFrame(frame) {
  const cells = new Map();
  frame.grid.forEach((row, y) => {
    for (let x = 0; x < row.length; x++) cells.set(key(x, y), { tile: row[x], object: null, station: null });
  });
  for (const entry of frame.tiles ?? []) {
    const k = key(entry.pos[0], entry.pos[1]);
    const station = stationOf(entry);
    cells.set(k, { tile: entry.tile, object: station ? null : (entry.object ?? null), station });
  }
  return {
    width: frame.width,
    height: frame.height,
    cells,
    visible: null,
    fov: frame.fov ? new Set(frame.fov.map(([x, y]) => key(x, y))) : null,
    agents: [agentOf("human", frame.human), agentOf("robot", frame.robot)].filter(Boolean),
  };
}

/** Positions of grid character `ch` in row-major order (the engine's station indexing). */
export function positionsOf(grid, ch) {
  const out = [];
  grid.forEach((row, y) => {
    for (let x = 0; x < row.length; x++) if (row[x] === ch) out.push([x, y]);
  });
  return out;
}

/**
 * The full kitchen from a world state (WorldState.to_dict) and the layout (Layout.to_dict).
 * `fovTiles` (list of [x, y]) draws the participant's FOV as an overlay.
 */
export function fromWorld(layout, state, fovTiles = null) {
  const grid = layout.grid;
  const cells = new Map();
  grid.forEach((row, y) => {
    for (let x = 0; x < row.length; x++) {
      const ch = row[x] === "1" || row[x] === "2" ? " " : row[x];
      cells.set(key(x, y), { tile: ch, object: null, station: null });
    }
  });
  const stations = [
    ["P", state.grills, layout.cook_time],
    ["B", state.boards, layout.chop_time],
    ["W", state.sinks, layout.wash_time],
  ];
  for (const [ch, values, total] of stations) {
    positionsOf(grid, ch).forEach(([x, y], i) => {
      const value = values?.[i] ?? null;
      cells.get(key(x, y)).station = { kind: STATION_KINDS[ch], value, total };
    });
  }
  for (const [[x, y], obj] of state.counters ?? []) {
    const cell = cells.get(key(x, y));
    if (cell) cell.object = obj;
  }
  const [human, robot] = state.agents;
  return {
    width: layout.width ?? grid[0].length,
    height: layout.height ?? grid.length,
    cells,
    visible: null,
    fov: fovTiles ? new Set(fovTiles.map(([x, y]) => key(x, y))) : null,
    agents: [agentOf("human", human), agentOf("robot", robot)],
  };
}

/**
 * What the participant's frame held, from a full scene with its `fov` (fromWorld with the tick's
 * FOV tiles): only the FOV's tiles, the robot only when it stands on one. The replay's
 * "participant's eyes" draws this, the same mask the server applies to a live frame.
 */
export function maskToFov(scene) {
  const fov = scene.fov ?? new Set();
  const cells = new Map([...scene.cells].filter(([k]) => fov.has(k)));
  const agents = scene.agents.filter((a) => a && (a.role === "human" || fov.has(key(a.pos[0], a.pos[1]))));
  return { ...scene, cells, visible: new Set(fov), fov: null, agents };
}
