// The first-person view: the same masked scenes as the top-down KitchenView (render/scene.js
// fromFrame), drawn in 3D from the human's eyes with three.js. It draws what the scene holds and
// nothing else: a tile the frame does not list is not drawn at all (black, fading into fog), so
// the robot or an object outside the FOV can never appear. With `rememberSeen` (the study's
// `remember_seen`), tiles seen earlier stay drawn, dimmed, as last seen; the robot never does.
//
// Camera: on the human's tile at eye height, looking along its facing, pitched down a little so
// the counter in front is in view; horizontal field of view = the study's fov_degrees (the
// cone the server masks with). Walking and turning are eased over about one tick, like the
// top-down view slides agents. Same interface as KitchenView: show(scene, ms), flush(), destroy().

import * as THREE from "../../vendor/three/three.module.js";
import { key } from "./kitchen.js";
import { COUNTER_HEIGHT, ModelKit, objectModel, robotModel, tileModel } from "./fp_models.js";

const EYE_HEIGHT = 1.45;
const PITCH = (-26 * Math.PI) / 180; // look down: at eye height the counter in front is below a level gaze
const MAX_CAMERA_HFOV = 170; // a perspective camera cannot show 180° or more
const LABEL_NEAR = 2.5; // labels farther than this (tiles) grow, up to LABEL_GROWTH, to stay legible
const LABEL_GROWTH = 2.4;
const FOG_NEAR = 5;
const FOG_FAR = 13;
// Dynamic resolution: software WebGL (no GPU, a loaded machine) is fill-rate bound, so the
// view draws fewer pixels, scaled up by the browser, while frames come slower than LOW_FPS, and
// more again above HIGH_FPS; checked once a second, between MIN_RATIO and the screen's ratio.
const LOW_FPS = 45;
const HIGH_FPS = 57;
const MIN_RATIO = 0.3;
const MAX_RATIO = 1.5;

/** Yaw (about +y) that turns the camera's -z forward onto grid facing (dx, dy). */
export function yawOf([dx, dy]) {
  return Math.atan2(-dx, -dy);
}

/** Vertical FOV in degrees giving horizontal FOV `hfov` at aspect ratio `aspect` (w / h). */
export function verticalFov(hfov, aspect) {
  const h = (Math.min(hfov, MAX_CAMERA_HFOV) * Math.PI) / 360;
  return (2 * Math.atan(Math.tan(h) / aspect) * 180) / Math.PI;
}

const ease = (f) => (f < 0.5 ? 2 * f * f : 1 - (-2 * f + 2) ** 2 / 2);

function lerpAngle(a, b, f) {
  let d = b - a;
  while (d > Math.PI) d -= 2 * Math.PI;
  while (d < -Math.PI) d += 2 * Math.PI;
  return a + d * f;
}

const centre = ([x, y]) => [x + 0.5, y + 0.5];

export class FirstPersonView {
  /**
   * `fovDegrees`: the study's horizontal FOV. `rememberSeen`: keep last-seen tiles, dimmed.
   * `container`: the element whose size the canvas fills.
   */
  constructor(canvas, { container = canvas.parentElement, fovDegrees = 120, rememberSeen = false } = {}) {
    this.canvas = canvas;
    this.container = container;
    this.fovDegrees = fovDegrees;
    this.rememberSeen = rememberSeen;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, powerPreference: "high-performance" });
    this.maxRatio = Math.min(MAX_RATIO, window.devicePixelRatio || 1);
    this.ratio = Math.min(1, this.maxRatio);
    this.renderer.setPixelRatio(this.ratio);
    this.rate = { start: 0, frames: 0 };
    this.renderer.setClearColor(0x000000, 1);
    this.kit = new ModelKit();
    this.world = new THREE.Scene();
    this.world.background = new THREE.Color(0x000000);
    this.world.fog = new THREE.Fog(0x000000, FOG_NEAR, FOG_FAR);
    this.world.add(new THREE.HemisphereLight(0xffffff, 0x5a5048, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.2);
    sun.position.set(0.4, 1, 0.25);
    this.world.add(sun);
    // The rig stands on the human's tile and turns with the game's facing; the camera sits in
    // it at eye height. In VR the headset moves the camera inside the rig, so looking around
    // never turns the rig: the game's facing (and the server's cone) stays the study's.
    this.rig = new THREE.Group();
    this.camera = new THREE.PerspectiveCamera(75, 16 / 9, 0.05, 40);
    this.rig.add(this.camera);
    this.world.add(this.rig);
    this.holdSlot = new THREE.Group(); // what the human holds, in front of the eyes
    this.holdSlot.position.set(0.24, -0.3, -0.62);
    this.camera.add(this.holdSlot);
    this.tiles = new THREE.Group();
    this.world.add(this.tiles);
    this.robot = robotModel(this.kit);
    this.robot.visible = false;
    this.world.add(this.robot);
    this.robotHolds = new THREE.Group();
    this.robotHolds.position.set(0, 0.84, -0.3);
    this.robot.add(this.robotHolds);
    this.memory = new Map(); // key -> last seen cell (rememberSeen only)
    this.scene = null;
    this.drawnList = [];
    this.anim = null; // {from: {camera, robot}, start, duration}
    this.target = null; // {camera: {pos, yaw}, robot: {pos, yaw} | null}
    this.frames = 0; // frames rendered, for the frame-rate check
    this.setCameraFov(16 / 9);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
    this.renderer.setAnimationLoop((now) => this.draw(now));
  }

  setCameraFov(aspect) {
    this.camera.aspect = aspect;
    this.camera.fov = verticalFov(this.fovDegrees, aspect);
    this.camera.updateProjectionMatrix();
  }

  resize() {
    if (this.renderer.xr.isPresenting) return;
    // Fill the container's content box; without a height of its own, a 16:9 picture.
    const style = getComputedStyle(this.container);
    const px = (name) => parseFloat(style[name]) || 0;
    const width = this.container.clientWidth - px("paddingLeft") - px("paddingRight");
    const height = this.container.clientHeight - px("paddingTop") - px("paddingBottom");
    const w = Math.max(160, Math.floor(width));
    const h = Math.max(120, Math.floor(height > 80 ? height : (w * 9) / 16));
    this.renderer.setSize(w, h, true);
    this.setCameraFov(w / h);
  }

  /** Show a new scene; the eyes and the robot move there over durationMs (0 = jump). */
  show(scene, durationMs = 0) {
    const human = scene.agents.find((a) => a.role === "human") ?? null;
    const robot = scene.agents.find((a) => a.role === "robot") ?? null;
    const now = performance.now();
    const drawnNow = this.currentPoses(now);
    const cameraTo = human ? { pos: centre(human.pos), yaw: yawOf(human.facing) } : (this.target?.camera ?? { pos: [0.5, 0.5], yaw: 0 });
    const robotTo = robot ? { pos: centre(robot.pos), yaw: yawOf(robot.facing), tile: key(robot.pos[0], robot.pos[1]) } : null;
    // The robot glides only between two tiles both in view now; anything else is a jump, so it
    // is never drawn over a tile this frame does not show.
    const robotFrom = robotTo && drawnNow.robot && scene.visible?.has(drawnNow.robot.tile) !== false && this.isStep(drawnNow.robot.pos, robotTo.pos) ? drawnNow.robot : null;
    const cameraFrom = drawnNow.camera && this.isStep(drawnNow.camera.pos, cameraTo.pos) ? drawnNow.camera : null;
    this.target = { camera: cameraTo, robot: robotTo };
    this.anim = durationMs > 0 && (cameraFrom || robotFrom) ? { from: { camera: cameraFrom, robot: robotFrom }, start: now, duration: durationMs } : null;
    this.scene = scene;
    this.rebuild(scene, human, robot);
  }

  isStep(a, b) {
    return Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) <= 1.5;
  }

  /** Where the camera and robot are drawn at time `now` (between the last two scenes). */
  currentPoses(now) {
    if (!this.target) return { camera: null, robot: null };
    const f = this.anim ? ease(Math.min(1, (now - this.anim.start) / this.anim.duration)) : 1;
    const mix = (from, to) => {
      if (!to) return null;
      if (!from || f >= 1) return to;
      return {
        ...to,
        pos: [from.pos[0] + (to.pos[0] - from.pos[0]) * f, from.pos[1] + (to.pos[1] - from.pos[1]) * f],
        yaw: lerpAngle(from.yaw, to.yaw, f),
      };
    };
    return { camera: mix(this.anim?.from.camera, this.target.camera), robot: mix(this.anim?.from.robot, this.target.robot) };
  }

  rebuild(scene, human, robot) {
    this.tiles.clear();
    const drawn = [];
    const place = (k, cell, remembered) => {
      const [x, y] = k.split(",").map(Number);
      const { group, drawn: parts } = tileModel(this.kit, cell, remembered);
      group.position.set(x + 0.5, 0, y + 0.5);
      this.tiles.add(group);
      for (const part of parts) drawn.push({ ...part, pos: [x, y], remembered });
    };
    for (const [k, cell] of scene.cells) {
      if (scene.visible && !scene.visible.has(k)) continue;
      place(k, cell, false);
    }
    this.remember(scene);
    if (this.rememberSeen) {
      for (const [k, cell] of this.memory) if (!scene.cells.has(k) || (scene.visible && !scene.visible.has(k))) place(k, cell, true);
    }
    this.robot.visible = Boolean(robot);
    this.robotHolds.clear();
    if (robot) {
      drawn.push({ kind: "robot", name: "robot", pos: [...robot.pos], remembered: false });
      if (robot.holding) {
        this.robotHolds.add(objectModel(this.kit, robot.holding));
        drawn.push({ kind: "held", name: robot.holding, by: "robot", pos: [...robot.pos], remembered: false });
      }
    }
    this.holdSlot.clear();
    if (human?.holding) {
      const held = objectModel(this.kit, human.holding);
      held.scale.setScalar(0.55);
      this.holdSlot.add(held);
      drawn.push({ kind: "held", name: human.holding, by: "human", pos: [...human.pos], remembered: false });
    }
    this.drawnList = drawn;
    this.sizeLabels();
  }

  /** Far labels drawn larger, so a station's name is readable across the kitchen. */
  sizeLabels() {
    const eye = this.target?.camera?.pos;
    if (!eye) return;
    const at = new THREE.Vector3();
    const grow = (sprite) => {
      const size = sprite.userData.labelSize;
      if (!size) return;
      sprite.getWorldPosition(at);
      const f = Math.min(LABEL_GROWTH, Math.max(1, Math.hypot(at.x - eye[0], at.z - eye[1]) / LABEL_NEAR));
      sprite.scale.set(size[0] * f, size[1] * f, 1);
    };
    this.tiles.updateMatrixWorld(true);
    this.tiles.traverse(grow);
    if (this.robot.visible) {
      this.robot.position.set(this.target.robot.pos[0], 0, this.target.robot.pos[1]);
      this.robot.updateMatrixWorld(true);
      this.robot.traverse(grow);
    }
  }

  /** Note what `scene` shows as last seen (rememberSeen only; show() does it for each scene). */
  remember(scene) {
    if (!this.rememberSeen) return;
    for (const [k, cell] of scene.cells) if (!scene.visible || scene.visible.has(k)) this.memory.set(k, cell);
  }

  /** Drop every remembered tile (a replay jumping to another step rebuilds the memory). */
  forget() {
    this.memory.clear();
  }

  draw(now) {
    if (!this.scene || this.container.hidden) return; // (the replay hides the view when off)
    const { camera, robot } = this.currentPoses(now);
    if (this.anim && now - this.anim.start >= this.anim.duration) this.anim = null;
    if (camera) {
      this.rig.position.set(camera.pos[0], 0, camera.pos[1]);
      this.rig.rotation.y = camera.yaw;
      if (!this.renderer.xr.isPresenting) {
        this.camera.position.set(0, EYE_HEIGHT, 0);
        this.camera.rotation.set(PITCH, 0, 0);
      }
    }
    if (robot) {
      this.robot.position.set(robot.pos[0], 0, robot.pos[1]);
      this.robot.rotation.y = robot.yaw;
    }
    this.renderer.render(this.world, this.camera);
    this.frames += 1;
    this.adaptResolution(now);
  }

  adaptResolution(now) {
    if (this.renderer.xr.isPresenting) return; // the headset sets its own resolution
    if (!this.rate.start) this.rate = { start: now, frames: 0 };
    this.rate.frames += 1;
    const seconds = (now - this.rate.start) / 1000;
    if (seconds < 1) return;
    const fps = this.rate.frames / seconds;
    this.rate = { start: now, frames: 0 };
    let ratio = this.ratio;
    if (fps < LOW_FPS) ratio = Math.max(MIN_RATIO, ratio * Math.max(0.5, fps / LOW_FPS));
    else if (fps > HIGH_FPS) ratio = Math.min(this.maxRatio, ratio * 1.15);
    if (Math.abs(ratio - this.ratio) < 0.02) return;
    this.ratio = ratio;
    this.renderer.setPixelRatio(ratio);
    this.resize();
  }

  /** Draw right now (tests, screenshots): the latest scene at its final pose. */
  flush() {
    this.anim = null;
    this.draw(performance.now());
  }

  /** What the last scene drew: [{kind: tile|object|robot|held, name, pos: [x, y], remembered}]. */
  drawn() {
    return this.drawnList.map((d) => ({ ...d, pos: [...d.pos] }));
  }

  /**
   * The eyes of the last scene: tile position and yaw the camera stands at (or is easing to,
   * `easing` true meanwhile), horizontal FOV and eye height.
   */
  eyes() {
    const to = this.target?.camera;
    if (!to) return null;
    return { pos: [to.pos[0] - 0.5, to.pos[1] - 0.5], yaw: to.yaw, easing: Boolean(this.anim), hfov: Math.min(this.fovDegrees, MAX_CAMERA_HFOV), height: EYE_HEIGHT, counter: COUNTER_HEIGHT };
  }

  /** Enter immersive VR with a session from navigator.xr (render/xr.js). */
  async useXrSession(session) {
    this.renderer.xr.enabled = true;
    this.camera.position.set(0, 0, 0);
    this.camera.rotation.set(0, 0, 0);
    session.addEventListener("end", () => {
      this.renderer.xr.enabled = false;
      this.resize();
    });
    await this.renderer.xr.setSession(session);
  }

  destroy() {
    this.renderer.setAnimationLoop(null);
    this.resizeObserver.disconnect();
    this.tiles.clear();
    this.kit.dispose();
    this.renderer.dispose();
  }
}
