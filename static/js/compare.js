// Compare page: the energy of each behaviour over the last ticks of two runs side by side
// (GET /api/history/window?run=ID), by default the current run and the run it was forked
// from (GET /api/runs). Names reach the canvases as data and the tables as textContent.

import { api, clear, element, formatEnergy, start } from "./live.js";

/* global uPlot */

const LAST = 3000;
const form = document.getElementById("compare-form");
const message = document.getElementById("compare-message");
const selects = { left: document.getElementById("compare-left"), right: document.getElementById("compare-right") };
const charts = {};

function colour(i) {
  return `hsl(${(i * 137.5) % 360}, 70%, ${i % 2 ? 32 : 40}%)`;
}

function runLabel(run) {
  const origin = run.origin_run_id ? `, fork of run ${run.origin_run_id} at tick ${run.origin_tick}` : "";
  const scenario = String(run.scenario).split("/").pop();
  return `run ${run.id}: ${scenario}, seed ${run.seed}${origin}`;
}

async function show(side, run) {
  const window = await api(`/api/history/window?last=${LAST}&run=${run.id}`);
  document.getElementById(`compare-${side}-heading`).textContent = runLabel(run);
  const change = run.overrides ? JSON.stringify(run.overrides) : "";
  document.getElementById(`compare-${side}-origin`).textContent = change ? `change: ${change}` : "";
  const names = Object.keys(window.energies);
  const data = [window.ticks, ...names.map((n) => window.energies[n])];
  const box = document.getElementById(`compare-${side}-chart`);
  if (charts[side]) charts[side].destroy();
  charts[side] = new uPlot(
    {
      width: Math.max(280, box.clientWidth || 480),
      height: 280,
      scales: { x: { time: false } },
      series: [{ label: "tick" }, ...names.map((n, i) => ({ label: n, stroke: colour(i), width: 1 }))],
      legend: { show: false },
    },
    data,
    box,
  );
  const counts = new Map(names.map((n) => [n, 0]));
  for (const index of window.selected) {
    if (index !== null) {
      const name = window.names[index];
      counts.set(name, (counts.get(name) || 0) + 1);
    }
  }
  const body = document.getElementById(`compare-${side}-body`);
  clear(body);
  for (const [name, count] of counts) {
    const column = window.energies[name] || [];
    const latest = column.length ? column[column.length - 1] : null;
    const row = element("tr");
    row.append(element("td", { text: name }), element("td", { text: String(count), className: "num" }));
    row.append(element("td", { text: latest === null ? "–" : formatEnergy(latest), className: "num" }));
    body.append(row);
  }
  const first = window.ticks[0];
  const last = window.ticks[window.ticks.length - 1];
  document.getElementById(`compare-${side}-caption`).textContent = window.ticks.length
    ? `Ticks ${first} to ${last}: how often each behaviour was selected.`
    : "No ticks.";
}

async function load() {
  const runs = await api("/api/runs?limit=1000");
  const current = (runs.find((r) => r.current) || {}).id;
  const byId = new Map(runs.map((r) => [r.id, r]));
  for (const side of ["left", "right"]) {
    clear(selects[side]);
    for (const run of runs) selects[side].append(element("option", { text: runLabel(run), attrs: { value: String(run.id) } }));
  }
  const mine = byId.get(current) || runs[0];
  const other = (mine && byId.get(mine.origin_run_id)) || runs.find((r) => r.id !== current) || mine;
  if (!mine) return;
  selects.left.value = String(other.id);
  selects.right.value = String(mine.id);
  await compare(byId);
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    compare(byId);
  });
}

async function compare(byId) {
  message.textContent = "";
  try {
    await show("left", byId.get(Number(selects.left.value)));
    await show("right", byId.get(Number(selects.right.value)));
  } catch (error) {
    message.textContent = `Cannot compare: ${error.message}`;
  }
}

start();
load().catch((error) => {
  message.textContent = `Cannot load the runs: ${error.message}`;
});
