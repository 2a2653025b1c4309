// Charts page: the energy of each behaviour over time and the selected behaviour at each
// tick (figures 4-20, 5-3, 5-11), from the tick history and then live, with the ticks
// where goals were learned or changed marked by dashed lines (and listed below).
//
// Speed (issue 9, item 7): the history comes in one compact request (the last
// MAX_TICKS ticks as columns, GET /api/history/window), which is already uPlot's data
// layout (one x array, one array per series). Drawing is what costs (a run that
// oscillates every tick turns each line into thousands of tall zigzags for the
// rasteriser), so the energies are drawn as min-max envelopes: the ticks are cut into
// buckets of about two pixels (aligned to tick numbers, so they do not shift as the
// window slides), and each behaviour gets its highest and lowest energy per bucket as
// two thin lines with the band between them filled; with one tick per bucket it is the
// plain line. uPlot draws that for twenty behaviours in a few milliseconds.
// Live ticks are only appended to the arrays; the charts are redrawn at most every
// REDRAW_MS, each in its own animation frame. Markers are kept per (tick, goal, change),
// at most MAX_MARKERS, newest first in the list; on the chart a label is drawn only where
// there is room for it.
//
// Names reach the canvases as data and the legend and lists as textContent, never as
// HTML. The canvases' text alternative is the summary table below them.

import { api, clear, element, formatEnergy, on, start, started } from "./live.js";
import { follow, go, viewing } from "./timeline.js";

/* global uPlot */

const MAX_TICKS = 3000;
const MAX_MARKERS = 200;
const REDRAW_MS = 100;
const SUMMARY_MS = 1000;
const NONE = "(none)";
const LABEL_CHARS = 36;
const LABEL_GAP_PX = 70; // at most one marker label per this many CSS pixels
const Y_AXIS_PX = 150; // both charts' y axes get this width, so their ticks line up
const AXIS = { stroke: "#3d4654", grid: { stroke: "#e3e6eb", width: 1 }, ticks: { stroke: "#c9ced6", width: 1 } };

const energyBox = document.getElementById("energy-chart");
const selectedBox = document.getElementById("selected-chart");
const legend = document.getElementById("energy-legend");
const markerList = document.getElementById("marker-list");
const markerCount = document.getElementById("marker-count");
const tickCount = document.getElementById("chart-ticks");
const summaryBody = document.getElementById("chart-summary-body");
const summaryCaption = document.getElementById("chart-summary-caption");

const colours = new Map(); // behaviour → colour
let names = []; // behaviours with an energy column, in order of appearance
let columns = new Map(); // behaviour → energies aligned with `ticks` (null: not in the network)
let rowsOf = new Map(); // behaviour → its row in the selected chart
let rowNames = []; // the selected chart's rows
let ticks = []; // tick numbers shown, ascending
let selectedRows = []; // row of the selected behaviour at each tick
let markers = new Map(); // "tick|goal|change|text" → {tick, text}
let lastTick = null;
let runId = null; // the run shown; another run (a reset) starts the charts again
let loading = true;
let buffered = [];
let seriesChanged = true; // the set of behaviours changed: rebuild the energy chart's series

/** A colour per behaviour, in order of appearance: hues a golden angle apart, two shades
 * dark enough to stand on white (contrast ≥ 3:1 for graphics, WCAG 1.4.11). */
function colourOf(name, alpha = 1) {
  if (name === NONE) return "#6b7684";
  if (!colours.has(name)) {
    const i = colours.size;
    colours.set(name, [Math.round((i * 137.508 + 215) % 360), i % 2 ? 30 : 40]);
  }
  const [hue, light] = colours.get(name);
  return `hsla(${hue}, 70%, ${light}%, ${alpha})`;
}

/** Dashed lines at the marked ticks (and, on the energy chart, labels where they fit). */
function drawMarkers(u, labelled) {
  const { ctx, bbox } = u;
  const ratio = window.devicePixelRatio || 1;
  const visible = [];
  for (const marker of markers.values()) {
    const x = u.valToPos(marker.tick, "x", true);
    if (x >= bbox.left && x <= bbox.left + bbox.width) visible.push([x, marker]);
  }
  if (visible.length === 0) return;
  visible.sort((a, b) => a[0] - b[0]);
  ctx.save();
  // Many markers thin out so they never hide the lines behind them.
  const crowded = visible.length > bbox.width / (8 * ratio);
  ctx.strokeStyle = crowded ? "rgba(160, 40, 30, 0.25)" : "rgba(160, 40, 30, 0.7)";
  ctx.lineWidth = ratio;
  ctx.setLineDash([5 * ratio, 4 * ratio]);
  ctx.beginPath();
  for (const [x] of visible) {
    ctx.moveTo(Math.round(x) + 0.5, bbox.top);
    ctx.lineTo(Math.round(x) + 0.5, bbox.top + bbox.height);
  }
  ctx.stroke();
  if (labelled) {
    ctx.fillStyle = "#8e2a1f";
    ctx.font = `${12 * ratio}px system-ui, sans-serif`;
    ctx.textBaseline = "top";
    let lastLabelled = -Infinity;
    let row = 0;
    for (const [x, marker] of visible) {
      if (x - lastLabelled < LABEL_GAP_PX * ratio) continue;
      lastLabelled = x;
      let text = marker.text;
      if (text.length > LABEL_CHARS) text = `${text.slice(0, LABEL_CHARS - 1)}…`;
      const top = bbox.top + (2 + 14 * (row % 3)) * ratio;
      const fits = x + 3 * ratio + ctx.measureText(text).width <= bbox.left + bbox.width;
      ctx.textAlign = fits ? "left" : "right";
      ctx.fillText(text, fits ? x + 3 * ratio : x - 3 * ratio, top);
      row += 1;
    }
  }
  ctx.restore();
}

/** A solid line at the tick the timeline shows (timeline.js), when it is a past one. */
function drawViewed(u) {
  const tick = viewing();
  if (tick === null) return;
  const { ctx, bbox } = u;
  const x = Math.round(u.valToPos(tick, "x", true)) + 0.5;
  if (x < bbox.left || x > bbox.left + bbox.width) return;
  const ratio = window.devicePixelRatio || 1;
  ctx.save();
  ctx.strokeStyle = "#1f4fb0";
  ctx.lineWidth = 2 * ratio;
  ctx.beginPath();
  ctx.moveTo(x, bbox.top);
  ctx.lineTo(x, bbox.top + bbox.height);
  ctx.stroke();
  ctx.restore();
}

/** The stored tick nearest to `value` among the ticks shown, or null. */
function nearestTick(value) {
  if (!ticks.length || !Number.isFinite(value)) return null;
  let lo = 0;
  let hi = ticks.length - 1;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (ticks[mid] < value) lo = mid + 1;
    else hi = mid;
  }
  return lo > 0 && value - ticks[lo - 1] < ticks[lo] - value ? ticks[lo - 1] : ticks[lo];
}

/** A click on a chart shows that tick (the nearest stored one) on every page. */
function jumpOnClick(box, chartOf) {
  box.addEventListener("click", (event) => {
    const chart = chartOf();
    if (!chart) return;
    const rect = chart.over.getBoundingClientRect();
    const x = event.clientX - rect.left;
    if (x < 0 || x > rect.width) return;
    const tick = nearestTick(chart.posToVal(x, "x"));
    if (tick !== null) go(tick);
  });
}

/** The selected chart's points: one small square per tick, in its behaviour's row. */
function drawSelected(u) {
  const { ctx } = u;
  const ratio = window.devicePixelRatio || 1;
  const size = Math.max(2, Math.round(3 * ratio));
  const xs = u.data[0];
  const ys = u.data[1];
  ctx.save();
  let colour = null;
  for (let i = 0; i < xs.length; i += 1) {
    const row = ys[i];
    if (row === null || row === undefined) continue;
    const fill = colourOf(rowNames[row]);
    if (fill !== colour) {
      ctx.fillStyle = fill;
      colour = fill;
    }
    ctx.fillRect(Math.round(u.valToPos(xs[i], "x", true)) - size / 2, Math.round(u.valToPos(row, "y", true)) - size / 2, size, size);
  }
  ctx.restore();
}

function sizeOf(box) {
  return { width: Math.max(200, Math.floor(box.clientWidth)), height: Math.max(160, Math.floor(box.clientHeight)) };
}

function xRange() {
  return ticks.length ? [ticks[0], Math.max(ticks[ticks.length - 1], ticks[0] + 1)] : [0, 1];
}

function energyOptions() {
  return {
    ...sizeOf(energyBox),
    legend: { show: false },
    cursor: { show: false },
    scales: { x: { time: false, range: xRange }, y: { auto: true } },
    axes: [
      { ...AXIS, label: "tick", labelSize: 20 },
      { ...AXIS, label: "energy", size: Y_AXIS_PX - 20, labelSize: 20 },
    ],
    series: [{}, ...names.flatMap((name) => [
      { label: name, stroke: colourOf(name), width: 1.25, points: { show: false }, spanGaps: false },
      { label: `${name} (lowest)`, stroke: colourOf(name), width: 1.25, points: { show: false }, spanGaps: false },
    ])],
    bands: names.map((name, i) => ({ series: [2 * i + 1, 2 * i + 2], fill: colourOf(name, 0.3) })),
    hooks: { draw: [(u) => drawMarkers(u, true), drawViewed] },
  };
}

function selectedOptions() {
  return {
    ...sizeOf(selectedBox),
    legend: { show: false },
    cursor: { show: false },
    scales: { x: { time: false, range: xRange }, y: { dir: -1, range: () => [-0.5, Math.max(rowNames.length, 1) - 0.5] } },
    axes: [
      { ...AXIS, label: "tick", labelSize: 20 },
      {
        ...AXIS,
        label: "selected",
        size: Y_AXIS_PX - 20,
        labelSize: 20,
        splits: () => rowNames.map((_, i) => i),
        values: (_u, splits) => splits.map((i) => rowNames[i] ?? ""),
      },
    ],
    series: [{}, { label: "selected", stroke: "transparent", paths: () => null, points: { show: false } }],
    hooks: { draw: [(u) => drawMarkers(u, false), drawSelected, drawViewed] },
  };
}

let energyChart = null;
let selectedChart = null;

/** [bucket ticks, highest of behaviour 1, lowest of behaviour 1, …] for the chart. */
function energyData() {
  const plotPx = Math.max(100, energyBox.clientWidth - Y_AXIS_PX);
  const span = ticks.length ? ticks[ticks.length - 1] - ticks[0] + 1 : 1;
  const size = Math.max(1, Math.ceil(span / (plotPx / 2)));
  const xs = [];
  const starts = []; // index in `ticks` where each bucket starts
  for (let i = 0; i < ticks.length; i += 1) {
    const bucket = Math.floor(ticks[i] / size);
    if (xs.length === 0 || Math.floor(xs[xs.length - 1] / size) !== bucket) {
      xs.push(ticks[i]);
      starts.push(i);
    }
  }
  starts.push(ticks.length);
  const data = [xs];
  for (const name of names) {
    const column = columns.get(name);
    const hi = new Array(xs.length);
    const lo = new Array(xs.length);
    for (let b = 0; b < xs.length; b += 1) {
      let max = null;
      let min = null;
      for (let i = starts[b]; i < starts[b + 1]; i += 1) {
        const v = column[i];
        if (v === null) continue;
        if (max === null || v > max) max = v;
        if (min === null || v < min) min = v;
      }
      hi[b] = max;
      lo[b] = min;
    }
    data.push(hi, lo);
  }
  document.body.dataset.bucketTicks = String(size);
  return data;
}

function buildEnergyChart() {
  if (energyChart) energyChart.destroy();
  energyChart = new uPlot(energyOptions(), energyData(), energyBox);
  seriesChanged = false;
  showLegend();
}

function showLegend() {
  clear(legend);
  for (const name of names) {
    const li = element("li");
    const swatch = element("span", { className: "legend-swatch", attrs: { "aria-hidden": "true" } });
    swatch.style.background = colourOf(name);
    li.append(swatch, document.createTextNode(name));
    legend.append(li);
  }
}

selectedChart = new uPlot(selectedOptions(), [ticks, selectedRows], selectedBox);
buildEnergyChart();

new ResizeObserver(() => {
  energyChart.setSize(sizeOf(energyBox));
  selectedChart.setSize(sizeOf(selectedBox));
}).observe(document.querySelector(".page-charts"));

window.dbnCharts = {
  markers: () => [...markers.values()].map((m) => ({ tick: m.tick, text: m.text })),
  /** behaviour → the first tick it has an energy in the window (null: none). */
  firstTicks: () => Object.fromEntries(names.map((n) => {
    const column = columns.get(n);
    const i = column.findIndex((v) => v !== null);
    return [n, i < 0 ? null : ticks[i]];
  })),
  selectedNames: () => [...rowNames],
  firstTick: () => (ticks.length ? ticks[0] : null),
  redraws: 0,
  charts: () => ({ energy: energyChart, selected: selectedChart }),
};

function addMarker(tick, goal, change, text) {
  if (typeof tick !== "number" || !text) return;
  // The same event from the history and live is one marker; two changes of one goal
  // within a tick (a person moving a slider) are two.
  const key = `${tick}|${goal}|${change}|${text}`;
  if (markers.has(key)) return;
  const marker = { tick, text };
  markers.set(key, marker);
  if (markers.size > MAX_MARKERS) markers.delete(markers.keys().next().value);
  const li = element("li", { attrs: { "data-tick": tick } });
  const jump = element("button", { text: `tick ${tick}`, className: "link-button", attrs: { type: "button", "aria-label": `Show tick ${tick}` } });
  jump.addEventListener("click", () => go(tick));
  li.append(jump, document.createTextNode(`: ${text}`));
  markerList.prepend(li);
  while (markerList.children.length > MAX_MARKERS) markerList.lastElementChild.remove();
}

function rowOf(name) {
  if (!rowsOf.has(name)) {
    rowsOf.set(name, rowNames.length);
    rowNames.push(name);
    selectedBox.style.height = `${Math.max(200, rowNames.length * 22 + 60)}px`;
  }
  return rowsOf.get(name);
}

/** Add one tick (number, selected name, {behaviour: energy}) to both charts' data. */
function addTick(tick, selected, energies) {
  if (!Number.isFinite(tick)) return;
  // Ticks already shown (a live tick that the history also had) are skipped; a reset
  // is noticed by the snapshot the service sends after it (another run_id).
  if (lastTick !== null && tick <= lastTick) return;
  lastTick = tick;
  const at = ticks.length;
  ticks.push(tick);
  for (const name in energies) {
    if (!columns.has(name)) {
      colourOf(name);
      names.push(name);
      columns.set(name, new Array(at).fill(null));
      seriesChanged = true;
    }
  }
  for (const [name, column] of columns) {
    const value = energies[name];
    column.push(typeof value === "number" ? value : null);
  }
  const name = selected ?? NONE;
  colourOf(name);
  selectedRows.push(rowOf(name));
}

function dropOldest() {
  const excess = ticks.length - MAX_TICKS;
  if (excess <= 0) return;
  ticks.splice(0, excess);
  selectedRows.splice(0, excess);
  for (const column of columns.values()) column.splice(0, excess);
}

function describeChange(change) {
  const name = typeof change.goal === "object" && change.goal ? change.goal.name : change.goal;
  const motivation = typeof change.motivation === "number" ? ` (motivation ${Math.round(change.motivation * 100)}%)` : "";
  return `${name ?? "goal"} ${change.change ?? "changed"}${motivation}`;
}

function addChange(change, tick) {
  if (!change || typeof change !== "object") return;
  const name = typeof change.goal === "object" && change.goal ? change.goal.name : change.goal;
  addMarker(tick, name, change.change, describeChange(change));
}

let redrawTimer = null;
let lastRedraw = 0;

function redrawNow() {
  redrawTimer = null;
  lastRedraw = performance.now();
  dropOldest();
  if (seriesChanged) buildEnergyChart();
  else energyChart.setData(energyData());
  // The other chart in the next frame, so no frame carries both redraws.
  window.requestAnimationFrame(() => selectedChart.setData([ticks, selectedRows]));
  window.dbnCharts.redraws += 1;
  tickCount.textContent = String(ticks.length);
  markerCount.textContent = String(markers.size);
  document.body.dataset.chartTicks = String(ticks.length);
  document.body.dataset.lastTick = lastTick === null ? "" : String(lastTick);
  summarySoon();
}

/** Redraw in an animation frame, at most once per REDRAW_MS, with all ticks since. */
function redraw() {
  if (redrawTimer !== null) return;
  const wait = Math.max(0, REDRAW_MS - (performance.now() - lastRedraw));
  redrawTimer = window.setTimeout(() => window.requestAnimationFrame(redrawNow), wait);
}

let summaryTimer = null;

function summarySoon() {
  if (summaryTimer !== null) return;
  summaryTimer = window.setTimeout(showSummary, SUMMARY_MS);
}

/** The charts as text: per behaviour its latest, lowest and highest energy in the window
 * and at how many of its ticks it was selected. */
function showSummary() {
  summaryTimer = null;
  summaryCaption.textContent = ticks.length
    ? `Ticks ${ticks[0]} to ${lastTick} (${ticks.length} ticks), one row per behaviour.`
    : "No ticks yet.";
  const times = new Array(rowNames.length).fill(0);
  for (const row of selectedRows) times[row] += 1;
  const rows = [];
  for (const name of new Set([...names, ...rowNames])) {
    const column = columns.get(name) || [];
    let min = Infinity;
    let max = -Infinity;
    for (const v of column) {
      if (v === null) continue;
      if (v < min) min = v;
      if (v > max) max = v;
    }
    const latest = column.length ? column[column.length - 1] : null;
    rows.push([name, latest, min, max, rowsOf.has(name) ? times[rowsOf.get(name)] : 0]);
  }
  rows.sort((a, b) => b[4] - a[4]);
  clear(summaryBody);
  for (const [name, latest, min, max, count] of rows) {
    const tr = element("tr");
    tr.append(element("th", { text: name, attrs: { scope: "row" } }));
    for (const value of [latest, min, max]) {
      tr.append(element("td", { text: typeof value === "number" && Number.isFinite(value) ? formatEnergy(value) : "–", className: "num" }));
    }
    tr.append(element("td", { text: count, className: "num" }));
    summaryBody.append(tr);
  }
}

function restart() {
  colours.clear();
  names = [];
  columns = new Map();
  rowsOf = new Map();
  rowNames = [];
  ticks = [];
  selectedRows = [];
  markers = new Map();
  clear(markerList);
  lastTick = null;
  seriesChanged = true;
}

function goalText(data) {
  const goal = data.goal || {};
  return describeChange({ goal: goal.name ?? `goal ${goal.id}`, change: data.change, motivation: goal.motivation });
}

/** The last MAX_TICKS ticks as columns (GET /api/history/window). The page's head
 * preloads this URL (templates/charts.html), so the request is on its way while the
 * scripts load; a fetch of the same URL with no header of its own takes that response.
 * When it fails, the path is asked again through `api` (its errors are the ones shown). */
async function historyWindow() {
  const path = `/api/history/window?last=${MAX_TICKS}`;
  try {
    const response = await fetch(path, { credentials: "same-origin" });
    if (response.ok) return await response.json();
  } catch {
    // asked again below
  }
  return api(path);
}

/** Load the last MAX_TICKS ticks in one request (columns, GET /api/history/window). */
async function loadHistory() {
  loading = true;
  buffered = [];
  try {
    // The run's id comes with the stream's snapshot (which tells a reset); the window is
    // the one request the charts wait for.
    const window_ = await historyWindow();
    const count = window_.ticks.length;
    ticks = [...window_.ticks];
    lastTick = count ? ticks[count - 1] : null;
    for (const [name, column] of Object.entries(window_.energies)) {
      colourOf(name);
      names.push(name);
      columns.set(name, column);
    }
    selectedRows = window_.selected.map((i) => rowOf(i === null ? NONE : window_.names[i]));
    seriesChanged = true;
    for (const change of window_.goal_changes) addChange(change, Number(change.tick));
  } catch (err) {
    console.error("dbn: history", err);
  }
  loading = false;
  const waiting = buffered;
  buffered = [];
  for (const data of waiting) liveTick(data);
  document.body.dataset.historyLoaded = "true";
  redraw();
}

const GAP_TRIES = 5;
const GAP_RETRY_MS = 300;
let filling = false;

/** Fetch the ticks between the last one shown and a live one that came after a gap (the
 * history was read before the service had stored its newest ticks, or the stream dropped
 * some), then add the live ticks held meanwhile. The store may lag behind the stream, so
 * an empty answer is tried again a few times before the gap is accepted. */
async function fillGap() {
  filling = true;
  for (let attempt = 0; attempt < GAP_TRIES && buffered.length; attempt += 1) {
    const upTo = Number(buffered[0].tick);
    try {
      const rows = await api(`/api/history?after=${lastTick}&limit=${Math.min(upTo - lastTick, MAX_TICKS)}`);
      for (const row of rows) if (Number(row.tick) < upTo) addTick(Number(row.tick), row.selected, row.energies || {});
    } catch (err) {
      console.error("dbn: history gap", err);
    }
    if (lastTick === null || lastTick >= upTo - 1) break;
    await new Promise((resolve) => window.setTimeout(resolve, GAP_RETRY_MS));
  }
  filling = false;
  const waiting = buffered;
  buffered = [];
  for (const data of waiting) addTick(Number(data.tick), data.selected, data.energies || {});
  redraw();
}

function liveTick(data) {
  const tick = Number(data.tick);
  if (loading || filling) {
    buffered.push(data);
    return;
  }
  if (lastTick !== null && Number.isFinite(tick) && tick > lastTick + 1) {
    buffered.push(data);
    fillGap();
    return;
  }
  addTick(tick, data.selected, data.energies || {});
  redraw();
}

on("tick", liveTick);
on("goal", (data) => {
  const goal = data.goal || {};
  addMarker(lastTick ?? 0, goal.name, data.change, goalText(data));
  redraw();
});
on("snapshot", (data) => {
  const runner = data.runner || {};
  const tick = Number(runner.tick);
  const otherRun = runner.run_id !== undefined && runId !== null && runner.run_id !== runId;
  const backwards = lastTick !== null && Number.isFinite(tick) && tick < lastTick;
  if (!loading && (otherRun || backwards)) {
    if (runner.run_id !== undefined) runId = runner.run_id;
    restart();
    loadHistory();
  } else if (runId === null && runner.run_id !== undefined) {
    runId = runner.run_id;
  }
});

jumpOnClick(energyBox, () => energyChart);
jumpOnClick(selectedBox, () => selectedChart);
function redrawViewed() {
  if (energyChart) energyChart.redraw(false, false);
  if (selectedChart) selectedChart.redraw(false, false);
}
follow({ show: redrawViewed, live: redrawViewed });

/** Resolves after `n` animation frames, or after `ms` (a hidden tab has no frames). */
function frames(n, ms = 1000) {
  return new Promise((resolve) => {
    window.setTimeout(resolve, ms);
    const next = () => (n-- <= 0 ? resolve() : window.requestAnimationFrame(next));
    next();
  });
}

// The stream opens, and the shared modules ask their first questions (live.js,
// `atStartup`; templates/charts.html defers them), once the window is drawn (the frames
// of redraw(): both charts): the stream's first event, the snapshot, is the service's
// largest answer, and its handlers and the others' answers would otherwise run before
// the frame that paints the charts. Ticks stored meanwhile are read as a gap (fillGap).
loadHistory()
  .finally(() => frames(3))
  .finally(() => {
    started();
    start();
  });
