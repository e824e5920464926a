// Box and lasso selection: the region drawn on the picture, sent as POST /v1/select
// (a rect of whole pixels, or a polygon in pixel coordinates), and the answer listed in
// #selection.

import { send } from "./api.js";

const $ = (id) => document.getElementById(id);
const MAX_LASSO = 256;  // polygon vertices sent (every vertex counts against --max-rays)

// The rect [x0, y0, x1, y1] of the pixels between two viewport positions, inclusive.
export function boxRect(a, b) {
  const px = (v) => Math.floor(v);
  return [px(Math.min(a[0], b[0])), px(Math.min(a[1], b[1])), px(Math.max(a[0], b[0])), px(Math.max(a[1], b[1]))];
}

// A lasso's path thinned to at most MAX_LASSO vertices.
export function lassoPolygon(path) {
  if (path.length <= MAX_LASSO) return path;
  const step = path.length / MAX_LASSO;
  return Array.from({ length: MAX_LASSO }, (_, i) => path[Math.floor(i * step)]);
}

export async function select(region, time, through) {
  const body = Object.assign({ id: "select", time }, region);
  if (through) body.through = true;
  return send("POST", "/v1/select", body);
}

// Lists the answer's objects with their pixel counts; `tint` marks each as the picture does.
export function showSelection(answer, tint) {
  const box = $("selection");
  box.replaceChildren();
  if (!answer) {
    box.textContent = "drag a box or a lasso (Select mode)";
    return;
  }
  const head = document.createElement("p");
  head.textContent = answer.pixels + " pixels, " + answer.background + " background, " +
    answer.objects.length + " objects, " + answer.triangles.length + " triangles" +
    (answer.through ? " (select-through, " + answer.truncated + " pixels truncated)" : "");
  const list = document.createElement("ul");
  for (const o of answer.objects) {
    const li = document.createElement("li");
    li.dataset.id = String(o.id);
    li.dataset.pixels = String(o.pixels);
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    swatch.style.background = "rgb(" + tint.join(",") + ")";
    li.append(swatch, o.name + " (object " + o.id + "): " + o.pixels + " px");
    list.append(li);
  }
  box.append(head, list);
}
