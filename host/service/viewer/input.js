// Mouse, touch and keys on the picture (pointer events cover mouse, pen and touch):
// navigate mode drags orbit (right button, shift or two fingers: pan; wheel or pinch:
// zoom), select mode drags a box (shift: a lasso), lasso mode drags a lasso, a click picks
// (measure mode: and measures); hovering reads out the pick under the cursor.

import * as cam from "./camera.js";
import { boxRect, lassoPolygon } from "./select.js";
import { clearAll, click, compose, currentPose, home, moveTo, pick, pivot, render, selectRegion, setPlaying, state,
         stepTime } from "./viewer.js";

const $ = (id) => document.getElementById(id);
const frame = $("frame");
const STEP = 1 / 30;               // a frame at 30 fps: what , and . (and arrows on the slider) move
const CLICK_PX = 4;                // a press that moves less than this (CSS pixels) is a click
const KEY_TURN = Math.PI / 36;     // 5 degrees an arrow key
const KEY_ZOOM = 0.8;
const WHEEL_ZOOM = 0.0015;         // zoom factor exp(deltaY * this)

// The viewport position (fractional pixels) under a pointer event: CSS pixels of the (maybe
// scaled) canvas mapped to its width x height.
function viewportAt(ev) {
  const r = frame.getBoundingClientRect();
  return [((ev.clientX - r.left) * frame.width) / r.width, ((ev.clientY - r.top) * frame.height) / r.height];
}
// The viewport pixel under a pointer event.
function pixelAt(ev) {
  const [x, y] = viewportAt(ev);
  return [Math.min(Math.max(Math.floor(x), 0), frame.width - 1), Math.min(Math.max(Math.floor(y), 0), frame.height - 1)];
}
const cssPerPixel = () => frame.getBoundingClientRect().width / frame.width;

const pointers = new Map();  // pointerId -> [clientX, clientY]
let gesture = null;

function startGesture(ev) {
  const lasso = state.mode === "lasso" || (state.mode === "select" && ev.shiftKey);
  let kind = "orbit";
  if (state.mode === "select" || state.mode === "lasso") kind = lasso ? "lasso" : "box";
  else if (ev.button === 2 || ev.shiftKey || ev.ctrlKey) kind = "pan";
  gesture = { kind, start: [ev.clientX, ev.clientY], last: [ev.clientX, ev.clientY], moved: false,
              from: viewportAt(ev), pixel: pixelAt(ev), path: [viewportAt(ev)], pivot: pivot() };
  if (kind === "box" || kind === "lasso") state.overlay = null;
}

function pinchState() {
  const [a, b] = [...pointers.values()];
  return { mid: [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2], dist: Math.hypot(a[0] - b[0], a[1] - b[1]) };
}

frame.addEventListener("pointerdown", (ev) => {
  if (ev.pointerType === "mouse" && ev.button !== 0 && ev.button !== 2) return;
  frame.setPointerCapture(ev.pointerId);
  pointers.set(ev.pointerId, [ev.clientX, ev.clientY]);
  if (pointers.size === 2 && state.mode === "navigate") {
    gesture = Object.assign({ kind: "pinch", moved: true, pivot: pivot() }, pinchState());
  } else if (pointers.size === 1) {
    startGesture(ev);
  }
});

frame.addEventListener("pointermove", (ev) => {
  if (!pointers.has(ev.pointerId)) {
    hoverAt(pixelAt(ev));
    return;
  }
  pointers.set(ev.pointerId, [ev.clientX, ev.clientY]);
  const g = gesture;
  if (!g) return;
  if (g.kind === "pinch") {
    if (pointers.size !== 2) return;
    const now = pinchState();
    let pose = cam.zoom(currentPose(), state.camera, g.pivot, g.dist / Math.max(now.dist, 1));
    const k = 1 / cssPerPixel();
    pose = cam.pan(pose, state.camera, g.pivot, (now.mid[0] - g.mid[0]) * k, (now.mid[1] - g.mid[1]) * k);
    Object.assign(g, now);
    moveTo(pose);
    return;
  }
  if (!g.moved && Math.hypot(ev.clientX - g.start[0], ev.clientY - g.start[1]) < CLICK_PX) return;
  g.moved = true;
  const dx = ev.clientX - g.last[0], dy = ev.clientY - g.last[1];
  g.last = [ev.clientX, ev.clientY];
  const r = frame.getBoundingClientRect();
  if (g.kind === "orbit") {
    moveTo(cam.orbit(currentPose(), g.pivot, (-dx / r.width) * Math.PI, (-dy / r.height) * Math.PI));
  } else if (g.kind === "pan") {
    const k = 1 / cssPerPixel();
    moveTo(cam.pan(currentPose(), state.camera, g.pivot, dx * k, dy * k));
  } else if (g.kind === "box") {
    state.overlay = { rect: boxRect(g.from, viewportAt(ev)) };
    compose();
  } else {
    const p = viewportAt(ev), q = g.path[g.path.length - 1];
    if (Math.hypot(p[0] - q[0], p[1] - q[1]) * cssPerPixel() >= 3) g.path.push(p);
    state.overlay = { path: g.path };
    compose();
  }
});

function endPointer(ev, cancelled) {
  if (!pointers.delete(ev.pointerId)) return;
  const g = gesture;
  if (pointers.size > 0) {
    if (g && g.kind === "pinch") gesture = null;  // the finger left on the picture does nothing more
    return;
  }
  gesture = null;
  if (!g || cancelled) {
    if (g && (g.kind === "box" || g.kind === "lasso")) state.overlay = null;
    compose();
    return;
  }
  if (!g.moved) {
    if (ev.button === 0 || ev.pointerType !== "mouse") click(g.pixel);
  } else if (g.kind === "box") {
    selectRegion({ rect: boxRect(g.from, viewportAt(ev)) });
  } else if (g.kind === "lasso") {
    g.path.push(viewportAt(ev));
    if (g.path.length >= 3) selectRegion({ polygon: lassoPolygon(g.path) });
  } else {
    render();  // the full frame of where the drag ended
  }
}
frame.addEventListener("pointerup", (ev) => endPointer(ev, false));
frame.addEventListener("pointercancel", (ev) => endPointer(ev, true));
frame.addEventListener("contextmenu", (ev) => ev.preventDefault());
frame.addEventListener("wheel", (ev) => {
  ev.preventDefault();
  moveTo(cam.zoom(currentPose(), state.camera, pivot(), Math.exp(ev.deltaY * WHEEL_ZOOM)));
}, { passive: false });
frame.addEventListener("pointerleave", () => {
  hover.next = hover.last = null;
  $("hover").textContent = "\u00a0";
});

// --- hover: one pick in flight, the latest position wins -----------------------------

const hover = { busy: false, next: null, last: null };

// Asks again for the pixel last read out (the picture under it changed), while the cursor
// is still on the picture.
export function refreshHover() {
  if (hover.last && !gesture && frame.matches(":hover")) hoverAt(hover.last);
}

function hoverAt(pixel) {
  hover.next = pixel;
  if (!hover.busy) hoverLoop();
}

async function hoverLoop() {
  hover.busy = true;
  try {
    while (hover.next) {
      const pixel = hover.next;
      hover.next = null;
      hover.last = pixel;
      try {
        const hit = await pick("hover", pixel);
        const el = $("hover");
        el.dataset.pixel = pixel.join(",");
        el.textContent = "(" + pixel.join(", ") + ") " + (hit.hit
          ? hit.object.name + " (object " + hit.object.id + "), triangle " + hit.triangle +
            ", t = " + hit.t + ", point [" + hit.point.join(", ") + "]"
          : "nothing");
      } catch (e) {
        $("hover").textContent = e.message;
      }
    }
  } finally {
    hover.busy = false;
  }
}

// --- keys ----------------------------------------------------------------------------

function onKey(ev) {
  const t = ev.target;
  if (t instanceof HTMLTextAreaElement || t instanceof HTMLSelectElement) return;
  if (t instanceof HTMLInputElement && t.type !== "range" && (t.type !== "checkbox" || ev.key === " ")) return;
  if (t instanceof HTMLButtonElement && (ev.key === " " || ev.key === "Enter")) return;
  const onSlider = t === $("time");
  const arrows = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
  let done = true;
  if (ev.key === " ") setPlaying(!state.playing);
  else if (onSlider && (ev.key === "ArrowLeft" || ev.key === "ArrowRight")) stepTime(ev.key === "ArrowRight" ? STEP : -STEP);
  else if (ev.key === "," || ev.key === ".") stepTime(ev.key === "." ? STEP : -STEP);
  else if (arrows[ev.key] && !onSlider) {
    const [x, y] = arrows[ev.key];
    const pose = currentPose();
    if (ev.shiftKey) moveTo(cam.pan(pose, state.camera, pivot(), x * 10, y * 10), false);
    else moveTo(cam.orbit(pose, pivot(), -x * KEY_TURN, -y * KEY_TURN), false);
  } else if (ev.key === "+" || ev.key === "=") moveTo(cam.zoom(currentPose(), state.camera, pivot(), KEY_ZOOM), false);
  else if (ev.key === "-" || ev.key === "_") moveTo(cam.zoom(currentPose(), state.camera, pivot(), 1 / KEY_ZOOM), false);
  else if (ev.key === "Escape") clearAll();
  else if (ev.key === "Home") home();
  else done = false;
  if (done) ev.preventDefault();
}

export function initInput() {
  document.addEventListener("keydown", onKey);
}
