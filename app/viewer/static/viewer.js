// The pointing cell's viewer: polls its own server (/api/session, /api/ticks) and draws the
// tree, the workplane map, the events, the blackboard and perception's health at any tick.
"use strict";

const KIND = { sequence: "[->]", selector: "[?]", parallel: "[=]", decorator: "[~]", behaviour: "" };
const ARM = { right: "#d32f2f", left: "#1e50e6" };
let session = null;
let records = [];       // every tick record received, in order
let current = -1;       // the index (into records) shown
let mode = "follow";    // follow (live), paused, playing (a recording, at the tick rate)
let nodes = [];         // the tree's DOM nodes, in the structure's order
let boardCache = [];    // boardCache[i]: the blackboard after records[i]

const $ = (id) => document.getElementById(id);
const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);

async function getJSON(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) throw new Error(`${url}: ${r.status}`);
  return r.json();
}

let userFold = new Map();  // node index -> folded (true) or unfolded (false), as the user clicked it

function buildTree() {
  const root = document.createElement("ul");
  const lists = [];
  nodes = session.structure.map((n, i) => {
    const li = document.createElement("li");
    const label = document.createElement("span");
    label.className = "node" + (n.kind === "behaviour" ? "" : " composite");
    label.dataset.index = i;
    li.appendChild(label);
    if (n.kind !== "behaviour") {
      const ul = document.createElement("ul");
      li.appendChild(ul);
      lists[i] = ul;
      label.addEventListener("click", () => {
        userFold.set(i, !li.classList.contains("folded"));
        li.classList.toggle("folded");
      });
    }
    (n.parent === null ? root : lists[n.parent]).appendChild(li);
    return label;
  });
  $("tree").replaceChildren(root);
}

// A FAILURE that means "no" (a condition that is false: its feedback says why, nothing went
// wrong) is drawn neutral; so is a composite's or decorator's whose failing children all
// failed so, or that failed with no failing child (an inverter of a success). Any other
// FAILURE (a skill, a snap, a sentence said) is red.
function neutralFailures(r) {
  const n = session.structure.length, neutral = new Array(n).fill(false), failingChild = new Array(n).fill(false);
  const no = new Set(r.false || []);  // the leaves whose FAILURE was a condition's "no"
  for (let i = n - 1; i >= 0; i--) {  // children come after their parent in the structure
    if (r.status[i] !== "FAILURE") continue;
    const leaf = session.structure[i].kind === "behaviour";
    neutral[i] = leaf ? no.has(i) : !failingChild[i];
    const parent = session.structure[i].parent;
    if (parent !== null && !neutral[i]) failingChild[parent] = true;
  }
  return neutral;
}

// Follow mode: the path from the root to what runs now unfolded, everything else folded to
// one line with its last status (a click unfolds or folds a node until follow is turned off
// and on again); the composites above the flows stay unfolded (Cell, Gather, Priorities,
// Stop guard, Task flows, Which task: FLOW_DEPTH levels), so that each flow shows as one line.
const FLOW_DEPTH = 4;  // Cell / Priorities / Task flows / Which task / Pick flow
function followFolds(r) {
  const n = session.structure.length, open = new Array(n).fill(false), depth = new Array(n).fill(0);
  for (let i = 0; i < n; i++) {  // children come after their parent in the structure
    const parent = session.structure[i].parent;
    if (parent !== null) depth[i] = depth[parent] + 1;
    if (depth[i] < FLOW_DEPTH) open[i] = true;
    if (r.status[i] === "RUNNING") for (let j = i; j !== null; j = session.structure[j].parent) open[j] = true;
  }
  return open;
}

function search() {
  const q = $("search").value.trim().toLowerCase();
  const matches = [];
  session.structure.forEach((n, i) => {
    const hit = q !== "" && n.name.toLowerCase().includes(q);
    nodes[i].classList.toggle("match", hit);
    if (hit) matches.push(i);
  });
  for (const i of matches) {
    for (let j = session.structure[i].parent; j !== null; j = session.structure[j].parent) {
      nodes[j].parentElement.classList.remove("folded");
      userFold.set(j, false);
    }
  }
  $("search-count").textContent = q ? `${matches.length} found` : "";
  if (matches.length) nodes[matches[0]].scrollIntoView({ block: "center" });
}

function drawTree(r) {
  const ran = new Set(r.ran), neutral = neutralFailures(r);
  const open = $("follow").checked ? followFolds(r) : null;
  session.structure.forEach((n, i) => {
    const status = r.status[i];
    const shown = neutral[i] ? "false" : status.toLowerCase(), cls = neutral[i] ? "FALSE" : status;
    const fb = r.feedback[i] ? `<span class="fb">${esc(r.feedback[i])}</span>` : "";
    const found = nodes[i].classList.contains("match") ? " match" : "";
    nodes[i].className = `node ${n.kind === "behaviour" ? "" : "composite"} ${ran.has(i) ? "ran" : ""}${found}`;
    nodes[i].dataset.status = status;
    nodes[i].dataset.outcome = neutral[i] ? "false" : status;
    nodes[i].dataset.path = n.path;
    nodes[i].innerHTML = `${KIND[n.kind] || ""} ${esc(n.name)}${n.memory ? " (m)" : ""} `
      + `<span class="st ${esc(cls)}">${esc(shown)}</span>${fb}`;
    if (n.kind !== "behaviour" && open !== null) {
      const folded = userFold.has(i) ? userFold.get(i) : !open[i];
      nodes[i].parentElement.classList.toggle("folded", folded);
    }
  });
}

// Labels placed without overlap: each tries spots around its anchor, nearest first, and takes
// the first free one; one placed away from its anchor gets a leader line back to it.
function placeLabels(items, size, avoid = []) {  // avoid: boxes {x, y, w, h} no label may cover
  const placed = [], out = [];
  const w = (text, fs) => 0.56 * fs * text.length, overlaps = (a, b) =>
    a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
  const spots = [];
  for (const r of [1, 2, 3, 4]) for (const [dx, dy] of [[0, -1], [0, 1.3], [1, 0.2], [-1, 0.2], [1, -1], [-1, -1], [1, 1.3], [-1, 1.3]]) spots.push([dx * r, dy * r, r]);
  for (const it of items) {
    const fs = it.size || size, width = w(it.text, fs), height = fs * 1.15;
    let best = null;
    for (const [dx, dy, r] of spots) {
      const cx = it.x + dx * (width / 2 + 0.012), cy = it.y + dy * (height + 0.006);
      const box = { x: cx - width / 2, y: cy - height, w: width, h: height };
      if (!placed.some((p) => overlaps(p, box)) && !avoid.some((p) => overlaps(p, box))) { best = { box, cx, cy, far: r > 1 || dx !== 0 }; break; }
    }
    if (!best) { const box = { x: it.x - width / 2, y: it.y - height - 0.012, w: width, h: height }; best = { box, cx: it.x, cy: it.y - 0.012, far: false }; }
    placed.push(best.box);
    if (best.far) out.push(`<line class="leader" x1="${it.x}" y1="${it.y}" x2="${best.cx}" y2="${best.cy - height / 2}" stroke="#607d8b" stroke-width="${fs * 0.08}"/>`);
    out.push(`<text class="${it.cls || "label"}" data-for="${esc(it.id || "")}" x="${best.cx}" y="${best.cy - 0.003}" font-size="${fs}" text-anchor="middle" fill="${it.colour || "#222"}" stroke="#fff" stroke-width="${fs * 0.18}" paint-order="stroke">${esc(it.text)}</text>`);
  }
  return out;
}

function drawMap(scene) {
  const [w, h] = scene.board, m = 0.06;
  const svg = $("map");
  const arm = scene.arm ? scene.arm.links : [];  // the arm from above, where its port tells
  const people = scene.people || [];
  const xs = [0, w, ...arm.map((p) => p[0]), ...people.map((p) => p.x)], ys = [0, h, ...arm.map((p) => p[1]), ...people.map((p) => p.y)];
  const x0 = Math.min(...xs) - m, x1 = Math.max(...xs) + m, y0 = Math.min(...ys) - m - 0.04, y1 = Math.max(...ys) + m + 0.03;
  svg.setAttribute("viewBox", `${x0} ${h - y1} ${x1 - x0} ${y1 - y0}`);
  const Y = (y) => h - y; // the workplane's y points away from the camera: up on the screen
  const box = svg.getBoundingClientRect();  // metres per pixel as drawn: labels 13 px tall whatever the map's size
  const perPx = Math.max((y1 - y0) / Math.max(box.height, 1), (x1 - x0) / Math.max(box.width, 1));
  const px = (n) => n * (box.height > 0 ? perPx : 0.0016);
  const parts = [`<rect x="0" y="0" width="${w}" height="${h}" fill="#f1f1e8" stroke="#444" stroke-width="0.003"/>`,
    `<text x="${w}" y="${h + 0.03}" font-size="0.02" text-anchor="end" fill="#555">workplane x &#8594; (${w} m)</text>`,
    `<text x="-0.014" y="0" font-size="0.02" text-anchor="end" fill="#555" transform="rotate(-90 -0.014 0)">y &#8594; (${h} m)</text>`,
    `<text x="0" y="${h + 0.03}" font-size="0.02" fill="#555">origin</text>`];
  if (scene.camera) {  // the camera's side: an arrow at the board's edge towards where it stands
    const [cx, cy] = scene.camera, ex = Math.min(Math.max(cx, 0.05), w - 0.05), ey = cy < 0 ? -0.035 : cy > h ? h + 0.035 : Math.min(Math.max(cy, 0), h);
    parts.push(`<text class="camera" x="${ex}" y="${Y(ey) + (cy < 0 ? 0.035 : -0.01)}" font-size="0.022" text-anchor="middle" fill="#37474f">&#9660; camera's side</text>`);
  }
  const labels = [], obstacles = [];  // what a label may not cover: the objects, the areas' names, the people
  for (const a of scene.areas) {
    const [cx, cy] = a.center, [sx, sy] = a.size;
    parts.push(`<rect class="area" data-id="${esc(a.id)}" x="${cx - sx / 2}" y="${Y(cy + sy / 2)}" width="${sx}" height="${sy}" fill="#e3f2e5" stroke="#2e7d32" stroke-width="0.002"/>`,
      `<text x="${cx}" y="${Y(cy - sy / 2) - 0.008}" font-size="${px(12)}" text-anchor="middle" fill="#2e7d32">${esc(a.id)}</text>`);
    obstacles.push({ x: cx - 0.3 * px(12) * a.id.length, y: Y(cy - sy / 2) - 0.008 - px(12), w: 0.6 * px(12) * a.id.length, h: px(13) });
  }
  for (const d of scene.detections) {
    parts.push(`<rect class="detection" data-id="${esc(d.id)}" x="${d.x - 0.01}" y="${Y(d.y) - 0.01}" width="0.02" height="0.02" fill="#607d8b"><title>${esc(d.id)}: ${esc(d.class)}, score ${d.score}</title></rect>`);
    labels.push({ id: d.id, x: d.x, y: Y(d.y) - 0.012, text: `${d.id} ${d.class.replace(/_/g, " ")}`, size: px(11) });
    obstacles.push({ x: d.x - 0.012, y: Y(d.y) - 0.012, w: 0.024, h: 0.024 });
  }
  const where = new Map(people.map((p) => [p.person, p]));
  for (const g of scene.gestures) {
    const colour = ARM[g.arm] || "#777", [mx, my] = g.mean;
    const op = g.person === scene.operator, p = where.get(g.person);
    if (p) parts.push(`<line class="ray" data-person="${g.person}" x1="${p.x}" y1="${Y(p.y)}" x2="${mx}" y2="${Y(my)}" stroke="${colour}" stroke-width="0.003" stroke-dasharray="${op ? "none" : "0.01"}" opacity="0.7"/>`);
    for (const [x, y] of g.hits) parts.push(`<circle cx="${x}" cy="${Y(y)}" r="0.003" fill="${colour}" opacity="0.6"/>`);
    parts.push(`<circle class="gesture" data-arm="${esc(g.arm)}" cx="${mx}" cy="${Y(my)}" r="${g.radius}" fill="none" stroke="${colour}" stroke-width="0.002" stroke-dasharray="${op ? "none" : "0.006"}"/>`,
      `<circle cx="${mx}" cy="${Y(my)}" r="0.007" fill="${colour}"/>`);
  }
  for (const p of people) {
    const colour = p.operator ? "#f9a825" : "#9e9e9e";
    parts.push(`<circle class="person" data-person="${p.person}" data-operator="${p.operator}" cx="${p.x}" cy="${Y(p.y)}" r="0.035" fill="${colour}" stroke="#424242" stroke-width="0.003"/>`);
    obstacles.push({ x: p.x - 0.037, y: Y(p.y) - 0.037, w: 0.074, h: 0.074 });
    labels.push({ id: `person ${p.person}`, x: p.x, y: Y(p.y) + 0.035 + px(14), text: p.operator ? `operator (person ${p.person})` : `person ${p.person}`, size: px(14), colour: p.operator ? "#e65100" : "#424242", cls: "label person-label" });
  }
  if (scene.arm) {
    const pts = arm.map(([x, y]) => `${x},${Y(y)}`).join(" ");
    const [bx, by] = arm[0], [hx, hy] = arm[arm.length - 1];
    const grip = scene.arm.holding ? `holding ${scene.arm.holding}` : `gripper open ${(scene.arm.opening * 100).toFixed(1)} cm`;
    parts.push(`<rect x="${bx - 0.04}" y="${Y(by) - 0.04}" width="0.08" height="0.08" fill="#bdbdbd"><title>the robot's base</title></rect>`,
      `<polyline class="arm" points="${pts}" fill="none" stroke="#757575" stroke-width="0.025" stroke-linecap="round" stroke-linejoin="round" opacity="0.45"/>`,
      ...arm.map(([x, y]) => `<circle cx="${x}" cy="${Y(y)}" r="0.008" fill="#616161" opacity="0.6"/>`),
      `<circle class="hand" cx="${hx}" cy="${Y(hy)}" r="0.016" fill="none" stroke="#212121" stroke-width="${scene.arm.holding ? 0.006 : 0.002}"/>`);
    labels.push({ id: "gripper", x: hx, y: Y(hy) - 0.02, text: grip, size: px(13), cls: "label gripper" });
  }
  for (const s of scene.selected) {
    parts.push(`<circle class="selected" data-id="${esc(s.id)}" data-role="${esc(s.role)}" cx="${s.x}" cy="${Y(s.y)}" r="0.025" fill="none" stroke="#ffa000" stroke-width="0.005"/>`);
    labels.push({ id: `selected ${s.id}`, x: s.x, y: Y(s.y) - 0.03, text: `${s.role}: ${s.id}`, size: px(13), colour: "#e65100" });
  }
  svg.innerHTML = parts.join("") + placeLabels(labels, px(13), obstacles).join("");
}

function boardAt(i) {
  for (let j = boardCache.length; j <= i; j++) {
    const board = Object.assign({}, j > 0 ? boardCache[j - 1] : {});
    for (const [k, v] of Object.entries(records[j].blackboard)) board[k] = { value: v, tick: records[j].tick, t: records[j].t };
    boardCache[j] = board;
  }
  return boardCache[i];
}

function drawBlackboard(i) {
  const board = boardAt(i), tick = records[i].tick;
  $("blackboard").tBodies[0].innerHTML = Object.keys(board).sort().map((k) => {
    const e = board[k];
    const text = JSON.stringify(e.value), shown = text.length > 240 ? text.slice(0, 240) + " ..." : text;
    return `<tr class="${e.tick === tick ? "fresh" : ""}"><td>${esc(k)}</td><td class="v" title="${esc(text)}">${esc(shown)}</td>`
      + `<td>tick ${e.tick} (${e.t.toFixed(2)} s)</td></tr>`;
  }).join("");
}

function drawEvents(i) {
  const out = [];
  for (let j = i; j >= 0 && out.length < 200; j--) {
    for (const e of records[j].events.slice().reverse()) {
      const { t, kind, words, ...fields } = e;  // in words, as the demo prints it; the fields on hover
      const text = words || `${kind} ${JSON.stringify(fields)}`;
      out.push(`<li class="k-${esc(kind)}" title="${esc(JSON.stringify(fields))}">${t.toFixed(2)} s ${esc(text)}</li>`);
      if (out.length >= 200) break;
    }
  }
  $("events").innerHTML = out.join("");
}

const HEALTH_WINDOW_S = 3.0;

function drawHealth(i) {  // rates over the last seconds of session time: right live and in a replay
  const r = records[i];
  if (!r.health || r.health.frames === undefined) { $("health").textContent = "no perception pipeline in this session"; return; }
  let j = i;
  while (j > 0 && r.t - records[j - 1].t <= HEALTH_WINDOW_S) j--;
  const dt = r.t - records[j].t, frames = r.health.frames - records[j].health.frames;
  const hits = r.health.hits - records[j].health.hits;
  const rate = dt <= 0 ? "no rate yet" : frames === 0 ? `no frame in the last ${dt.toFixed(1)} s`
    : `${(frames / dt).toFixed(1)} frames/s and ${(hits / dt).toFixed(1)} hits/s over the last ${dt.toFixed(1)} s`;
  const drops = Object.entries(r.health.drops).map(([k, n]) => `${esc(k)} ${n}`).join(", ") || "none";
  $("health").innerHTML = `camera and pose: <span id="rate">${rate}</span> (${r.health.frames} frames, ${r.health.hits} hits in all); dropped samples: ${drops}`;
}

function show(i) {
  if (i < 0 || i >= records.length) return;
  current = i;
  const r = records[i];
  drawTree(r); drawMap(r.scene); drawBlackboard(i); drawEvents(i); drawHealth(i);
  $("clock").textContent = `t = ${r.t.toFixed(2)} s, tick ${r.tick}`;
  $("scrub").max = records.length - 1;
  $("scrub").value = i;
  document.body.dataset.tick = r.tick;
}

function badge() {
  const b = $("live");
  const state = mode === "follow" ? (session.ended ? "ended" : "live") : mode;
  b.textContent = state; b.className = `badge ${state}`;
  $("play").textContent = mode === "follow" || mode === "playing" ? "pause" : "play";
}

async function poll() {
  try {
    if (!session || !session.structure.length) {
      session = await getJSON("/api/session");
      if (session.structure.length) { buildTree(); $("title").textContent = session.title || `cell ${session.cell}`; }
    }
    if (session.structure.length) {
      const since = records.length ? records[records.length - 1].i : session.first - 1;
      const got = await getJSON(`/api/ticks?since=${since}`);
      session.ended = got.ended;
      if (got.ticks.length) {
        records.push(...got.ticks);
        if (mode === "follow") show(records.length - 1);
        else $("scrub").max = records.length - 1;
      }
    }
    badge();
  } catch (e) {
    $("live").textContent = "no connection"; $("live").className = "badge";
  }
  const hz = session && session.tick_hz ? session.tick_hz : 10;
  setTimeout(poll, session && session.ended && mode !== "playing" ? 1000 : 1000 / hz);
}

function playStep() {
  if (mode !== "playing") return;
  if (current + 1 < records.length) show(current + 1);
  else { mode = "follow"; badge(); return; }
  setTimeout(playStep, 1000 / (session.tick_hz || 10));
}

$("play").addEventListener("click", () => {
  if (mode === "follow" || mode === "playing") mode = "paused";
  else if (current < records.length - 1) { mode = "playing"; playStep(); }
  else mode = "follow";
  badge();
});
$("back").addEventListener("click", () => { mode = "paused"; show(current - 1); badge(); });
$("step").addEventListener("click", () => { mode = "paused"; show(current + 1); badge(); });
$("scrub").addEventListener("input", (e) => { mode = "paused"; show(Number(e.target.value)); badge(); });
$("follow").addEventListener("change", () => {  // off: the whole tree unfolded (a click still folds a node)
  userFold = new Map();
  if (!$("follow").checked) for (const label of nodes) label.parentElement.classList.remove("folded");
  if (current >= 0) show(current);
});
$("search").addEventListener("input", search);
function camera() {  // a camera run's projection image, refreshed twice a second while live
  const img = $("camera");
  img.onload = () => { $("camera-panel").hidden = false; };
  img.onerror = () => { $("camera-panel").hidden = true; };
  img.src = `/api/camera.jpg?${Date.now()}`;
  if (!(session && session.ended)) setTimeout(camera, 500);
}

poll();
camera();
