// The vkpick viewer: the frame at the current time (GET /v1/image) that the mouse, touch
// and keys orbit, pan and zoom (PUT /v1/camera), click to pick (POST /v1/pick), hover
// readout, box and lasso selection (POST /v1/select), measuring, the scene chooser and the
// time slider. Everything goes to this page's own origin (api.js).

import { apiJson, send } from "./api.js";
import * as cam from "./camera.js";
import { Measure } from "./measure.js";
import { fetchPicture, highlight } from "./picture.js";
import { initScenes, showAnimation } from "./scenes.js";
import { select, showSelection } from "./select.js";
import { initInput, refreshHover } from "./input.js";

const PROGRESSIVE_MS = 100;    // a full frame slower than this is preceded by a quarter-size one
const PICKED = [255, 213, 79];     // the picked object's tint
const SELECTED = [79, 195, 247];   // the selected objects' tint

const $ = (id) => document.getElementById(id);
const frame = $("frame");
const ctx = frame.getContext("2d", { willReadFrequently: true });
const base = document.createElement("canvas");  // the picture without the overlays
const bctx = base.getContext("2d", { willReadFrequently: true });

export const state = {
  info: null,
  camera: null,      // the camera as the service holds it
  pose: null,        // the static pose the page moved the camera to, else null
  pending: null,     // a camera to PUT before the next frame
  duration: 0,
  time: 0,
  kind: "shaded",
  mode: "navigate",
  playing: false,
  picked: null,      // {pixel, object, point} of the last click
  selection: null,   // the last select answer
  measure: new Measure(),
  overlay: null,     // {rect} or {path}: the region being drawn, or the last selected
  rendering: false,
  wanted: false,
  fullMs: 0,         // how long the last full frame took, request to picture
  fpsTimes: [],
};

function setStatus(text, error) {
  $("status").textContent = text;
  $("status").classList.toggle("error", !!error);
}

// --- the picture ---------------------------------------------------------------------

function tints() {
  const m = new Map();
  if (state.selection) for (const o of state.selection.objects) m.set(o.id, SELECTED);
  if (state.picked && state.picked.object !== null) m.set(state.picked.object, PICKED);
  return m;
}

function drawBase(picture, objects) {
  if (base.width !== frame.width || base.height !== frame.height) {
    base.width = frame.width;
    base.height = frame.height;
  }
  bctx.imageSmoothingEnabled = false;
  bctx.drawImage(picture, 0, 0, base.width, base.height);
  return objects ? highlight(bctx, objects, tints()) : 0;
}

// The picture with the region being drawn and the measured points over it.
export function compose() {
  ctx.drawImage(base, 0, 0);
  ctx.lineWidth = Math.max(1, frame.width / 320);
  const o = state.overlay;
  if (o && o.rect) {
    const [x0, y0, x1, y1] = o.rect;
    ctx.strokeStyle = "#4fc3f7";
    ctx.strokeRect(x0 + 0.5, y0 + 0.5, x1 - x0, y1 - y0);
  } else if (o && o.path && o.path.length > 1) {
    ctx.strokeStyle = "#4fc3f7";
    ctx.beginPath();
    o.path.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
    ctx.closePath();
    ctx.stroke();
  }
  const pose = currentPose();
  const at = state.measure.points.map((q) => pose && cam.project(state.camera, pose, q.point));
  ctx.strokeStyle = ctx.fillStyle = "#ff5252";
  ctx.beginPath();
  at.forEach((p, i) => p && (i && at[i - 1] ? ctx.lineTo(...p) : ctx.moveTo(...p)));
  ctx.stroke();
  for (const p of at) if (p) ctx.fillRect(p[0] - 2, p[1] - 2, 4, 4);
}

// Shows the frame at state.time, after PUTting a camera the page moved to; asked again
// while running, it renders the latest after. `progressive`: a slow frame is preceded by
// a quarter-size one.
export async function render(progressive) {
  if (state.rendering) {
    state.wanted = state.wanted || (progressive ? "progressive" : true);
    return;
  }
  state.rendering = true;
  frame.dataset.busy = "1";
  try {
    do {
      const quick = progressive || state.wanted === "progressive";
      state.wanted = false;
      progressive = false;
      if (state.pending) await putCamera();
      const time = state.time, kind = state.kind;
      if (quick && state.fullMs > PROGRESSIVE_MS) {
        const small = [Math.max(1, Math.round(frame.width / 4)), Math.max(1, Math.round(frame.height / 4))];
        drawBase(await fetchPicture(time, kind, small), null);
        compose();
        frame.dataset.small = String(Number(frame.dataset.small || 0) + 1);
        if (state.wanted || state.pending) continue;
      }
      const started = performance.now();
      const picture = await fetchPicture(time, kind);
      state.fullMs = performance.now() - started;
      const objects = tints().size ? await fetchPicture(time, "objects") : null;
      if (frame.width !== picture.width || frame.height !== picture.height) {
        frame.width = picture.width;
        frame.height = picture.height;
        applyScale();
      }
      frame.dataset.highlight = String(drawBase(picture, objects));
      compose();
      frame.dataset.time = String(time);
      frame.dataset.kind = kind;
      frame.dataset.frameMs = String(Math.round(state.fullMs));
      frame.dataset.frames = String(Number(frame.dataset.frames || 0) + 1);
      countFps();
      setStatus((state.duration ? "t = " + time.toFixed(3) + " s, " : "") + "frame " + Math.round(state.fullMs) + " ms");
    } while (state.wanted || state.pending);
  } catch (e) {
    setStatus(e.message, true);
  } finally {
    state.rendering = false;
    frame.dataset.busy = "0";
  }
  refreshHover();  // the readout of the picture on show
}

function countFps() {
  const now = performance.now();
  state.fpsTimes.push(now);
  while (state.fpsTimes.length && state.fpsTimes[0] < now - 1000) state.fpsTimes.shift();
  if (state.playing) $("fps").textContent = state.fpsTimes.length + " fps";
}

// --- the camera ----------------------------------------------------------------------

// The pose on show: the page's, else the service camera's at the current time (a glTF
// node's camera, which the page cannot follow, starts from the view that frames the scene).
export function currentPose() {
  if (state.pose) return state.pose;
  if (!state.camera) return null;
  return cam.poseAt(state.camera, state.time) || cam.framing(state.camera, state.info.mesh.bounds);
}

// Where orbit and zoom turn: the last picked point, else the scene's centre.
export function pivot() {
  if (state.picked && state.picked.point) return state.picked.point;
  return cam.centre(state.info.mesh.bounds);
}

// Moves the camera to pose: PUT before the next frame, the latest pose winning.
export function moveTo(pose, progressive = true) {
  state.pose = pose;
  state.pending = cam.staticCamera(state.camera, pose);
  state.overlay = null;  // a selected region is of the picture it was drawn on
  if (state.playing) setPlaying(false);
  render(progressive);
}

async function putCamera() {
  const camera = state.pending;
  state.pending = null;
  const answer = await send("PUT", "/v1/camera", { camera });
  showCamera(answer.camera);
  frame.dataset.cameras = String(Number(frame.dataset.cameras || 0) + 1);
}

// The camera the service holds: its panel and the time range (a camera's own duration,
// else a moving scene's, as the service's clock).
function showCamera(camera) {
  state.camera = camera;
  $("camera").value = JSON.stringify(camera, null, 2);
  const mesh = state.info.mesh;
  state.duration = camera.duration !== undefined ? Number(camera.duration) : mesh.moves ? Number(mesh.duration) : 0;
  $("time-box").hidden = !(state.duration > 0);
  $("time").max = String(state.duration);
  setTime(Math.min(state.time, state.duration));
}

export function home() {
  moveTo(cam.framing(state.camera, state.info.mesh.bounds), false);
}

// --- time ----------------------------------------------------------------------------

export function setTime(t) {
  state.time = Math.min(Math.max(t, 0), state.duration);
  $("time").value = String(state.time);
  $("time-value").textContent = state.time.toFixed(3) + " s";
}

export function stepTime(dt) {
  if (!(state.duration > 0)) return;
  setPlaying(false);
  setTime(state.time + dt);
  render();
}

export function setPlaying(on) {
  state.playing = on && state.duration > 0;
  $("play").textContent = state.playing ? "Pause" : "Play";
  if (state.playing) requestAnimationFrame(playLoop);
  else $("fps").textContent = "";
}

// Plays in real time at whatever rate the service sustains: the next frame is asked for
// when the last one is on screen, at the time that has passed meanwhile.
async function playLoop() {
  let last = performance.now();
  while (state.playing) {
    await render();
    const now = performance.now();
    let t = state.time + (now - last) / 1000;
    last = now;
    if (t > state.duration) t = 0;
    setTime(t);
    await new Promise((r) => requestAnimationFrame(r));
  }
}

// --- picking, selecting, measuring ---------------------------------------------------

export async function pick(id, pixel) {
  const body = await send("POST", "/v1/pick", { id, time: state.time, pixels: [pixel] });
  return body.hits[0];
}

// A click: a pick (and in measure mode a measured point).
export async function click(pixel) {
  try {
    const hit = await pick("click", pixel);
    $("pick").textContent = JSON.stringify(hit, null, 2);
    state.picked = { pixel, object: hit.hit ? hit.object.id : null, point: hit.hit ? hit.point : null };
    if (state.mode === "measure") state.measure.show(state.measure.add(hit) ? "" : "(that click hit nothing)");
    render();
  } catch (e) {
    $("pick").textContent = e.message;
  }
}

// A region drawn in select mode: {rect: [..]} or {polygon: [..]}.
export async function selectRegion(region) {
  try {
    state.selection = await select(region, state.time, $("through").checked);
    showSelection(state.selection, SELECTED);
  } catch (e) {
    $("selection").textContent = e.message;
  }
  render();  // the region stays drawn until the next one or Escape
}

export function clearAll() {
  state.overlay = null;
  state.selection = null;
  state.picked = null;
  state.measure.clear();
  state.measure.show();
  showSelection(null);
  $("pick").textContent = "click the picture";
  render();
}

// --- info, scenes and start ----------------------------------------------------------

async function loadInfo() {
  const info = await apiJson("/v1/info");
  state.info = info;
  state.pose = null;
  $("mesh").textContent = JSON.stringify({ mesh: info.mesh, device: info.device, version: info.version }, null, 2);
  showCamera(info.camera);
  showAnimation(info);
  frame.width = info.camera.width;
  frame.height = info.camera.height;
  applyScale();
  return info;
}

// The picture's CSS width: its pixels times the scale, or "fit": as wide as the stage and
// at most FIT_HEIGHT of the window high.
const FIT_HEIGHT = 0.72;
function applyScale() {
  const s = $("scale").value;
  const fit = Math.min($("stage").clientWidth, (window.innerHeight * FIT_HEIGHT * frame.width) / frame.height);
  frame.style.width = (s === "fit" ? Math.floor(fit) : frame.width * Number(s)) + "px";
}
$("scale").addEventListener("change", applyScale);
window.addEventListener("resize", applyScale);
$("kind").addEventListener("change", () => {
  state.kind = $("kind").value;
  render();
});
$("mode").addEventListener("change", () => {
  state.mode = $("mode").value;
  frame.dataset.mode = state.mode;
  if (state.mode === "measure") state.measure.show();
});
$("time").addEventListener("input", () => {
  setTime(Number($("time").value));
  render();
});
$("play").addEventListener("click", () => setPlaying(!state.playing));
$("home").addEventListener("click", home);
$("clear").addEventListener("click", clearAll);

$("apply").addEventListener("click", async () => {
  const status = $("camera-status");
  let camera;
  try {
    camera = JSON.parse($("camera").value);
  } catch (e) {
    status.textContent = "not JSON: " + e.message;
    status.classList.add("error");
    return;
  }
  try {
    await send("PUT", "/v1/camera", { camera });
    setPlaying(false);
    // "applied" only once the page shows the new camera (its slider, its size), so whatever
    // waits on the word sees the page it describes.
    await loadInfo();
    status.textContent = "applied";
    status.classList.remove("error");
    render();
  } catch (e) {
    status.textContent = e.message;
    status.classList.add("error");
  }
});

// A scene loaded from the chooser: its info, the view that frames it, nothing picked.
async function sceneLoaded() {
  setPlaying(false);
  const info = await loadInfo();
  state.picked = state.selection = null;
  state.measure.clear();
  state.measure.show();
  showSelection(null);
  frame.dataset.meshHash = info.mesh_hash;
  home();
}

async function start() {
  try {
    const info = await loadInfo();
    frame.dataset.meshHash = info.mesh_hash;
    initInput();
    frame.dataset.mode = state.mode;
    state.measure.show();
    showSelection(null);
    await initScenes(info, sceneLoaded);
    await render();
    document.body.dataset.ready = "1";
  } catch (e) {
    setStatus(e.message, true);
  }
}
start();
