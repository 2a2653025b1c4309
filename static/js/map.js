// Map page: the grid as the robot knows it (its memory map: unexplored, explored free
// cells, walls, known objects), the robot and its planned path in green (figure 5-5),
// drawn on a canvas. Position and path follow each tick; the memory map is fetched
// again at most twice a second while ticks arrive.

import { api, clear, element, on, onNextFrame, start, throttle } from "./live.js";
import { follow, viewing } from "./timeline.js";

const canvas = document.getElementById("map-canvas");
const ctx = canvas.getContext("2d");
const positionLabel = document.getElementById("robot-position");
const selectedLabel = document.getElementById("map-selected");
const pathLabel = document.getElementById("path-length");
const exploredLabel = document.getElementById("explored-count");
const objectList = document.getElementById("object-list");

const COLOURS = {
  unexplored: "#3b4350",
  free: "#f4f1e8",
  wall: "#1c1c1c",
  object: "#e67e22",
  robot: "#2f6fde",
  path: "#27ae60",
  grid: "rgba(0, 0, 0, 0.08)",
};
const MAX_SIDE = 640;

let world = null;

// The world view (GET /api/world, `Agent.world()`): `memory` rows of legend digits,
// `robot` and `path` cells as [x, y], `objects` with `name`, `position` ([x, y] or null)
// and `held`.

/** [x, y] of a cell given as [x, y]; null otherwise. */
function point(p) {
  return Array.isArray(p) && p.length >= 2 ? [Number(p[0]), Number(p[1])] : null;
}

/** The kind of one memory-map cell, by the legend of tables 4-15 and 5-1 (figure 4-18):
 * 0 unexplored, 1 explored floor, 2 wall, 3 to 8 an object, 9 the robot (on floor). */
function cellKind(digit) {
  if (digit === "0") return "unexplored";
  if (digit === "2") return "wall";
  if (/^[3-8]$/.test(digit)) return "object";
  return "free";
}

/** The memory map as rows of cell kinds. */
function rowsOf(w) {
  return (w.memory || []).map((row) => [...row].map(cellKind));
}

function objectsOf(w) {
  return (w.objects || []).map((o) => ({ name: String(o.name), at: point(o.position), held: Boolean(o.held) }));
}

function draw() {
  if (!world) return;
  const rows = rowsOf(world);
  const height = Number(world.height) || rows.length;
  const width = Number(world.width) || (rows[0] ? rows[0].length : 0);
  if (!width || !height) return;
  const cell = Math.max(4, Math.min(40, Math.floor(MAX_SIDE / Math.max(width, height))));
  if (canvas.width !== width * cell || canvas.height !== height * cell) {
    canvas.width = width * cell;
    canvas.height = height * cell;
  }
  let explored = 0;
  for (let y = 0; y < height; y += 1) {
    for (let x = 0; x < width; x += 1) {
      const kind = (rows[y] && rows[y][x]) || "unexplored";
      if (kind !== "unexplored") explored += 1;
      ctx.fillStyle = COLOURS[kind];
      ctx.fillRect(x * cell, y * cell, cell, cell);
    }
  }
  if (cell >= 8) {
    ctx.strokeStyle = COLOURS.grid;
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let x = 0; x <= width; x += 1) { ctx.moveTo(x * cell + 0.5, 0); ctx.lineTo(x * cell + 0.5, height * cell); }
    for (let y = 0; y <= height; y += 1) { ctx.moveTo(0, y * cell + 0.5); ctx.lineTo(width * cell, y * cell + 0.5); }
    ctx.stroke();
  }

  const path = (world.path || []).map(point).filter(Boolean);
  ctx.fillStyle = COLOURS.path;
  for (const [x, y] of path) {
    const inset = Math.max(1, Math.floor(cell * 0.25));
    ctx.fillRect(x * cell + inset, y * cell + inset, cell - 2 * inset, cell - 2 * inset);
  }

  const objects = objectsOf(world);
  for (const o of objects) {
    if (!o.at || o.held) continue;
    const [x, y] = o.at;
    ctx.fillStyle = COLOURS.object;
    ctx.fillRect(x * cell + 1, y * cell + 1, cell - 2, cell - 2);
    if (cell >= 12) {
      ctx.fillStyle = "#fff";
      ctx.font = `bold ${Math.floor(cell * 0.6)}px system-ui, sans-serif`;
      ctx.textAlign = "center";
      ctx.textBaseline = "middle";
      ctx.fillText(o.name.charAt(0).toUpperCase(), x * cell + cell / 2, y * cell + cell / 2 + 1);
    }
  }

  const robot = point(world.robot);
  if (robot) {
    const [x, y] = robot;
    ctx.fillStyle = COLOURS.robot;
    ctx.beginPath();
    ctx.arc(x * cell + cell / 2, y * cell + cell / 2, Math.max(2, cell * 0.4), 0, 2 * Math.PI);
    ctx.fill();
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = Math.max(1, cell / 10);
    ctx.stroke();
  }

  positionLabel.textContent = robot ? `(${robot[0]}, ${robot[1]})` : "–";
  pathLabel.textContent = String(path.length);
  exploredLabel.textContent = `${explored} of ${width * height}`;
  clear(objectList);
  if (objects.length === 0) objectList.append(element("li", { text: "none yet", className: "hint" }));
  for (const o of objects) {
    const where = o.held ? "held" : o.at ? `(${o.at[0]}, ${o.at[1]})` : "?";
    objectList.append(element("li", { text: `${o.name} ${where}` }));
  }
  document.body.dataset.robot = robot ? `${robot[0]},${robot[1]}` : "";
  document.body.dataset.explored = String(explored);
}

function showWorld(w) {
  if (!w) return;
  world = w;
  draw();
}

async function refreshWorld() {
  if (viewing() !== null) return; // a past tick is shown (timeline.js)
  try {
    const w = await api("/api/world");
    if (viewing() === null) showWorld(w);
  } catch (err) {
    console.error("dbn: world", err);
  }
}
const refreshWorldSoon = throttle(refreshWorld, 500);

on("snapshot", (data) => {
  if (viewing() !== null) return;
  showWorld(data.world);
  if (data.tick) selectedLabel.textContent = data.tick.selected ?? "none";
});
const drawSoon = onNextFrame(draw);

on("tick", (data) => {
  if (viewing() !== null) return;
  if (world) {
    if (data.position !== undefined) world.robot = data.position;
    if (data.path !== undefined) world.path = data.path;
    drawSoon();
  }
  selectedLabel.textContent = data.selected ?? "none";
  refreshWorldSoon();
});

// A past tick: its world view and selection; back to live: the world of now.
follow({
  show: (record) => {
    showWorld(record.world);
    selectedLabel.textContent = record.selected ?? "none";
  },
  live: refreshWorld,
});

refreshWorld();
start();
