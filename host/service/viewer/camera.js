// Camera math of the viewer (docs/conventions.md, "Camera animation" and "Projection and
// viewport"): the pose of a camera file at a time, orbit, pan and zoom of a pose about a
// pivot, the pose that frames a box, and the camera file of a pose.

export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const length = (a) => Math.sqrt(dot(a, a));
export const unit = (a) => scale(a, 1 / length(a));
const lerp = (a, b, l) => add(scale(a, 1 - l), scale(b, l));

// {eye, at, up} of a camera file at time t; null for a camera of a glTF node, whose pose
// the page cannot compute.
export function poseAt(camera, t) {
  const up = camera.up || [0, 1, 0];
  if (camera.eye) return { eye: camera.eye, at: camera.at, up };
  if (!camera.o0) return null;
  const l = Math.min(Math.max(t / camera.duration, 0), 1);
  return { eye: lerp(camera.o0, camera.o1, l), at: lerp(camera.a0, camera.a1, l), up };
}

// tan of half the vertical field of view.
function tanHalfFovy(camera) {
  if (camera.frustum) return (camera.frustum.t - camera.frustum.b) / 2 / camera.frustum.n;
  return Math.tan((camera.fovy_deg * Math.PI) / 360);
}

// The camera's right and true up directions at a pose.
function frame(pose) {
  const z = unit(sub(pose.eye, pose.at));
  const x = unit(cross(pose.up, z));
  return { x, y: cross(z, x), z };
}

// p rotated by angle a (radians) about the unit axis k through the origin (Rodrigues).
function rotate(p, k, a) {
  const c = Math.cos(a), s = Math.sin(a);
  return add(add(scale(p, c), scale(cross(k, p), s)), scale(k, dot(k, p) * (1 - c)));
}

// Eye and look-at turned about the pivot: yaw about the up vector, pitch about the
// camera's right axis, the pitch held short of looking along up (a degenerate camera).
export function orbit(pose, pivot, yaw, pitch) {
  const up = unit(pose.up);
  const turn = (p, k, a) => add(pivot, rotate(sub(p, pivot), k, a));
  let eye = turn(pose.eye, up, yaw), at = turn(pose.at, up, yaw);
  const right = frame({ eye, at, up }).x;
  const eye2 = turn(eye, right, pitch), at2 = turn(at, right, pitch);
  const view = unit(sub(at2, eye2));
  if (Math.abs(dot(view, up)) < 0.995 && dot(frame({ eye: eye2, at: at2, up }).x, right) > 0) {
    eye = eye2;
    at = at2;
  }
  return { eye, at, up: pose.up };
}

// Eye and look-at moved across the view by (dx, dy) viewport pixels, so that a point at the
// pivot's depth follows the cursor.
export function pan(pose, camera, pivot, dx, dy) {
  const f = frame(pose);
  const depth = Math.max(Math.abs(dot(sub(pose.eye, pivot), f.z)), 1e-6);
  const perPixel = (2 * depth * tanHalfFovy(camera)) / camera.height;
  const move = add(scale(f.x, -dx * perPixel), scale(f.y, dy * perPixel));
  return { eye: add(pose.eye, move), at: add(pose.at, move), up: pose.up };
}

// Eye and look-at scaled about the pivot by factor (< 1 closer): the pivot stays where
// it is in the picture. The eye keeps at least the near plane's distance from the pivot.
export function zoom(pose, camera, pivot, factor) {
  const near = camera.frustum ? camera.frustum.n : camera.near;
  const d = length(sub(pose.eye, pivot));
  if (d * factor < near * 1.5 && factor < 1) factor = Math.min(1, (near * 1.5) / d);
  const s = (p) => add(pivot, scale(sub(p, pivot), factor));
  return { eye: s(pose.eye), at: s(pose.at), up: pose.up };
}

// The centre of a box {min, max}.
export const centre = (b) => scale(add(b.min, b.max), 0.5);

// The static camera file of a pose, with the projection and viewport of `camera`.
export function staticCamera(camera, pose) {
  const c = { eye: pose.eye, at: pose.at, up: pose.up, width: camera.width, height: camera.height };
  if (camera.frustum) c.frustum = camera.frustum;
  else Object.assign(c, { fovy_deg: camera.fovy_deg, near: camera.near, far: camera.far });
  return c;
}

// The view of the box's bounding sphere that a mesh's default camera has (docs/conventions.md,
// "Default camera"), at `camera`'s viewport.
export function framing(camera, bounds) {
  const c = centre(bounds);
  const diag = length(sub(bounds.max, bounds.min)) / 2;
  const r = Math.max(diag, 1e-4 * Math.max(1, ...c.map(Math.abs)));
  return { eye: add(c, [0, 0, 2 * r]), at: c, up: [0, 1, 0], width: camera.width, height: camera.height,
           fovy_deg: 60, near: r / 2, far: 6 * r };
}

// The viewport position [x, y] (in pixels, fractional) of a world point, or null behind the eye.
export function project(camera, pose, p) {
  const f = frame(pose);
  const v = sub(p, pose.eye);
  const depth = -dot(v, f.z);
  if (!(depth > 0)) return null;
  let fr = camera.frustum;
  if (!fr) {
    const t = tanHalfFovy(camera), r = (t * camera.width) / camera.height;
    fr = { l: -r, r, b: -t, t, n: 1 };
  }
  const xn = (dot(v, f.x) / depth) * fr.n, yn = (dot(v, f.y) / depth) * fr.n;
  return [((xn - fr.l) / (fr.r - fr.l)) * camera.width, ((fr.t - yn) / (fr.t - fr.b)) * camera.height];
}
