// The scene chooser #scene (the mesh files under --scene-root, GET /v1/scenes, loaded with
// PUT /v1/scene) and the animation panel #animation (what info says the scene plays).

import { apiJson, hasToken, send } from "./api.js";

const $ = (id) => document.getElementById(id);

function option(value, text) {
  const o = document.createElement("option");
  o.value = value;
  o.textContent = text;
  return o;
}

// Fills the chooser from the service; `onLoad(answer)` runs after a scene is loaded.
export async function initScenes(info, onLoad) {
  const chooser = $("scene"), note = $("scene-note");
  chooser.replaceChildren();
  if (!info.scene_root) {
    chooser.append(option("", info.mesh.source));
    chooser.disabled = true;
    note.textContent = "start vkpick serve with --scene-root (and --token) to choose scenes";
    return;
  }
  const listing = await apiJson("/v1/scenes");
  const root = info.scene_root.replace(/\/+$/, "") + "/";
  const current = info.mesh.source.startsWith(root) ? info.mesh.source.slice(root.length) : null;
  if (current === null || !listing.scenes.includes(current)) chooser.append(option("", info.mesh.source));
  for (const s of listing.scenes) chooser.append(option(s, s));
  chooser.value = current !== null && listing.scenes.includes(current) ? current : "";
  chooser.disabled = false;
  note.textContent = (listing.truncated ? "(the first " + listing.scenes.length + " files) " : "") +
    (hasToken() ? "" : "loading a scene needs the service to run with --token");
  chooser.onchange = async () => {
    if (!chooser.value) return;
    note.textContent = "loading " + chooser.value + "…";
    try {
      const answer = await send("PUT", "/v1/scene", { mesh: chooser.value });
      note.textContent = "loaded " + chooser.value;
      await onLoad(answer);
    } catch (e) {
      note.textContent = e.message;
    }
  };
}

// The animation the scene plays among the file's (a service plays what --animation chose:
// one, or "all" of them together).
export function showAnimation(info) {
  const sel = $("animation"), note = $("animation-note");
  const list = info.mesh.animations || [];
  sel.replaceChildren();
  if (!list.length) sel.append(option("", info.mesh.moves ? "(moving)" : "none"));
  for (const a of list) sel.append(option(String(a.index), (a.name || "#" + a.index) + " (" + a.duration + " s)"));
  if (info.mesh.animation === "all") sel.append(option("all", "all " + list.length + " together"));
  if (info.mesh.animation !== null && info.mesh.animation !== undefined) sel.value = String(info.mesh.animation);
  sel.disabled = true;
  note.textContent = list.length > 1 ? "the service plays what --animation chose; restart it to play another" : "";
}
