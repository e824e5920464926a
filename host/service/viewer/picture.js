// The pictures of GET /v1/image and the highlight of objects in them.

import { api } from "./api.js";

// vkpick's false colour (host/frames/false_color.cpp): SplitMix64 of (family << 32 | id)
// spread over [48, 255] per channel. The objects picture draws object k in
// idColor(OBJECT, k), which is how an object is found in it.
const OBJECT = 0x6f62n;
const M64 = (1n << 64n) - 1n;
export function idColor(family, id) {
  let z = (((family << 32n) | BigInt(id)) + 0x9e3779b97f4a7c15n) & M64;
  z = ((z ^ (z >> 30n)) * 0xbf58476d1ce4e5b9n) & M64;
  z = ((z ^ (z >> 27n)) * 0x94d049bb133111ebn) & M64;
  z ^= z >> 31n;
  const c = [];
  for (let i = 0; i < 3; i++) c.push(48 + Math.floor((Number((z >> BigInt(16 * i)) & 0xffn) * 207) / 255));
  return c;
}
export const objectColor = (id) => idColor(OBJECT, id);

// The picture at time t, of the camera's viewport or of size [w, h].
export async function fetchPicture(time, kind, size) {
  let q = "/v1/image?time=" + encodeURIComponent(String(time)) + "&kind=" + kind;
  if (size) q += "&width=" + size[0] + "&height=" + size[1];
  const res = await api(q);
  return createImageBitmap(await res.blob());
}

// Tints the objects of `colors` (a Map from object id to [r, g, b] tint) and outlines each,
// found in `objects` (the objects picture of the frame on ctx). Returns the pixels tinted.
export function highlight(ctx, objects, colors) {
  const w = ctx.canvas.width, h = ctx.canvas.height;
  const off = new OffscreenCanvas(w, h);
  const octx = off.getContext("2d", { willReadFrequently: true });
  octx.drawImage(objects, 0, 0, w, h);
  const src = octx.getImageData(0, 0, w, h).data;
  const byKey = new Map();
  for (const [id, tint] of colors) {
    const [r, g, b] = objectColor(id);
    byKey.set((r << 16) | (g << 8) | b, tint);
  }
  const tints = new Array(w * h);
  for (let i = 0, p = 0; i < tints.length; i++, p += 4) tints[i] = byKey.get((src[p] << 16) | (src[p + 1] << 8) | src[p + 2]);
  const img = ctx.getImageData(0, 0, w, h);
  const d = img.data;
  let count = 0;
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const i = y * w + x, tint = tints[i];
      if (!tint) continue;
      count++;
      const edge = x === 0 || y === 0 || x === w - 1 || y === h - 1 ||
        tints[i - 1] !== tint || tints[i + 1] !== tint || tints[i - w] !== tint || tints[i + w] !== tint;
      const p = 4 * i;
      for (let c = 0; c < 3; c++) d[p + c] = edge ? tint[c] : (d[p + c] + tint[c]) >> 1;
    }
  }
  ctx.putImageData(img, 0, 0);
  return count;
}
