// Runs page: the store's robots and runs (GET /api/robots, GET /api/runs, older pages
// through the answer's Link rel="next"), and a run opened read-only (?run=ID in the
// address, so it can be linked): its goals, tags and energies come from the read routes
// with ?run=ID, nothing on this page can change it. The runner controls above still steer
// the live run of this service's robot.

import { api, clear, element, formatEnergy, start } from "./live.js";

/* global uPlot */

const robotSelect = document.getElementById("robot-select");
const runsBody = document.getElementById("runs-body");
const runsCaption = document.getElementById("runs-caption");
const moreButton = document.getElementById("runs-more");
const message = document.getElementById("runs-message");
const view = document.getElementById("run-view");
let nextPage = null;
let chart = null;

function when(iso) {
  const date = new Date(iso.endsWith("Z") || iso.includes("+") ? iso : `${iso}Z`);
  return Number.isNaN(date.getTime()) ? iso : date.toLocaleString();
}

function cell(text, className) {
  return element("td", { text, className });
}

function runRow(run) {
  const tr = element("tr", { attrs: { "data-run": run.id } });
  const extent = run.ticks ? `${run.ticks} (${run.first_tick}–${run.last_tick})` : "0";
  tr.append(
    cell(run.id, "num"),
    cell(run.robot),
    cell(run.scenario),
    cell(run.seed, "num"),
    cell(extent, "num"),
    cell(when(run.created)),
    cell(when(run.updated)),
  );
  const open = element("a", { text: run.current ? "Open (live run)" : "Open", attrs: { href: `/runs?run=${run.id}` } });
  open.addEventListener("click", (event) => {
    event.preventDefault();
    history.pushState(null, "", `/runs?run=${run.id}`);
    openRun(run.id);
  });
  const td = element("td");
  td.append(open);
  tr.append(td);
  return tr;
}

/** The path of an answer's Link rel="next", or null. */
function nextLink(response) {
  const link = response.headers.get("Link") || "";
  const match = link.match(/<([^>]+)>;\s*rel="next"/);
  return match ? match[1] : null;
}

async function loadRuns(path, append) {
  message.textContent = "";
  const response = await fetch(path, { headers: { Accept: "application/json" }, credentials: "same-origin" });
  const data = await response.json();
  if (!response.ok) {
    message.textContent = `${response.status}: ${data.detail || response.statusText}`;
    return;
  }
  if (!append) clear(runsBody);
  for (const run of data) runsBody.append(runRow(run));
  nextPage = nextLink(response);
  moreButton.hidden = nextPage === null;
  const count = runsBody.children.length;
  runsCaption.textContent = count ? `${count} run${count === 1 ? "" : "s"}, newest first.` : "No runs yet.";
}

function runsPath() {
  const robot = robotSelect.value;
  return robot ? `/api/runs?robot=${encodeURIComponent(robot)}` : "/api/runs";
}

async function loadRobots() {
  const robots = await api("/api/robots");
  for (const robot of robots) {
    const label = `${robot.name} (${robot.runs} run${robot.runs === 1 ? "" : "s"})${robot.current ? ", this service" : ""}`;
    robotSelect.append(element("option", { text: label, attrs: { value: robot.name } }));
  }
}

function drawChart(window_) {
  const box = document.getElementById("run-chart");
  if (chart) chart.destroy();
  chart = null;
  clear(box);
  const names = Object.keys(window_.energies);
  if (!window_.ticks.length || typeof uPlot === "undefined") {
    box.append(element("p", { className: "hint", text: "No stored ticks." }));
    return;
  }
  const series = [{ label: "tick" }, ...names.map((name, i) => ({
    label: name,
    stroke: `hsl(${(i * 137.5) % 360} 70% 35%)`,
    width: 1.5,
    value: (_u, v) => formatEnergy(v),
  }))];
  const data = [window_.ticks, ...names.map((name) => window_.energies[name])];
  const width = Math.max(320, box.clientWidth || 800);
  chart = new uPlot({ width, height: 360, series, scales: { x: { time: false } } }, data, box);
}

function fillTable(body, rows) {
  clear(body);
  for (const values of rows) {
    const tr = element("tr");
    for (const [text, className] of values) tr.append(cell(text, className));
    body.append(tr);
  }
}

async function openRun(id) {
  message.textContent = "";
  try {
    const [goals, tags, window_] = await Promise.all([
      api(`/api/goals?run=${id}`),
      api(`/api/tags?run=${id}`),
      api(`/api/history/window?run=${id}&last=5000`),
    ]);
    view.hidden = false;
    document.getElementById("run-id").textContent = String(id);
    const row = runsBody.querySelector(`tr[data-run="${id}"]`);
    document.getElementById("run-summary").textContent = row
      ? `${row.children[1].textContent} · ${row.children[2].textContent} · seed ${row.children[3].textContent} · ${row.children[4].textContent} ticks stored`
      : "";
    document.getElementById("run-csv").href = `/api/history.csv?run=${id}`;
    fillTable(document.getElementById("run-goals"), goals.map((g) => [
      [g.name], [g.status], [`${Math.round(g.motivation * 100)} %`, "num"], [g.reason || ""],
    ]));
    fillTable(document.getElementById("run-tags"), tags.map((t) => [
      [t.tick, "num"], [t.object], [t.accepted ? "yes" : "no"], [t.reason || ""],
    ]));
    drawChart(window_);
  } catch (err) {
    view.hidden = true;
    message.textContent = err.message;
  }
}

function openFromAddress() {
  const id = Number(new URLSearchParams(location.search).get("run"));
  if (Number.isInteger(id) && id > 0) openRun(id);
  else view.hidden = true;
}

robotSelect.addEventListener("change", () => loadRuns(runsPath(), false));
moreButton.addEventListener("click", () => nextPage && loadRuns(nextPage, true));
window.addEventListener("popstate", openFromAddress);

(async () => {
  try {
    await loadRobots();
  } catch (err) {
    message.textContent = err.message;
  }
  await loadRuns(runsPath(), false);
  openFromAddress();
})();
start();
