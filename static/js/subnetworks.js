// Behaviour net page, "Sub-networks" panel: the network each high-level behaviour runs
// while it is selected (app/agent/hierarchy.py), nested as deep as the hierarchy goes.
// The network view (GET /api/network, the `network` and `snapshot` events) gives every
// high-level node a `subnetwork` ({behaviour, path, running, selected, goals, nodes,
// links}); `tick` events carry `subnetworks` (each running sub-network's decision: its
// selection and energies) and `executed`, which update the panel in place. Text from tags
// is only ever set as text.

import { api, clear, element, formatEnergy, on, throttle } from "./live.js";

const panel = document.getElementById("subnetworks");
const body = document.getElementById("subnetwork-body");
const executedLabel = document.getElementById("subnetwork-executed");
let trees = []; // the top-level nodes' `subnetwork`s, as last fetched

function collect(network) {
  const out = [];
  for (const node of (network && network.nodes) || []) {
    if (node && node.subnetwork) out.push(node.subnetwork);
  }
  return out;
}

function key(path) {
  return JSON.stringify(path);
}

/** Every sub-network of the trees by its path. */
function byPath(list, into = new Map()) {
  for (const sub of list) {
    into.set(key(sub.path), sub);
    byPath(collectNodes(sub), into);
  }
  return into;
}

function collectNodes(sub) {
  return (sub.nodes || []).filter((n) => n.subnetwork).map((n) => n.subnetwork);
}

function renderSub(sub) {
  const box = element("details", { className: "subnetwork", attrs: { open: "", "data-path": key(sub.path) } });
  const summary = element("summary");
  summary.append(element("strong", { text: sub.behaviour }));
  summary.append(element("span", { className: "badge" + (sub.running ? " badge-ok" : ""), text: sub.running ? "running" : "idle" }));
  summary.append(element("span", { className: "hint", text: ` selected: ${sub.selected ?? "–"}` }));
  box.append(summary);
  const goals = element("ul", { className: "subnetwork-goals" });
  for (const goal of sub.goals || []) {
    goals.append(element("li", { text: `${goal.id} (${goal.condition}): ${goal.holds ? "holds" : "open"}` }));
  }
  box.append(goals);
  const table = element("table", { className: "node-table" });
  const head = element("tr");
  for (const name of ["behaviour", "energy", "state"]) head.append(element("th", { text: name, attrs: { scope: "col" } }));
  const thead = element("thead");
  thead.append(head);
  table.append(thead);
  const rows = element("tbody");
  for (const node of sub.nodes || []) {
    const row = element("tr", { attrs: { "data-name": node.id } });
    if (node.selected) row.className = "selected";
    row.append(element("td", { text: node.id }));
    row.append(element("td", { className: "num", text: formatEnergy(node.energy) }));
    const marks = [node.selected ? "selected" : "", node.executable ? "executable" : "", node.in_network ? "" : "not in network", node.subnetwork ? "high-level" : ""];
    row.append(element("td", { text: marks.filter(Boolean).join(", ") }));
    rows.append(row);
  }
  table.append(rows);
  box.append(table);
  for (const child of collectNodes(sub)) box.append(renderSub(child));
  return box;
}

function render() {
  clear(body);
  panel.hidden = trees.length === 0;
  for (const sub of trees) body.append(renderSub(sub));
  document.body.dataset.subnetworks = String(byPath(trees).size);
}

async function refresh() {
  try {
    trees = collect(await api("/api/network"));
  } catch (err) {
    return; // the page shows the connection state; the next event retries
  }
  render();
}

/** A tick: the running sub-networks' selections and energies, in place. */
const showTick = throttle((data) => {
  const known = byPath(trees);
  const running = new Set((data.subnetworks || []).map((level) => key(level.path)));
  for (const sub of known.values()) sub.running = running.has(key(sub.path));
  for (const level of data.subnetworks || []) {
    const sub = known.get(key(level.path));
    if (!sub) continue;
    sub.selected = level.selected;
    for (const node of sub.nodes || []) {
      if (level.energies && node.id in level.energies) node.energy = level.energies[node.id];
      node.selected = node.id === level.selected;
      node.executable = Array.isArray(level.executable) && level.executable.includes(node.id);
    }
  }
  executedLabel.textContent = data.executed ?? "–";
  render();
}, 250);

on("snapshot", (data) => {
  trees = collect(data.network);
  render();
});
on("network", (data) => {
  trees = collect(data);
  render();
});
on("tick", (data) => {
  if (data.subnetworks || trees.length) showTick(data);
  if (data.succeeded && data.succeeded.length) refresh();
});
refresh();
