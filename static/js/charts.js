// Charts page: the energy of each behaviour over time and the selected behaviour at each
// tick (figures 4-20, 5-3, 5-11), from the tick history and then live, with the ticks
// where goals were learned or changed marked by dashed lines (and listed below).
//
// Speed (issue 9, item 7): the history comes in one compact request (the last
// MAX_TICKS ticks as columns, GET /api/history/window); points are stored as {x, y}
// objects Chart.js reads without parsing (`parsing: false`), lines are decimated to
// about one point per pixel (LTTB), nothing is animated, and live ticks are only
// collected, the charts being redrawn at most every REDRAW_MS in an animation frame.
// Markers are kept per (tick, goal, change), at most MAX_MARKERS of them, newest first
// in the list; on the chart a label is drawn only where there is room for it.
//
// Chart.js draws on a canvas; names reach it as data and are never parsed as HTML. The
// canvases have a text alternative: the summary table below them.

import { api, clear, element, formatEnergy, on, start } from "./live.js";

/* global Chart */

const MAX_TICKS = 3000;
const MAX_MARKERS = 200;
const REDRAW_MS = 100;
const SUMMARY_MS = 1000;
const NONE = "(none)";
const LABEL_CHARS = 36;
const LABEL_GAP_PX = 70; // at most one marker label per this many pixels
const Y_AXIS_PX = 150; // both charts' y axes get this width, so their ticks line up

const markerList = document.getElementById("marker-list");
const markerCount = document.getElementById("marker-count");
const tickCount = document.getElementById("chart-ticks");
const selectedBox = document.querySelector(".chart-selected");
const summaryBody = document.getElementById("chart-summary-body");
const summaryCaption = document.getElementById("chart-summary-caption");

const colours = new Map(); // behaviour → colour
const series = new Map(); // behaviour → dataset of the energy chart
const chosen = new Map(); // behaviour → dataset of the selected chart
let ticks = []; // tick numbers shown, ascending
let markers = new Map(); // "tick|goal|change" → {tick, text}
let lastTick = null;
let runId = null; // the run shown; another run (a reset) starts the charts again
let loading = true;
let buffered = [];

/** A colour per behaviour, in order of appearance: hues a golden angle apart, two shades
 * dark enough to stand on white (contrast ≥ 3:1 for graphics, WCAG 1.4.11). */
function colourOf(name) {
  if (name === NONE) return "#6b7684";
  if (!colours.has(name)) {
    const i = colours.size;
    colours.set(name, `hsl(${Math.round((i * 137.508 + 215) % 360)}, 70%, ${i % 2 ? 30 : 40}%)`);
  }
  return colours.get(name);
}

function fixedWidth(scale) {
  scale.width = Y_AXIS_PX;
}

const markerPlugin = {
  id: "goalMarkers",
  afterDatasetsDraw(chart) {
    const { ctx, chartArea, scales } = chart;
    if (!chartArea || !scales.x) return;
    const visible = [];
    for (const marker of markers.values()) {
      const x = scales.x.getPixelForValue(marker.tick);
      if (x >= chartArea.left && x <= chartArea.right) visible.push([x, marker]);
    }
    if (visible.length === 0) return;
    visible.sort((a, b) => a[0] - b[0]);
    ctx.save();
    // Many markers thin out so they never hide the lines behind them.
    const crowded = visible.length > chartArea.width / 8;
    ctx.strokeStyle = crowded ? "rgba(160, 40, 30, 0.25)" : "rgba(160, 40, 30, 0.7)";
    ctx.lineWidth = 1;
    ctx.setLineDash([5, 4]);
    ctx.beginPath();
    for (const [x] of visible) {
      ctx.moveTo(Math.round(x) + 0.5, chartArea.top);
      ctx.lineTo(Math.round(x) + 0.5, chartArea.bottom);
    }
    ctx.stroke();
    if (chart.canvas.id === "energy-chart") {
      ctx.fillStyle = "#8e2a1f";
      ctx.font = "12px system-ui, sans-serif";
      ctx.textBaseline = "top";
      let lastLabelled = -Infinity;
      let row = 0;
      for (const [x, marker] of visible) {
        if (x - lastLabelled < LABEL_GAP_PX) continue;
        lastLabelled = x;
        let text = marker.text;
        if (text.length > LABEL_CHARS) text = `${text.slice(0, LABEL_CHARS - 1)}…`;
        const top = chartArea.top + 2 + 14 * (row % 3);
        const fits = x + 3 + ctx.measureText(text).width <= chartArea.right;
        ctx.textAlign = fits ? "left" : "right";
        ctx.fillText(text, fits ? x + 3 : x - 3, top);
        row += 1;
      }
    }
    ctx.restore();
  },
};

const common = {
  animation: false,
  responsive: true,
  maintainAspectRatio: false,
  parsing: false,
  normalized: true,
  spanGaps: false,
  interaction: { mode: "nearest", intersect: false, axis: "x" },
  events: ["click"],
};

const energyChart = new Chart(document.getElementById("energy-chart"), {
  type: "line",
  data: { datasets: [] },
  options: {
    ...common,
    elements: { point: { radius: 0, hitRadius: 0 }, line: { borderWidth: 1.5, tension: 0 } },
    scales: {
      x: { type: "linear", title: { display: true, text: "tick" }, ticks: { precision: 0, color: "#3d4654" } },
      y: { title: { display: true, text: "energy" }, afterFit: fixedWidth, ticks: { color: "#3d4654" } },
    },
    plugins: {
      decimation: { enabled: true, algorithm: "min-max" },
      legend: { position: "bottom", labels: { boxWidth: 14, boxHeight: 8, color: "#1d2430" } },
      tooltip: { enabled: false },
    },
  },
  plugins: [markerPlugin],
});

const selectedLabels = [];

const selectedChart = new Chart(document.getElementById("selected-chart"), {
  type: "scatter",
  data: { datasets: [] },
  options: {
    ...common,
    elements: { point: { radius: 2.5, borderWidth: 0, hitRadius: 0 } },
    scales: {
      x: { type: "linear", title: { display: true, text: "tick" }, ticks: { precision: 0, color: "#3d4654" } },
      y: {
        type: "linear",
        min: -0.5,
        max: 0.5,
        reverse: true,
        title: { display: true, text: "selected" },
        afterFit: fixedWidth,
        // One tick per behaviour row, named (the rows are numbered 0, 1, …).
        afterBuildTicks: (scale) => { scale.ticks = selectedLabels.map((_, i) => ({ value: i })); },
        ticks: {
          autoSkip: false,
          color: "#3d4654",
          callback: (value) => (Number.isInteger(value) ? selectedLabels[value] ?? "" : ""),
        },
      },
    },
    plugins: { legend: { display: false }, tooltip: { enabled: false } },
  },
  plugins: [markerPlugin],
});
window.dbnCharts = {
  energy: energyChart,
  selected: selectedChart,
  markers: () => [...markers.values()].map((m) => ({ tick: m.tick, text: m.text })),
};

function datasetFor(name) {
  let dataset = series.get(name);
  if (!dataset) {
    const colour = colourOf(name);
    dataset = { label: name, data: [], borderColor: colour, backgroundColor: colour, indexAxis: "x" };
    series.set(name, dataset);
    energyChart.data.datasets.push(dataset);
  }
  return dataset;
}

function chosenFor(name) {
  let dataset = chosen.get(name);
  if (!dataset) {
    const colour = colourOf(name);
    selectedLabels.push(name);
    dataset = { label: name, data: [], backgroundColor: colour, row: selectedLabels.length - 1 };
    chosen.set(name, dataset);
    selectedChart.data.datasets.push(dataset);
    selectedChart.options.scales.y.max = selectedLabels.length - 0.5;
    selectedBox.style.height = `${Math.max(200, selectedLabels.length * 24 + 70)}px`;
  }
  return dataset;
}

function listMarker(marker) {
  const li = element("li", { text: `tick ${marker.tick}: ${marker.text}`, attrs: { "data-tick": marker.tick } });
  markerList.prepend(li);
  while (markerList.children.length > MAX_MARKERS) markerList.lastElementChild.remove();
}

function addMarker(tick, goal, change, text) {
  if (typeof tick !== "number" || !text) return;
  const key = `${tick}|${goal}|${change}`;
  if (markers.has(key)) return;
  const marker = { tick, text };
  markers.set(key, marker);
  if (markers.size > MAX_MARKERS) markers.delete(markers.keys().next().value);
  listMarker(marker);
}

function dropOldest() {
  const excess = ticks.length - MAX_TICKS;
  if (excess <= 0) return;
  const oldest = ticks[excess - 1];
  ticks = ticks.slice(excess);
  const keep = (data) => {
    let i = 0;
    while (i < data.length && data[i].x <= oldest) i += 1;
    if (i > 0) data.splice(0, i);
  };
  for (const dataset of series.values()) keep(dataset.data);
  for (const dataset of chosen.values()) keep(dataset.data);
}

/** Add one tick (number, selected name, {behaviour: energy}) to both charts. */
function addTick(tick, selected, energies) {
  if (!Number.isFinite(tick)) return;
  // Ticks already shown (a live tick that the history also had) are skipped; a reset
  // is noticed by the snapshot the service sends after it (another run_id).
  if (lastTick !== null && tick <= lastTick) return;
  lastTick = tick;
  ticks.push(tick);
  for (const name in energies) {
    const value = energies[name];
    datasetFor(name).data.push({ x: tick, y: value === null ? NaN : value });
  }
  for (const [name, dataset] of series) {
    if (!(name in energies)) {
      const data = dataset.data;
      if (data.length && !Number.isNaN(data[data.length - 1].y)) data.push({ x: tick, y: NaN });
    }
  }
  const name = selected ?? NONE;
  const dataset = chosenFor(name);
  dataset.data.push({ x: tick, y: dataset.row });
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
  // Both charts show the same ticks, one above the other.
  for (const chart of [energyChart, selectedChart]) {
    chart.options.scales.x.min = ticks.length ? ticks[0] : undefined;
    chart.options.scales.x.max = ticks.length ? ticks[ticks.length - 1] : undefined;
  }
  energyChart.update("none");
  selectedChart.update("none");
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
 * and how many of its ticks it was selected. */
function showSummary() {
  summaryTimer = null;
  const first = ticks.length ? ticks[0] : null;
  summaryCaption.textContent = ticks.length
    ? `Ticks ${first} to ${lastTick} (${ticks.length} ticks), one row per behaviour.`
    : "No ticks yet.";
  const rows = [];
  for (const [name, dataset] of series) {
    let min = Infinity;
    let max = -Infinity;
    let latest = NaN;
    for (const p of dataset.data) {
      if (Number.isNaN(p.y)) continue;
      if (p.y < min) min = p.y;
      if (p.y > max) max = p.y;
    }
    const tail = dataset.data[dataset.data.length - 1];
    if (tail && tail.x === lastTick) latest = tail.y;
    const times = chosen.has(name) ? chosen.get(name).data.length : 0;
    rows.push([name, latest, min, max, times]);
  }
  rows.sort((a, b) => b[4] - a[4]);
  clear(summaryBody);
  for (const [name, latest, min, max, times] of rows) {
    const tr = element("tr");
    tr.append(element("th", { text: name, attrs: { scope: "row" } }));
    for (const value of [latest, min, max]) tr.append(element("td", { text: formatEnergy(Number.isFinite(value) ? value : NaN), className: "num" }));
    tr.append(element("td", { text: times, className: "num" }));
    summaryBody.append(tr);
  }
}

function restart() {
  series.clear();
  chosen.clear();
  colours.clear();
  selectedLabels.length = 0;
  energyChart.data.datasets = [];
  selectedChart.data.datasets = [];
  ticks = [];
  markers = new Map();
  clear(markerList);
  lastTick = null;
}

function goalText(data) {
  const goal = data.goal || {};
  return describeChange({ goal: goal.name ?? `goal ${goal.id}`, change: data.change, motivation: goal.motivation });
}

/** Load the last MAX_TICKS ticks in one request (columns, GET /api/history/window). */
async function loadHistory() {
  loading = true;
  buffered = [];
  try {
    const [runner, window_] = await Promise.all([api("/api/runner"), api(`/api/history/window?last=${MAX_TICKS}`)]);
    if (runner && runner.run_id !== undefined) runId = runner.run_id;
    const { ticks: numbers, names, selected, energies } = window_;
    const columns = Object.entries(energies);
    for (let i = 0; i < numbers.length; i += 1) {
      const row = {};
      for (const [name, column] of columns) if (column[i] !== null) row[name] = column[i];
      addTick(numbers[i], selected[i] === null ? null : names[selected[i]], row);
    }
    for (const change of window_.goal_changes) addChange(change, Number(change.tick));
  } catch (err) {
    console.error("dbn: history", err);
  }
  loading = false;
  for (const data of buffered) addTick(Number(data.tick), data.selected, data.energies || {});
  buffered = [];
  document.body.dataset.historyLoaded = "true";
  redraw();
}

on("tick", (data) => {
  if (loading) buffered.push(data);
  else {
    addTick(Number(data.tick), data.selected, data.energies || {});
    redraw();
  }
});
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
    restart();
    loadHistory();
  }
});

loadHistory();
start();
