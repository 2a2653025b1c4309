// The diff between two ticks (issue 9, item 2), on the Network page: the links gained and
// lost, the goals changed (added, removed, status, motivation), the nodes added and
// removed and the selection, computed here from two records of GET /api/ticks/{tick}.
// Names come from tags: set as textContent only.

import { clear, element, on } from "./live.js";
import { record, viewing } from "./timeline.js";

const form = document.getElementById("diff-form");
const inputA = document.getElementById("diff-a");
const inputB = document.getElementById("diff-b");
const message = document.getElementById("diff-message");
const result = document.getElementById("diff-result");
const lists = {
  gained: document.getElementById("diff-gained"),
  lost: document.getElementById("diff-lost"),
  goals: document.getElementById("diff-goals"),
  nodes: document.getElementById("diff-nodes"),
};
const counts = {
  gained: document.getElementById("diff-gained-count"),
  lost: document.getElementById("diff-lost-count"),
  goals: document.getElementById("diff-goals-count"),
  nodes: document.getElementById("diff-nodes-count"),
};

let latest = null;

/** A link's identity: type, source, target and the proposition it runs through. */
export function linkKey(link) {
  return `${link.type}|${link.source}|${link.target}|${link.proposition ?? ""}`;
}

/** A link in words: "predecessor: Bake → Heat Oven (via Oven On)". */
export function linkText(link) {
  const via = link.proposition ? ` (via ${link.proposition})` : "";
  return `${link.type}: ${link.source} → ${link.target}${via}`;
}

function nodeKey(node) {
  return `${node.kind ?? "behaviour"}|${node.id}`;
}

const percent = (m) => (typeof m === "number" ? `${Math.round(m * 100)}%` : "?");

/** What changed from record `a` to record `b`: {selection: {from, to, changed}, gained,
 * lost (links, sorted by key), goals: [{name, change, text}], nodes: [{key, change}]}. */
export function diffTicks(a, b) {
  const linksOf = (r) => new Map(((r.network || {}).links || []).map((l) => [linkKey(l), l]));
  const la = linksOf(a);
  const lb = linksOf(b);
  const sorted = (keys) => [...keys].sort();
  const gained = sorted([...lb.keys()].filter((k) => !la.has(k))).map((k) => lb.get(k));
  const lost = sorted([...la.keys()].filter((k) => !lb.has(k))).map((k) => la.get(k));

  const goalsOf = (r) => new Map((r.goals || []).map((g) => [String(g.id ?? g.name), g]));
  const ga = goalsOf(a);
  const gb = goalsOf(b);
  const goals = [];
  for (const id of sorted(new Set([...ga.keys(), ...gb.keys()]))) {
    const x = ga.get(id);
    const y = gb.get(id);
    if (!x) goals.push({ name: y.name, change: "added", text: `${y.name}: added (${y.status}, ${percent(y.motivation)})` });
    else if (!y) goals.push({ name: x.name, change: "removed", text: `${x.name}: removed (was ${x.status})` });
    else {
      const parts = [];
      if (x.status !== y.status) parts.push(`${x.status} → ${y.status}`);
      if (percent(x.motivation) !== percent(y.motivation)) parts.push(`motivation ${percent(x.motivation)} → ${percent(y.motivation)}`);
      if (parts.length) goals.push({ name: y.name, change: "changed", text: `${y.name}: ${parts.join(", ")}` });
    }
  }

  const nodesOf = (r) => new Map(((r.network || {}).nodes || []).map((n) => [nodeKey(n), n]));
  const na = nodesOf(a);
  const nb = nodesOf(b);
  const nodes = [
    ...sorted([...nb.keys()].filter((k) => !na.has(k))).map((k) => ({ key: k, change: "added" })),
    ...sorted([...na.keys()].filter((k) => !nb.has(k))).map((k) => ({ key: k, change: "removed" })),
  ];
  const from = a.selected ?? null;
  const to = b.selected ?? null;
  return { selection: { from, to, changed: from !== to }, gained, lost, goals, nodes };
}

function fill(name, items, text) {
  clear(lists[name]);
  counts[name].textContent = String(items.length);
  if (items.length === 0) lists[name].append(element("li", { text: "none", className: "hint" }));
  for (const item of items) lists[name].append(element("li", { text: text(item) }));
}

function showDiff(a, b, d) {
  const sel = d.selection.changed
    ? `selection changed: ${d.selection.from ?? "none"} → ${d.selection.to ?? "none"}`
    : `selection unchanged (${d.selection.to ?? "none"})`;
  message.textContent = `Tick ${a.tick} → tick ${b.tick}: ${sel}; ${d.gained.length} links gained, ${d.lost.length} lost; ${d.goals.length} goals changed.`;
  fill("gained", d.gained, linkText);
  fill("lost", d.lost, linkText);
  fill("goals", d.goals, (g) => g.text);
  fill("nodes", d.nodes, (n) => `${n.key.replace("|", " ")}: ${n.change}`);
  result.hidden = false;
  result.dataset.a = String(a.tick);
  result.dataset.b = String(b.tick);
}

function whole(input) {
  const text = input.value.trim();
  if (text === "") return null;
  const n = Number(text);
  return Number.isInteger(n) ? n : NaN;
}

form.addEventListener("submit", async (event) => {
  event.preventDefault();
  let b = whole(inputB);
  let a = whole(inputA);
  if (Number.isNaN(a) || Number.isNaN(b)) {
    message.textContent = "Ticks A and B: whole numbers are needed.";
    return;
  }
  if (b === null) b = viewing() ?? latest;
  if (a === null && b !== null) a = b - 1;
  if (a === null || b === null) {
    message.textContent = "No tick yet to compare.";
    return;
  }
  inputA.value = String(a);
  inputB.value = String(b);
  message.textContent = `Comparing tick ${a} with tick ${b}…`;
  result.hidden = true;
  try {
    const [ra, rb] = await Promise.all([record(a), record(b)]);
    showDiff(ra, rb, diffTicks(ra, rb));
  } catch (err) {
    message.textContent = err && err.status === 404 ? `Tick ${a} or ${b} is not stored (${err.message}).` : `Compare: ${err.message}`;
  }
});

on("tick", (data) => {
  const t = Number(data.tick);
  if (Number.isFinite(t)) latest = t;
});
on("snapshot", (data) => {
  const t = Number(data.runner && data.runner.tick);
  if (Number.isFinite(t)) latest = t;
});

window.dbnDiff = { diffTicks };
