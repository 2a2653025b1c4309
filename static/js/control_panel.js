// Breakpoints and forcing, on every page (app/web/control.py): the banner that says which
// breakpoint paused the run and why, and the "Breakpoints and forcing" panel: the list of
// breakpoints (remove), a form to add one, the behaviours forced or forbidden with the
// ticks left (cancel), and a form to force or forbid a behaviour for N ticks.
// Names come from tags: always inserted as text.

import { api, atStartup, clear, element, on } from "./live.js";

const banner = document.getElementById("breakpoint-banner");
const bannerText = document.getElementById("breakpoint-text");
const summary = document.getElementById("control-summary");
const breakpointList = document.getElementById("breakpoint-list");
const forcedList = document.getElementById("forced-list");
const message = document.getElementById("control-panel-message");
const kind = document.getElementById("bp-kind");
const nameInput = document.getElementById("bp-name");
const nameLabel = document.getElementById("bp-name-label");
const valueInput = document.getElementById("bp-value");
const direction = document.getElementById("bp-direction");
const windowInput = document.getElementById("bp-window");
const forceBehaviour = document.getElementById("force-behaviour");
const forceTicks = document.getElementById("force-ticks");
const names = document.getElementById("control-names");

let control = { forced: [], forbidden: [], breakpoints: [] };
let running = null;
let runnerTick = null; // the runner's tick when last told (a hit of an older tick is not why it is paused)
let hitShown = null; // the hit the banner shows

const DIRECTION = { up: "upward", down: "downward", either: "either way" };
const GOAL_WORDS = {
  goal_discovered: "is discovered",
  goal_waiting: "waits for approval",
  goal_completed: "is completed",
  goal_failed: "fails",
};
const NEEDS = {
  behaviour_selected: ["name"],
  energy_crosses: ["name", "value", "direction"],
  selection_changed: [],
  goal_discovered: ["name"],
  goal_waiting: ["name"],
  goal_completed: ["name"],
  goal_failed: ["name"],
  stuck: ["window"],
  oscillation: ["window"],
};

/** A breakpoint in words, e.g. "energy of Bake crosses 20 upward". */
export function describeBreakpoint(bp) {
  if (bp.kind in GOAL_WORDS) return `${bp.goal ? `goal ${bp.goal}` : "any goal"} ${GOAL_WORDS[bp.kind]}`;
  if (bp.kind === "selection_changed") return "the selection changes";
  if (bp.kind === "behaviour_selected") return `${bp.behaviour} is selected`;
  if (bp.kind === "energy_crosses") return `energy of ${bp.behaviour} crosses ${bp.value} ${DIRECTION[bp.direction] || ""}`.trim();
  const span = bp.window ? `${bp.window} ticks` : "the stuck window";
  return bp.kind === "oscillation" ? `the run oscillates for ${span}` : `no goal progresses for ${span}`;
}

function report(err) {
  message.textContent = err instanceof Error ? err.message : String(err || "");
}

async function call(path, options) {
  report("");
  try {
    return await api(path, options);
  } catch (err) {
    report(err);
    return null;
  }
}

// --- the banner -------------------------------------------------------------------------

function showHit(hit) {
  if (!hit) return;
  hitShown = hit;
  bannerText.textContent = `Paused at tick ${hit.tick} by breakpoint ${hit.id}: ${hit.reason}.`;
  banner.hidden = false;
  document.body.dataset.breakpoint = String(hit.id);
}

function hideHit() {
  banner.hidden = true;
  hitShown = null;
  delete document.body.dataset.breakpoint;
}

document.getElementById("breakpoint-dismiss").addEventListener("click", hideHit);
document.getElementById("breakpoint-resume").addEventListener("click", async () => {
  if (await call("/api/runner/resume", { method: "POST" })) hideHit();
});

on("breakpoint", (hit) => {
  showHit(hit);
  refresh();
});
on("runner", (data) => {
  if (typeof data.running === "boolean") running = data.running;
  if (running && hitShown) hideHit();
});
on("snapshot", (data) => {
  if (data.runner && typeof data.runner.running === "boolean") running = data.runner.running;
  if (data.runner && typeof data.runner.tick === "number") runnerTick = data.runner.tick;
  keepNames(data.behaviours, data.goals);
  refresh();
});

// --- the lists ----------------------------------------------------------------------------

function showBreakpoints() {
  clear(breakpointList);
  for (const bp of control.breakpoints || []) {
    const li = element("li", { attrs: { "data-breakpoint": bp.id } });
    const hits = bp.hits === 1 ? "hit once" : `hit ${bp.hits} times`;
    li.append(element("span", { text: `${bp.id}. ${describeBreakpoint(bp)}` }));
    li.append(element("span", { text: `(${hits})`, className: "control-summary" }));
    const remove = element("button", { text: "Remove", attrs: { type: "button", "aria-label": `Remove breakpoint ${bp.id}` } });
    remove.addEventListener("click", async () => {
      if ((await call(`/api/breakpoints/${bp.id}`, { method: "DELETE" })) !== null) refresh();
    });
    li.append(remove);
    breakpointList.append(li);
  }
  if (!breakpointList.children.length) breakpointList.append(element("li", { text: "No breakpoint.", className: "control-summary" }));
}

function showForced() {
  clear(forcedList);
  const items = [
    ...(control.forced || []).map((f) => ({ ...f, what: "forced" })),
    ...(control.forbidden || []).map((f) => ({ ...f, what: "forbidden" })),
  ];
  for (const item of items) {
    const li = element("li", { attrs: { "data-control": item.what, "data-behaviour": item.behaviour } });
    li.append(element("span", { text: item.what, className: `badge badge-${item.what}` }));
    li.append(element("span", { text: `${item.behaviour}: ${item.ticks} ${item.ticks === 1 ? "tick" : "ticks"} left` }));
    const cancel = element("button", { text: "Cancel", attrs: { type: "button", "aria-label": `Cancel: ${item.behaviour} ${item.what}` } });
    cancel.addEventListener("click", async () => {
      const answer = await call(`/api/behaviours/${encodeURIComponent(item.behaviour)}/release`, { method: "POST" });
      if (answer) keep(answer);
    });
    li.append(cancel);
    forcedList.append(li);
  }
  if (!items.length) forcedList.append(element("li", { text: "Nothing forced or forbidden.", className: "control-summary" }));
}

function showSummary() {
  const parts = [];
  const count = (control.breakpoints || []).length;
  if (count) parts.push(`${count} ${count === 1 ? "breakpoint" : "breakpoints"}`);
  for (const f of control.forced || []) parts.push(`${f.behaviour} forced (${f.ticks})`);
  for (const f of control.forbidden || []) parts.push(`${f.behaviour} forbidden (${f.ticks})`);
  summary.textContent = parts.length ? `: ${parts.join(", ")}` : "";
}

function keep(view) {
  if (!view) return;
  control = { ...control, ...view };
  showBreakpoints();
  showForced();
  showSummary();
  window.dispatchEvent(new CustomEvent("dbn:control", { detail: control }));
}

async function refresh() {
  try {
    const view = await api("/api/control");
    keep(view);
    const hit = view && view.last_hit;
    if (hit && running === false && !hitShown && (runnerTick === null || hit.tick === runnerTick)) showHit(hit);
  } catch {
    // an agent without control, or the server is away: the panel keeps what it showed
  }
}

on("control", keep);
on("tick", (data) => {
  if (typeof data.tick === "number") runnerTick = data.tick;
});

// --- names for the forms --------------------------------------------------------------------

function keepNames(behaviours, goals) {
  const known = Array.isArray(behaviours) ? behaviours.map((b) => b.name).filter((n) => typeof n === "string") : null;
  if (known) {
    const chosen = forceBehaviour.value;
    clear(forceBehaviour);
    for (const name of known) forceBehaviour.append(element("option", { text: name, attrs: { value: name } }));
    if (known.includes(chosen)) forceBehaviour.value = chosen;
  }
  const goalNames = Array.isArray(goals) ? goals.map((g) => g.name) : [];
  clear(names);
  for (const name of [...(known || []), ...goalNames]) names.append(element("option", { attrs: { value: name } }));
}

async function refreshNames() {
  try {
    const [behaviours, goals] = await Promise.all([api("/api/behaviours"), api("/api/goals")]);
    keepNames(behaviours, goals);
  } catch {
    // kept as they were
  }
}
on("network", refreshNames);
on("goal", (data) => {
  if (data.change === "discovered") refreshNames();
});

// --- the forms ----------------------------------------------------------------------------------

function showFields() {
  const needs = NEEDS[kind.value] || [];
  for (const label of document.querySelectorAll("#breakpoint-form [data-field]")) {
    label.hidden = !needs.includes(label.dataset.field);
  }
  nameLabel.textContent = kind.value.startsWith("goal_") ? "Goal (empty: any)" : "Behaviour";
}
kind.addEventListener("change", showFields);
showFields();

document.getElementById("breakpoint-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  const body = { kind: kind.value };
  const needs = NEEDS[kind.value] || [];
  const name = nameInput.value.trim();
  if (needs.includes("name")) {
    if (kind.value.startsWith("goal_")) {
      if (name) body.goal = name;
    } else if (!name) {
      report("behaviour: a name is needed");
      return;
    } else {
      body.behaviour = name;
    }
  }
  if (needs.includes("value")) {
    const value = Number.parseFloat(valueInput.value);
    if (!Number.isFinite(value)) {
      report("value: a number is needed");
      return;
    }
    body.value = value;
    body.direction = direction.value;
  }
  if (needs.includes("window") && windowInput.value.trim()) body.window = Number.parseInt(windowInput.value, 10);
  if ((await call("/api/breakpoints", { method: "POST", body })) !== null) refresh();
});

async function forceOrForbid(what) {
  const name = forceBehaviour.value;
  const ticks = Number.parseInt(forceTicks.value, 10);
  if (!name) {
    report("behaviour: the robot knows none yet");
    return;
  }
  if (!Number.isFinite(ticks) || ticks < 1) {
    report("ticks: a whole number of at least 1 is needed");
    return;
  }
  const answer = await call(`/api/behaviours/${encodeURIComponent(name)}/${what}`, { method: "POST", body: { ticks } });
  if (answer) keep(answer);
}

document.getElementById("force-form").addEventListener("submit", (event) => {
  event.preventDefault();
  forceOrForbid("force");
});
document.getElementById("btn-forbid").addEventListener("click", () => forceOrForbid("forbid"));

atStartup(() => {
  api("/api/runner").then((r) => {
    if (r && typeof r.running === "boolean") running = r.running;
    if (r && typeof r.tick === "number") runnerTick = r.tick;
    refresh();
  }, () => refresh());
  refreshNames();
});
