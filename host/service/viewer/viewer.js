// The vkpick viewer: the frame at the current time (GET /v1/image), click to pick
// (POST /v1/pick), time slider and play/pause, hover, the mesh and camera panels
// (GET /v1/info, PUT /v1/camera). Everything goes to this page's own origin; with a
// --token service the page asks for the token once and sends it as "Authorization: Bearer".
"use strict";

const STEP = 1 / 30;  // what the arrow keys move: one frame at 30 fps
const HOVER_MS = 50;  // at most one hover pick in flight, and at most one per this long

const $ = (id) => document.getElementById(id);
const frame = $("frame");
const ctx = frame.getContext("2d", { willReadFrequently: true });

const state = {
  token: sessionStorage.getItem("vkpick-token") || "",
  info: null,
  camera: null,      // the camera as the service holds it
  duration: 0,
  isStatic: true,
  time: 0,
  kind: "shaded",
  playing: false,
  picked: null,      // {pixel, object id} of the last click
  bitmap: null,      // the picture on show
  shownKey: "",
  rendering: false,
  wanted: null,      // a render asked for while one was running
  fpsTimes: [],
  hoverBusy: false,
  hoverLast: 0,
  hoverNext: null,
};

class ApiError extends Error {
  constructor(status, body) {
    const e = body && body.error ? body.error : { code: String(status), message: "HTTP " + status };
    super(e.code + ": " + e.message);
    this.status = status;
    this.code = e.code;
  }
}

function setStatus(text, error) {
  const s = $("status");
  s.textContent = text;
  s.classList.toggle("error", !!error);
}

let tokenWaiters = [];
function askToken(message) {
  $("token-form").hidden = false;
  $("token-error").textContent = message || "";
  $("token").focus();
  return new Promise((resolve) => tokenWaiters.push(resolve));
}
$("token-form").addEventListener("submit", (ev) => {
  ev.preventDefault();
  state.token = $("token").value;
  sessionStorage.setItem("vkpick-token", state.token);
  $("token-form").hidden = true;
  const waiters = tokenWaiters;
  tokenWaiters = [];
  waiters.forEach((w) => w());
});

// fetch() to the service, with the token when there is one; a 401 asks for it and retries.
async function api(path, options = {}) {
  for (;;) {
    const headers = Object.assign({}, options.headers || {});
    if (state.token) headers["Authorization"] = "Bearer " + state.token;
    const res = await fetch(path, Object.assign({}, options, { headers }));
    if (res.status === 401) {
      await askToken(state.token ? "that token was refused" : "");
      continue;
    }
    if (!res.ok) {
      let body = null;
      try { body = await res.json(); } catch (e) { /* not JSON */ }
      throw new ApiError(res.status, body);
    }
    return res;
  }
}

async function apiJson(path, options) {
  return (await api(path, options)).json();
}

// --- the picture ---------------------------------------------------------------------

// vkpick's false colour (host/frames/false_color.cpp): SplitMix64 of (family << 32 | id)
// spread over [48, 255] per channel. The objects picture draws object k in
// idColor(OBJECT, k), which is how the picked object is found in it.
const OBJECT = 0x6f62n;
const M64 = (1n << 64n) - 1n;
function idColor(family, id) {
  let z = (((family << 32n) | BigInt(id)) + 0x9e3779b97f4a7c15n) & M64;
  z = ((z ^ (z >> 30n)) * 0xbf58476d1ce4e5b9n) & M64;
  z = ((z ^ (z >> 27n)) * 0x94d049bb133111ebn) & M64;
  z ^= z >> 31n;
  const c = [];
  for (let i = 0; i < 3; i++) c.push(48 + Math.floor((Number((z >> BigInt(16 * i)) & 0xffn) * 207) / 255));
  return c;
}

async function fetchPicture(time, kind) {
  const res = await api("/v1/image?time=" + encodeURIComponent(String(time)) + "&kind=" + kind);
  return createImageBitmap(await res.blob());
}

// Tints the picked object and outlines it, from the objects picture of the same frame.
function drawHighlight(objects, objectId) {
  const w = frame.width, h = frame.height;
  const off = new OffscreenCanvas(w, h);
  const octx = off.getContext("2d", { willReadFrequently: true });
  octx.drawImage(objects, 0, 0);
  const src = octx.getImageData(0, 0, w, h).data;
  const [r, g, b] = idColor(OBJECT, objectId);
  const mask = new Uint8Array(w * h);
  for (let i = 0, p = 0; i < mask.length; i++, p += 4)
    mask[i] = src[p] === r && src[p + 1] === g && src[p + 2] === b ? 1 : 0;
  const img = ctx.getImageData(0, 0, w, h);
  const d = img.data;
  let count = 0;
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const i = y * w + x;
      if (!mask[i]) continue;
      count++;
      const edge = x === 0 || y === 0 || x === w - 1 || y === h - 1 ||
        !mask[i - 1] || !mask[i + 1] || !mask[i - w] || !mask[i + w];
      const p = 4 * i;
      if (edge) {
        d[p] = 255; d[p + 1] = 213; d[p + 2] = 79;
      } else {
        d[p] = (d[p] + 255) >> 1; d[p + 1] = (d[p + 1] + 213) >> 1; d[p + 2] = (d[p + 2] + 79) >> 1;
      }
    }
  }
  ctx.putImageData(img, 0, 0);
  return count;
}

// Shows the frame at state.time; asked again while running, it renders the latest after.
async function render() {
  if (state.rendering) {
    state.wanted = true;
    return;
  }
  state.rendering = true;
  try {
    do {
      state.wanted = false;
      const time = state.time, kind = state.kind;
      const picture = await fetchPicture(time, kind);
      const picked = state.picked;
      const objects = picked && picked.object !== null ? await fetchPicture(time, "objects") : null;
      if (frame.width !== picture.width || frame.height !== picture.height) {
        frame.width = picture.width;
        frame.height = picture.height;
      }
      ctx.drawImage(picture, 0, 0);
      let highlighted = 0;
      if (objects) highlighted = drawHighlight(objects, picked.object);
      frame.dataset.time = String(time);
      frame.dataset.kind = kind;
      frame.dataset.highlight = String(highlighted);
      frame.dataset.frames = String(Number(frame.dataset.frames || 0) + 1);
      countFps();
      setStatus(state.isStatic ? "static camera" : "t = " + time.toFixed(3) + " s");
    } while (state.wanted);
  } catch (e) {
    setStatus(e.message, true);
  } finally {
    state.rendering = false;
  }
}

function countFps() {
  const now = performance.now();
  state.fpsTimes.push(now);
  while (state.fpsTimes.length && state.fpsTimes[0] < now - 1000) state.fpsTimes.shift();
  if (state.playing) $("fps").textContent = state.fpsTimes.length + " fps";
}

// --- time ----------------------------------------------------------------------------

function setTime(t) {
  state.time = Math.min(Math.max(t, 0), state.duration);
  $("time").value = String(state.time);
  $("time-value").textContent = state.time.toFixed(3) + " s";
}

$("time").addEventListener("input", () => {
  setTime(Number($("time").value));
  render();
});

function setPlaying(on) {
  state.playing = on && !state.isStatic;
  $("play").textContent = state.playing ? "Pause" : "Play";
  if (state.playing) requestAnimationFrame(playLoop);
  else $("fps").textContent = "";
}
$("play").addEventListener("click", () => setPlaying(!state.playing));

// Plays in real time at whatever rate the service sustains: the next frame is asked for
// when the last one is on screen, at the time that has passed meanwhile.
let lastTick = null;
async function playLoop() {
  lastTick = performance.now();
  while (state.playing) {
    await render();
    const now = performance.now();
    let t = state.time + (now - lastTick) / 1000;
    lastTick = now;
    if (t > state.duration) t = 0;
    setTime(t);
    await new Promise((r) => requestAnimationFrame(r));
  }
}

document.addEventListener("keydown", (ev) => {
  if (ev.target instanceof HTMLInputElement && ev.target.type !== "range") return;
  if (ev.target instanceof HTMLTextAreaElement || ev.target instanceof HTMLSelectElement) return;
  if (ev.key === " ") {
    ev.preventDefault();
    setPlaying(!state.playing);
  } else if ((ev.key === "ArrowRight" || ev.key === "ArrowLeft") && !state.isStatic) {
    ev.preventDefault();
    setPlaying(false);
    setTime(state.time + (ev.key === "ArrowRight" ? STEP : -STEP));
    render();
  }
});

// --- picking -------------------------------------------------------------------------

// The viewport pixel under a mouse event: CSS pixels of the (maybe scaled) canvas mapped
// to its width x height.
function pixelAt(ev) {
  const r = frame.getBoundingClientRect();
  const x = Math.floor(((ev.clientX - r.left) * frame.width) / r.width);
  const y = Math.floor(((ev.clientY - r.top) * frame.height) / r.height);
  return [Math.min(Math.max(x, 0), frame.width - 1), Math.min(Math.max(y, 0), frame.height - 1)];
}

async function pick(id, pixel) {
  const body = await apiJson("/v1/pick", {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ id, time: state.time, pixels: [pixel] }),
  });
  return body.hits[0];
}

// A click is a press and release without a drag. Pointer events carry the cursor's
// fractional CSS position (a click event's is rounded to whole CSS pixels, which on a page
// laid out at fractions of a pixel can name the neighbouring viewport pixel).
let pressed = null;
frame.addEventListener("pointerdown", (ev) => {
  if (ev.button === 0) pressed = [ev.clientX, ev.clientY];
});
frame.addEventListener("pointerup", async (ev) => {
  if (ev.button !== 0 || !pressed) return;
  const moved = Math.hypot(ev.clientX - pressed[0], ev.clientY - pressed[1]);
  pressed = null;
  if (moved > 4) return;
  const pixel = pixelAt(ev);
  try {
    const hit = await pick("click", pixel);
    $("pick").textContent = JSON.stringify(hit, null, 2);
    state.picked = { pixel, object: hit.hit ? hit.object.id : null };
    render();
  } catch (e) {
    $("pick").textContent = e.message;
  }
});

frame.addEventListener("pointermove", (ev) => {
  state.hoverNext = pixelAt(ev);
  hover();
});
frame.addEventListener("pointerleave", () => {
  state.hoverNext = null;
  $("hover").textContent = "\u00a0";
});

async function hover() {
  if (state.hoverBusy || !state.hoverNext) return;
  const wait = state.hoverLast + HOVER_MS - performance.now();
  if (wait > 0) {
    state.hoverBusy = true;
    setTimeout(() => { state.hoverBusy = false; hover(); }, wait);
    return;
  }
  const pixel = state.hoverNext;
  state.hoverNext = null;
  state.hoverBusy = true;
  state.hoverLast = performance.now();
  try {
    const hit = await pick("hover", pixel);
    $("hover").textContent = "(" + pixel.join(", ") + ") " +
      (hit.hit ? hit.object.name + " (object " + hit.object.id + "), triangle " + hit.triangle : "nothing");
  } catch (e) {
    $("hover").textContent = e.message;
  } finally {
    state.hoverBusy = false;
  }
  if (state.hoverNext) hover();
}

// --- scale ---------------------------------------------------------------------------

function applyScale() {
  const s = $("scale").value;
  frame.classList.toggle("fit", s === "fit");
  frame.style.width = s === "fit" ? "" : frame.width * Number(s) + "px";
}
$("scale").addEventListener("change", applyScale);
$("kind").addEventListener("change", () => {
  state.kind = $("kind").value;
  render();
});

// --- info and camera -----------------------------------------------------------------

async function loadInfo() {
  const info = await apiJson("/v1/info");
  state.info = info;
  state.camera = info.camera;
  $("mesh").textContent = JSON.stringify({ mesh: info.mesh, device: info.device, version: info.version }, null, 2);
  $("camera").value = JSON.stringify(info.camera, null, 2);
  // A static camera is given as eye / at (docs/conventions.md): the same picture at every time.
  state.isStatic = info.camera.eye !== undefined;
  state.duration = state.isStatic ? 0 : Number(info.camera.duration);
  $("time-box").hidden = state.isStatic;
  $("time").max = String(state.duration);
  setTime(Math.min(state.time, state.duration));
  frame.width = info.camera.width;
  frame.height = info.camera.height;
  applyScale();
}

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
    await apiJson("/v1/camera", {
      method: "PUT",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ camera }),
    });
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

async function start() {
  try {
    await loadInfo();
    await render();
    document.body.dataset.ready = "1";
  } catch (e) {
    setStatus(e.message, true);
  }
}
start();
