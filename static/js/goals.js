// Goals page (figures 3-6 and 5-9): current, new, failed, cancelled and completed goals
// with their motivation, kept in step with the service over the live stream.
//
// A card whose slider a person is moving keeps that value until it is sent or the goal
// changes status, so live updates never snatch an edit away. A command reads the typed
// motivation once, when it is clicked, before any answer can refill the card (approve
// used to lose it). Every goal command carries `If-Match: "<version>"` when the goal has
// a version; a 412 answer (another tab changed the goal first) shows the newer goal and
// says so instead of overwriting it.

import { ApiError, api, element, on, start } from "./live.js";
import { follow, viewing } from "./timeline.js";

const COLUMN_OF_STATUS = {
  active: "current",
  new: "new",
  failed: "failed",
  cancelled: "cancelled",
  completed: "completed",
};
const COLUMNS = ["current", "new", "failed", "cancelled", "completed"];
const lists = Object.fromEntries(COLUMNS.map((c) => [c, document.querySelector(`[data-list="${c}"]`)]));
const counts = Object.fromEntries(COLUMNS.map((c) => [c, document.querySelector(`[data-count="${c}"]`)]));
const template = document.getElementById("goal-card-template");
const clientCount = document.getElementById("client-count");

const goals = new Map(); // id → goal
const cards = new Map(); // id → <li>

function percent(motivation) {
  return Math.round(Math.min(Math.max(Number(motivation) || 0, 0), 1) * 100);
}

function setInputs(card, value) {
  card.querySelector(".goal-slider").value = String(value);
  card.querySelector(".goal-number").value = String(value);
}

/** The motivation typed on the card, 0..1; throws a readable error otherwise. */
function typedMotivation(card) {
  const value = Number.parseFloat(card.querySelector(".goal-number").value);
  if (!Number.isFinite(value) || value < 0 || value > 100) {
    throw new Error("motivation: a number from 0 to 100 % is needed");
  }
  return value / 100;
}

function showError(card, err) {
  card.querySelector(".goal-error").textContent = err ? (err instanceof Error ? err.message : String(err)) : "";
}

function showNotice(card, text) {
  card.querySelector(".goal-notice").textContent = text || "";
}

/** `If-Match` for the goal's current version, when the service gives goals versions. */
function versionHeaders(id) {
  const goal = goals.get(id);
  return goal && Number.isInteger(goal.version) ? { "If-Match": `"${goal.version}"` } : {};
}

function setButtons(card, busy) {
  // Offline, or a past tick shown (timeline.js): goals can only be changed now, live.
  const offline = document.body.dataset.live === "closed" || viewing() !== null;
  for (const button of card.querySelectorAll("button, input")) {
    button.disabled = busy || offline;
    if (offline && !busy) button.dataset.offline = "true";
  }
}

/** The goal a 412 answer carries (the body is the goal, or has it under `goal`). */
function goalOf412(err) {
  const data = err.data;
  if (!data || typeof data !== "object") return null;
  if (data.goal && typeof data.goal === "object") return data.goal;
  if (data.detail && typeof data.detail === "object" && data.detail.goal) return data.detail.goal;
  return "id" in data && "status" in data ? data : null;
}

/** Run the steps in order, each with the goal's latest version; stop at the first error. */
async function act(card, id, steps, typed) {
  showError(card, null);
  showNotice(card, "");
  setButtons(card, true);
  try {
    for (const step of steps) {
      const answer = await step();
      if (answer && typeof answer === "object" && "id" in answer && "status" in answer) applyGoal(answer);
    }
    card.dataset.dirty = "false";
  } catch (err) {
    const newer = err instanceof ApiError && err.status === 412 ? goalOf412(err) : null;
    if (newer) {
      applyGoal(newer, { force: true });
      const mine = typed === undefined ? "" : ` instead of your ${Math.round(typed * 100)}%`;
      showNotice(card, `Changed elsewhere meanwhile: now ${newer.status}, ${percent(newer.motivation)}% (shown here${mine}). Nothing was overwritten; send again to apply yours.`);
    } else {
      showError(card, err);
    }
  } finally {
    setButtons(card, false);
  }
}

function patch(id, motivation) {
  return () => api(`/api/goals/${encodeURIComponent(id)}`, {
    method: "PATCH",
    body: { motivation },
    headers: versionHeaders(id),
  });
}

function post(id, verb, body = {}) {
  return () => api(`/api/goals/${encodeURIComponent(id)}/${verb}`, { method: "POST", body, headers: versionHeaders(id) });
}

/** Run `build(typed)` → steps with the motivation typed now, or show why it is invalid. */
function withTyped(card, id, build) {
  let typed;
  try {
    typed = typedMotivation(card);
  } catch (err) {
    showError(card, err);
    return;
  }
  const steps = build(typed);
  if (steps) act(card, id, steps, typed);
}

function buildCard(id) {
  const card = template.content.firstElementChild.cloneNode(true);
  card.dataset.goalId = String(id);
  card.dataset.dirty = "false";
  const slider = card.querySelector(".goal-slider");
  const number = card.querySelector(".goal-number");
  slider.addEventListener("input", () => {
    number.value = slider.value;
    card.dataset.dirty = "true";
  });
  number.addEventListener("input", () => {
    const value = Number.parseFloat(number.value);
    if (Number.isFinite(value)) slider.value = String(Math.min(Math.max(value, 0), 100));
    card.dataset.dirty = "true";
  });
  card.querySelector(".goal-form").addEventListener("submit", (event) => {
    event.preventDefault();
    withTyped(card, id, (typed) => [patch(id, typed)]);
  });
  card.querySelector(".btn-cancel").addEventListener("click", () => act(card, id, [post(id, "cancel")]));
  // Approve with the motivation typed: sent with the approval, and (for a service that
  // does not take it there) set first by PATCH, in that order, from the value read now.
  card.querySelector(".btn-approve").addEventListener("click", () => {
    withTyped(card, id, (typed) => {
      const goal = goals.get(id);
      const steps = [];
      if (!goal || percent(goal.motivation) !== Math.round(typed * 100)) steps.push(patch(id, typed));
      steps.push(post(id, "approve", { motivation: typed }));
      return steps;
    });
  });
  const restart = () => withTyped(card, id, (typed) => {
    const steps = [];
    if (card.dataset.dirty === "true") steps.push(patch(id, typed));
    steps.push(post(id, "restart"));
    return steps;
  });
  card.querySelector(".btn-restart").addEventListener("click", restart);
  card.querySelector(".btn-retry").addEventListener("click", restart);
  card.querySelector(".btn-bring-back").addEventListener("click", () => {
    withTyped(card, id, (typed) => {
      if (typed <= 0) {
        showError(card, "Bring back: give the goal a motivation above 0 %");
        return null;
      }
      return [patch(id, typed)];
    });
  });
  return card;
}

function fillCard(card, goal, previous, force) {
  card.dataset.status = goal.status;
  card.dataset.goalName = goal.name;
  if (Number.isInteger(goal.version)) card.dataset.version = String(goal.version);
  card.querySelector(".goal-name").textContent = goal.name;
  card.querySelector(".goal-motivation").textContent = `${percent(goal.motivation)}%`;
  card.querySelector(".goal-status").textContent = goal.status === "new" ? "waiting for approval" : goal.status;
  card.querySelector(".goal-source").textContent = goal.source ? `· from tag ${goal.source}` : "";
  card.querySelector(".goal-reason").textContent = goal.status === "failed" && goal.reason ? `Reason: ${goal.reason}` : "";
  const statusChanged = previous && previous.status !== goal.status;
  if (force || card.dataset.dirty !== "true" || statusChanged) {
    card.dataset.dirty = "false";
    setInputs(card, percent(goal.motivation));
  }
}

function byId(a, b) {
  const x = Number(a.id);
  const y = Number(b.id);
  if (Number.isFinite(x) && Number.isFinite(y)) return x - y;
  return String(a.id).localeCompare(String(b.id));
}

function layout() {
  const columns = Object.fromEntries(COLUMNS.map((c) => [c, []]));
  for (const goal of [...goals.values()].sort(byId)) {
    const column = COLUMN_OF_STATUS[goal.status];
    if (column) columns[column].push(cards.get(goal.id));
    else cards.get(goal.id).remove();
  }
  for (const [column, wanted] of Object.entries(columns)) {
    const list = lists[column];
    const present = [...list.children];
    const same = present.length === wanted.length && present.every((el, i) => el === wanted[i]);
    if (!same) for (const card of wanted) list.append(card);
    counts[column].textContent = String(wanted.length);
    list.closest(".goal-column").dataset.empty = String(wanted.length === 0);
  }
}

/** Show `goal`; an older version than the one shown (a late event) is ignored. */
function applyGoal(goal, { force = false, ordered = true } = {}) {
  if (!goal || goal.id === undefined) return;
  const previous = goals.get(goal.id);
  if (!force && ordered && previous && Number.isInteger(previous.version) && Number.isInteger(goal.version) && goal.version < previous.version) return;
  goals.set(goal.id, goal);
  let card = cards.get(goal.id);
  if (!card) {
    card = buildCard(goal.id);
    cards.set(goal.id, card);
    if (document.body.dataset.live === "closed") setButtons(card, false);
  }
  fillCard(card, goal, previous, force);
  layout();
}

function removeGoal(id) {
  goals.delete(id);
  const card = cards.get(id);
  if (card) card.remove();
  cards.delete(id);
  layout();
}

function applyAll(list) {
  if (!Array.isArray(list)) return;
  const seen = new Set(list.map((g) => g.id));
  for (const id of [...goals.keys()]) if (!seen.has(id)) removeGoal(id);
  for (const goal of list) applyGoal(goal, { ordered: false }); // a new run may reuse ids
}

function showClients(count) {
  if (typeof count === "number") clientCount.textContent = String(count);
}

let snapshotSeen = false;

on("snapshot", (data) => {
  snapshotSeen = true;
  if (viewing() === null) applyAll(data.goals);
});
on("goal", (data) => viewing() === null && applyGoal(data.goal));
on("clients", (data) => showClients(data.count));

// Show the goals at once; the stream's snapshot, newer, wins if it came first.
api("/api/goals").then((list) => snapshotSeen || viewing() !== null || applyAll(list), (err) => console.error("dbn: goals", err));

function setAllButtons() {
  for (const card of cards.values()) setButtons(card, false);
}
// After the controls bar gives the buttons back on reconnecting: not while in the past.
window.addEventListener("dbn:live", () => viewing() !== null && setAllButtons());
// A past tick: the goals as they were then, read only; back to live: the goals of now.
follow({
  show: (record) => {
    // A record's goals carry no store id: the card of the goal with that name is reused.
    const idByName = new Map([...goals.values()].map((g) => [g.name, g.id]));
    const past = (record.goals || []).map((g) => ({ ...g, id: g.id ?? idByName.get(g.name) ?? `past:${g.name}` }));
    applyAll(past);
    setAllButtons();
  },
  live: () => {
    setAllButtons();
    api("/api/goals").then((list) => viewing() === null && applyAll(list), (err) => console.error("dbn: goals", err));
  },
});
start();
