// The decision inspector (issue 9, item 1): for the tick the timeline shows (the latest
// one while live), every behaviour with its energy, executable flag, commitment bonus and
// its energy split by source ("parts", which add up to the energy), the threshold θ, the
// iterations, the winner, the runner-up, the margin and the reason in words, from
// GET /api/ticks/{tick}; and, on request, the spreading iteration by iteration
// (GET /api/ticks/{tick}/iterations).
//
// While live it follows the stream at most every LIVE_MS and only while it is on screen.
// Names come from tags: set as textContent only.

import { clear, element, formatEnergy, on, api } from "./live.js";
import { follow, record, viewing } from "./timeline.js";

const LIVE_MS = 2000;
const MAX_ITERATION_COLUMNS = 60;
const PART_ORDER = ["goal", "protected_goal", "environment", "predecessor", "successor", "conflictor", "carried_over", "decay", "normalisation"];
const PART_COLOUR = {
  goal: "#b35a00",
  protected_goal: "#7a3b98",
  environment: "#6b7684",
  predecessor: "#2459c4",
  successor: "#1d7a44",
  conflictor: "#b03125",
  carried_over: "#8c96a3",
  decay: "#3d4654",
  normalisation: "#3d4654",
};

const section = document.getElementById("inspector");
const tickLabel = document.getElementById("insp-tick");
const reasonLabel = document.getElementById("insp-reason");
const avoidedLabel = document.getElementById("insp-avoided");
const facts = {
  selected: document.getElementById("insp-selected"),
  runnerUp: document.getElementById("insp-runner-up"),
  margin: document.getElementById("insp-margin"),
  threshold: document.getElementById("insp-threshold"),
  iterations: document.getElementById("insp-iterations"),
  reason: document.getElementById("insp-reason-code"),
};
const legend = document.getElementById("insp-legend");
const head = document.getElementById("insp-head");
const body = document.getElementById("insp-body");
const iterDetails = document.getElementById("insp-iter-details");
const levels = document.getElementById("insp-levels");
const levelList = document.getElementById("insp-level-list");
const executedLabel = document.getElementById("insp-executed");
const iterHint = document.getElementById("insp-iter-hint");
const iterHead = document.getElementById("insp-iter-head");
const iterBody = document.getElementById("insp-iter-body");

let current = null; // the record shown
let latest = null; // latest live tick
let onScreen = false;
let liveTimer = null;
let liveBusy = false;

const words = (key) => String(key).replace(/_/g, " ");
const num = (v) => (typeof v === "number" && Number.isFinite(v) ? v : 0);

function colourOf(key, i) {
  return PART_COLOUR[key] || `hsl(${Math.round((i * 137.508) % 360)}, 55%, 35%)`;
}

/** Part names in a stable order: the known sources first, then any others by name. */
function partKeys(behaviours) {
  const seen = new Set();
  for (const b of behaviours) for (const k of Object.keys(b.parts || {})) seen.add(k);
  const known = PART_ORDER.filter((k) => seen.has(k));
  const others = [...seen].filter((k) => !PART_ORDER.includes(k)).sort();
  return [...known, ...others];
}

/** Energy at selection: the energy plus the commitment bonus. */
function score(b) {
  return num(b.energy) + num(b.bonus);
}

function scoreText(b) {
  return num(b.bonus) ? `${formatEnergy(num(b.energy))} + bonus ${formatEnergy(num(b.bonus))}` : formatEnergy(num(b.energy));
}

/** Why the selected behaviour won, in words (the record's `reason` names the rule). */
export function reasonText(r) {
  const byName = new Map((r.behaviours || []).map((b) => [b.name, b]));
  const code = String(r.reason ?? "").toLowerCase();
  const theta = typeof r.threshold === "number" ? ` θ ${formatEnergy(r.threshold)}` : " the threshold";
  if (r.selected === null || r.selected === undefined) {
    return `No behaviour was selected: no executable behaviour reached${theta}.`;
  }
  const sel = byName.get(r.selected) || { energy: null, bonus: 0 };
  const ru = r.runner_up !== null && r.runner_up !== undefined ? byName.get(r.runner_up) : null;
  const against = ru ? ` > ${r.runner_up} ${formatEnergy(score(ru))}` : "";
  if (code.includes("commit")) return `${r.selected} won by commitment: ${scoreText(sel)}${against}`;
  if (code.includes("only")) return `${r.selected} won as the only executable behaviour above${theta}: ${scoreText(sel)}`;
  if (code.includes("tie")) {
    return `${r.selected} won a tie by declaration order: ${scoreText(sel)}${ru ? ` = ${r.runner_up} ${formatEnergy(score(ru))}` : ""}`;
  }
  if (code.includes("energy") || code.includes("most")) {
    const margin = typeof r.margin === "number" ? ` (margin ${formatEnergy(r.margin)})` : "";
    return `${r.selected} won with the most energy: ${scoreText(sel)}${against}${margin}`;
  }
  return `${r.selected} won (${words(r.reason ?? "no reason given")}): ${scoreText(sel)}${against}`;
}

function cell(tag, text, { className, value, attrs } = {}) {
  const el = element(tag, { text, className, attrs });
  if (typeof value === "number") el.dataset.value = String(value);
  return el;
}

function showLegend(keys) {
  clear(legend);
  keys.forEach((key, i) => {
    const li = element("li");
    const swatch = element("span", { className: "part-swatch", attrs: { "aria-hidden": "true" } });
    swatch.style.background = colourOf(key, i);
    li.append(swatch, document.createTextNode(words(key)));
    legend.append(li);
  });
}

function partsBar(b, keys, widest) {
  const bar = element("div", { className: "parts-bar", attrs: { "aria-hidden": "true" } });
  keys.forEach((key, i) => {
    const v = num((b.parts || {})[key]);
    if (!v || !widest) return;
    const span = element("span");
    const colour = colourOf(key, i);
    span.style.width = `${(Math.abs(v) / widest) * 100}%`;
    span.style.background = v < 0 ? `repeating-linear-gradient(45deg, ${colour} 0 3px, #ffffff 3px 5px)` : colour;
    span.title = `${words(key)} ${formatEnergy(v)}`;
    bar.append(span);
  });
  return bar;
}

/** Draw record `r` (GET /api/ticks/{tick}). */
export function showDecision(r) {
  if (!r || typeof r !== "object") return;
  current = r;
  const behaviours = Array.isArray(r.behaviours) ? [...r.behaviours] : [];
  behaviours.sort((a, b) => score(b) - score(a) || String(a.name).localeCompare(String(b.name)));
  const keys = partKeys(behaviours);
  tickLabel.textContent = String(r.tick);
  reasonLabel.textContent = reasonText(r);
  showAvoided(r);
  facts.selected.textContent = r.selected ?? "none";
  facts.runnerUp.textContent = r.runner_up ?? "none";
  facts.margin.textContent = typeof r.margin === "number" ? formatEnergy(r.margin) : "–";
  facts.threshold.textContent = typeof r.threshold === "number" ? formatEnergy(r.threshold) : "–";
  facts.iterations.textContent = r.iterations ?? "–";
  facts.reason.textContent = r.reason ? words(r.reason) : "–";
  showLegend(keys);

  clear(head);
  for (const [text, num_] of [["behaviour", false], ["energy", true], ["bonus", true], ["at selection", true], ["executable", false], ["parts", false]]) {
    head.append(element("th", { text, className: num_ ? "num" : "", attrs: { scope: "col" } }));
  }
  for (const key of keys) head.append(element("th", { text: words(key), className: "num", attrs: { scope: "col" } }));
  head.append(element("th", { text: "sum of parts", className: "num", attrs: { scope: "col" } }));

  const widest = Math.max(0, ...behaviours.map((b) => keys.reduce((s, k) => s + Math.abs(num((b.parts || {})[k])), 0)));
  clear(body);
  for (const b of behaviours) {
    const tr = element("tr");
    tr.dataset.behaviour = String(b.name);
    if (b.name === r.selected) tr.classList.add("winner");
    if (b.name === r.runner_up) tr.classList.add("runner-up");
    const name = cell("th", b.name, { attrs: { scope: "row" } });
    if (b.name === r.selected) name.append(document.createTextNode(" (selected)"));
    else if (b.name === r.runner_up) name.append(document.createTextNode(" (runner-up)"));
    tr.append(
      name,
      cell("td", formatEnergy(num(b.energy)), { className: "num", value: num(b.energy), attrs: { "data-field": "energy" } }),
      cell("td", formatEnergy(num(b.bonus)), { className: "num", value: num(b.bonus), attrs: { "data-field": "bonus" } }),
      cell("td", formatEnergy(score(b)), { className: "num", value: score(b), attrs: { "data-field": "score" } }),
      cell("td", b.executable ? "yes" : "no", { attrs: { "data-field": "executable" } }),
    );
    const barCell = element("td");
    barCell.append(partsBar(b, keys, widest));
    tr.append(barCell);
    let sum = 0;
    for (const key of keys) {
      const v = (b.parts || {})[key];
      sum += num(v);
      const td = cell("td", typeof v === "number" ? formatEnergy(v) : "–", { className: "num", value: typeof v === "number" ? v : undefined, attrs: { "data-part": key } });
      if (num(v) < 0) td.classList.add("negative");
      tr.append(td);
    }
    tr.append(cell("td", formatEnergy(sum), { className: "num", value: sum, attrs: { "data-field": "sum" } }));
    body.append(tr);
  }
  showLevels(r);
  section.dataset.tick = String(r.tick);
  if (iterDetails.open) showIterations();
  else {
    clear(iterHead);
    clear(iterBody);
    iterHint.textContent = "";
  }
}

/** The behaviours kept out of the network this tick (dead ends, suspended actions), and why. */
function showAvoided(r) {
  const found = Array.isArray(r.avoided) ? r.avoided : [];
  avoidedLabel.hidden = found.length === 0;
  avoidedLabel.textContent = found.length
    ? `Kept out of the network this tick: ${found.map((a) => `${a.behaviour} (${a.reason ?? "dead end"})`).join("; ")}.`
    : "";
}

/** The sub-networks' decisions of a tick (hierarchical networks): per level its path, the
 * behaviour it selected and its behaviours by energy, executable ones marked. */
function showLevels(r) {
  const found = Array.isArray(r.subnetworks) ? r.subnetworks : [];
  levels.hidden = found.length === 0;
  clear(levelList);
  executedLabel.textContent = r.executed ?? "none";
  for (const level of found) {
    const item = element("li");
    item.dataset.path = (level.path || []).join(" › ");
    const path = (level.path || []).map(String).join(" › ");
    item.append(element("strong", { text: path }), document.createTextNode(`: selected ${level.selected ?? "none"}`));
    const executable = new Set(level.executable || []);
    const ranked = Object.entries(level.energies || {}).sort((a, b) => num(b[1]) - num(a[1]));
    const list = element("ul");
    for (const [name, energy] of ranked) {
      const mark = executable.has(name) ? ", executable" : "";
      list.append(element("li", { text: `${name}: ${formatEnergy(num(energy))}${mark}` }));
    }
    item.append(list);
    levelList.append(item);
  }
}

/** Rows {iteration, threshold, selected, energies: {behaviour: energy}} from the answer of
 * GET /api/ticks/{tick}/iterations (its `steps`). */
function iterationRows(data) {
  const list = data && Array.isArray(data.steps) ? data.steps : [];
  return list.map((item, i) => ({
    iteration: item.iteration ?? i + 1,
    threshold: item.threshold,
    selected: item.selected ?? null,
    energies: item.energies && typeof item.energies === "object" ? item.energies : {},
  }));
}

async function showIterations() {
  if (!current) return;
  const tick = current.tick;
  iterHint.textContent = `Loading tick ${tick}…`;
  let data;
  try {
    data = await api(`/api/ticks/${encodeURIComponent(tick)}/iterations`);
  } catch (err) {
    iterHint.textContent = `Iterations of tick ${tick}: ${err.message}`;
    return;
  }
  if (!current || current.tick !== tick) return;
  const rows = iterationRows(data);
  const shownRows = rows.slice(-MAX_ITERATION_COLUMNS);
  iterHint.textContent = rows.length > shownRows.length
    ? `${rows.length} iterations; the last ${shownRows.length} shown.`
    : `${rows.length} iterations.`;
  const names = [...new Set(shownRows.flatMap((r) => Object.keys(r.energies).filter((k) => typeof r.energies[k] === "number")))].sort();
  clear(iterHead);
  clear(iterBody);
  iterHead.append(element("th", { text: "behaviour", attrs: { scope: "col" } }));
  for (const r of shownRows) iterHead.append(element("th", { text: String(r.iteration), attrs: { scope: "col" } }));
  for (const name of names) {
    const tr = element("tr");
    tr.append(element("th", { text: name, attrs: { scope: "row" } }));
    for (const r of shownRows) tr.append(element("td", { text: formatEnergy(r.energies[name]) }));
    iterBody.append(tr);
  }
  const theta = element("tr");
  theta.append(element("th", { text: "threshold θ", attrs: { scope: "row" } }));
  for (const r of shownRows) theta.append(element("td", { text: formatEnergy(r.threshold) }));
  const pick = element("tr");
  pick.append(element("th", { text: "selects", attrs: { scope: "row" } }));
  for (const r of shownRows) pick.append(element("td", { text: r.selected ?? "–" }));
  iterBody.append(theta, pick);
  iterBody.dataset.iterations = String(rows.length);
}
iterDetails.addEventListener("toggle", () => iterDetails.open && showIterations());

// --- live: the latest tick, while the panel is on screen ----------------------------

async function refreshLive() {
  liveTimer = null;
  if (viewing() !== null || latest === null || !onScreen || document.hidden || liveBusy) return;
  if (current && current.tick === latest) return;
  liveBusy = true;
  const tick = latest;
  try {
    const r = await record(tick);
    if (viewing() === null) showDecision(r);
  } catch (err) {
    if (!(err && err.status === 404)) console.error("dbn: decision", err);
  }
  liveBusy = false;
}

/** A refresh in LIVE_MS (at once when nothing is shown yet); none while the panel is off
 * screen or the tab hidden (the observer and visibilitychange ask again), so ticks cost
 * no timer each. */
function liveSoon() {
  if (liveTimer !== null || !onScreen || document.hidden) return;
  liveTimer = window.setTimeout(refreshLive, current ? LIVE_MS : 0);
}

on("tick", (data) => {
  const t = Number(data.tick);
  if (Number.isFinite(t)) latest = t;
  liveSoon();
});
on("snapshot", (data) => {
  const t = Number(data.runner && data.runner.tick);
  if (Number.isFinite(t)) latest = t;
  liveSoon();
});

new IntersectionObserver((entries) => {
  onScreen = entries.some((e) => e.isIntersecting);
  if (onScreen) liveSoon();
}).observe(section);
document.addEventListener("visibilitychange", () => {
  if (!document.hidden) liveSoon();
});

follow({
  show: showDecision,
  live: () => {
    current = null;
    liveSoon();
  },
});
