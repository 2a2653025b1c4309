// The runner controls bar of the shared layout: tick number, pause, resume, step, reset
// with scenario and seed (after a confirmation dialog), and speed (ticks per second).
// Also on every page: the banner of goals waiting for approval, and, while the server
// cannot be reached, every control disabled and the runner state shown as unknown.

import { PAINT_MS, api, atStartup, clear, element, on, paced } from "./live.js";

const tickNumber = document.getElementById("tick-number");
const runnerState = document.getElementById("runner-state");
const scenarioSelect = document.getElementById("scenario-select");
const seedInput = document.getElementById("seed-input");
const speedInput = document.getElementById("speed-input");
const message = document.getElementById("control-message");
const banner = document.getElementById("approval-banner");
const bannerText = document.getElementById("approval-text");
const resetDialog = document.getElementById("reset-dialog");
const resetText = document.getElementById("reset-dialog-text");

let editingSeed = false;
let editingSpeed = false;

function scenarioName(item) {
  return typeof item === "string" ? item : item && (item.name ?? item.id);
}

function showScenarios(scenarios, current) {
  const names = (scenarios || []).map(scenarioName).filter((n) => typeof n === "string");
  if (current && !names.includes(current)) names.push(current);
  const chosen = scenarioSelect.value || current;
  clear(scenarioSelect);
  for (const name of names) {
    scenarioSelect.append(element("option", { text: name, attrs: { value: name } }));
  }
  scenarioSelect.value = names.includes(chosen) ? chosen : current || "";
}

/** Show a runner status ({tick, running, scenario, seed, tick_rate, scenarios}). */
function showRunner(runner) {
  if (!runner) return;
  if (typeof runner.tick === "number") tickNumber.textContent = String(runner.tick);
  if (typeof runner.running === "boolean" && document.body.dataset.live !== "closed") {
    runnerState.textContent = runner.running ? "running" : "paused";
    runnerState.dataset.running = String(runner.running);
    document.body.dataset.running = String(runner.running);
  }
  if (runner.scenarios) showScenarios(runner.scenarios, runner.scenario);
  else if (runner.scenario && !scenarioSelect.value) showScenarios([], runner.scenario);
  if (runner.scenario) document.body.dataset.scenario = runner.scenario;
  if (runner.seed !== undefined && runner.seed !== null && !editingSeed) {
    seedInput.value = String(runner.seed);
  }
  if (typeof runner.tick_rate === "number" && !editingSpeed) {
    speedInput.value = String(runner.tick_rate);
  }
}

function report(err) {
  message.textContent = err instanceof Error ? err.message : String(err);
}

async function command(path, options) {
  message.textContent = "";
  try {
    const answer = await api(path, options);
    // Runner commands answer with the runner's status; a step with {tick, runner}.
    if (answer && typeof answer === "object" && answer.runner) showRunner(answer.runner);
    else if (answer && typeof answer === "object" && !Array.isArray(answer)) showRunner(answer);
    return answer;
  } catch (err) {
    report(err);
    return null;
  }
}

document.getElementById("btn-pause").addEventListener("click", () => command("/api/runner/pause", { method: "POST" }));
document.getElementById("btn-resume").addEventListener("click", () => command("/api/runner/resume", { method: "POST" }));
document.getElementById("btn-step").addEventListener("click", () => command("/api/runner/step", { method: "POST" }));

seedInput.addEventListener("focus", () => { editingSeed = true; });
seedInput.addEventListener("blur", () => { editingSeed = false; });
speedInput.addEventListener("focus", () => { editingSpeed = true; });
speedInput.addEventListener("blur", () => { editingSpeed = false; });

let resetWanted = null; // {scenario, seed} asked for, waiting for the dialog's answer

document.getElementById("reset-form").addEventListener("submit", (event) => {
  event.preventDefault();
  const seed = Number.parseInt(seedInput.value, 10);
  if (!Number.isFinite(seed)) {
    report("seed: a whole number is needed");
    return;
  }
  editingSeed = false;
  resetWanted = { scenario: scenarioSelect.value, seed };
  resetText.textContent =
    `A new run of ${resetWanted.scenario} with seed ${seed} starts from tick 0; ` +
    `the robot forgets what it learned in this run (tick ${tickNumber.textContent}).`;
  resetDialog.returnValue = "";
  resetDialog.showModal();
});

resetDialog.addEventListener("close", () => {
  const wanted = resetWanted;
  resetWanted = null;
  if (resetDialog.returnValue === "reset" && wanted) {
    command("/api/runner/reset", { method: "POST", body: wanted });
  }
});

document.getElementById("speed-form").addEventListener("submit", (event) => {
  event.preventDefault();
  const rate = Number.parseFloat(speedInput.value);
  if (!Number.isFinite(rate) || rate <= 0) {
    report("tick_rate: a number above 0 is needed");
    return;
  }
  editingSpeed = false;
  command("/api/runner", { method: "PATCH", body: { tick_rate: rate } });
});

on("snapshot", (data) => showRunner(data.runner));
on("runner", (data) => showRunner(data));
// The tick number changes up to 1 000 times a second: written on the page's paint clock
// (every PAINT_MS, in the frame where the other live parts change; each write repaints).
const showTickNumber = paced((tick) => { tickNumber.textContent = String(tick); }, PAINT_MS);
on("tick", (data) => {
  if (typeof data.tick === "number") showTickNumber(data.tick);
});

// --- goals waiting for approval (every page) --------------------------------------

const goalStatus = new Map(); // id → {name, status}

function showBanner() {
  const waiting = [...goalStatus.values()].filter((g) => g.status === "new").map((g) => g.name);
  banner.hidden = waiting.length === 0;
  bannerText.textContent = waiting.length === 1
    ? `1 goal waits for your approval: ${waiting[0]}.`
    : `${waiting.length} goals wait for your approval: ${waiting.join(", ")}.`;
  document.body.dataset.waiting = String(waiting.length);
}

function keepGoals(list) {
  if (!Array.isArray(list)) return;
  goalStatus.clear();
  for (const g of list) goalStatus.set(g.id, { name: g.name, status: g.status });
  showBanner();
}

on("snapshot", (data) => keepGoals(data.goals));
on("goal", (data) => {
  const g = data.goal;
  if (!g || g.id === undefined) return;
  goalStatus.set(g.id, { name: g.name, status: g.status });
  showBanner();
});
atStartup(() => api("/api/goals").then(keepGoals, () => {}));

// --- disconnected: controls off, state unknown --------------------------------------

/** Disable (or give back) every control that talks to the server; the ones that only
 * act on the page (marked data-offline-ok, or inside such an element) stay usable. */
export function setOffline(offline) {
  for (const el of document.querySelectorAll("button, input, select, textarea")) {
    if (el.closest("[data-offline-ok], dialog")) continue;
    if (offline && !el.disabled) {
      el.disabled = true;
      el.dataset.offline = "true";
    } else if (!offline && el.dataset.offline === "true") {
      el.disabled = false;
      delete el.dataset.offline;
    }
  }
  if (offline) {
    runnerState.textContent = "unknown (disconnected)";
    runnerState.dataset.running = "unknown";
    delete document.body.dataset.running;
  }
}

window.addEventListener("dbn:live", (event) => {
  const offline = event.detail.state === "closed";
  setOffline(offline);
  if (!offline && event.detail.state === "open") api("/api/runner").then(showRunner, () => {});
});

atStartup(() => api("/api/runner").then(showRunner, report));
