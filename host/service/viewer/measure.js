// Measuring between picks: the distance of two picked points and the angle of three (at
// the middle one), in world units, shown in #measure.

import { dot, length, sub } from "./camera.js";

const $ = (id) => document.getElementById(id);
const NAMES = ["A", "B", "C"];
const fmt = (v) => "[" + v.map((x) => String(x)).join(", ") + "]";

export const distance = (a, b) => length(sub(a, b));

// The angle ABC in degrees.
export function angle(a, b, c) {
  const u = sub(a, b), v = sub(c, b);
  const cos = dot(u, v) / (length(u) * length(v));
  return (Math.acos(Math.min(1, Math.max(-1, cos))) * 180) / Math.PI;
}

export class Measure {
  constructor() { this.points = []; }

  // Adds a pick's hit (a fourth starts anew); a miss adds nothing.
  add(hit) {
    if (!hit.hit) return false;
    if (this.points.length === 3) this.points = [];
    this.points.push({ point: hit.point, name: hit.object.name });
    return true;
  }

  clear() { this.points = []; }

  show(note) {
    const el = $("measure");
    const p = this.points.map((q) => q.point);
    const lines = this.points.map((q, i) => NAMES[i] + " " + fmt(q.point) + " on " + q.name);
    if (p.length >= 2) lines.push("|AB| = " + distance(p[0], p[1]));
    if (p.length === 3) {
      lines.push("|BC| = " + distance(p[1], p[2]));
      lines.push("angle ABC = " + angle(p[0], p[1], p[2]) + "°");
    }
    if (note) lines.push(note);
    el.textContent = lines.length ? lines.join("\n") : "Measure mode: click two points (distance) or three (angle)";
    el.dataset.points = String(p.length);
    el.dataset.distance = p.length >= 2 ? String(distance(p[0], p[1])) : "";
    el.dataset.angle = p.length === 3 ? String(angle(p[0], p[1], p[2])) : "";
  }
}
