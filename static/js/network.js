// Behaviour net page: the network of the current tick drawn from its links with
// cytoscape.js (figure 4-3 style).
//
// Layout: layered and rooted at the goals (dagre, left to right): goal → the behaviours
// that achieve it → the behaviours that add what those need → …, each precondition
// next to the behaviour that needs it. The nodes (goals, behaviours and every
// precondition of a behaviour) and the ranking relations come from the behaviours'
// lists, not from the links active at a tick, so they change only with the structure;
// the active links are drawn on top and follow the world state (the network is fetched
// again when the true propositions change). The layout is deterministic (nodes and
// relations sorted by id) and is run only when the set of nodes changes; positions are
// kept in localStorage by that set, so a reload or a tick never moves a node.
//
// While live, ticks (up to 1 000 a second) only keep the latest one: at most every
// LIVE_MS the links (when stale), energies and marks are applied together in one
// animation frame and one cytoscape batch, so the graph is redrawn once per LIVE_MS, and
// a node's data or classes are set only where they differ (each set restyles and redraws
// it). Every redraw of the canvas costs a few milliseconds of the main thread, on every
// page view at any tick rate (issue 9, item 7: ≤ 10 % of the main thread while live).
//
// Labels keep at least MIN_LABEL_PX on screen at any zoom (their model size grows as
// the view zooms out). Search, filter by goal and focus on a behaviour's neighbours fade
// or hide the rest. The table of nodes under the graph is its keyboard-reachable and
// text form. Text from tags is drawn by cytoscape on the canvas or set as textContent.

import { PAINT_MS, api, clear, element, formatEnergy, on, paced, start, throttle } from "./live.js";
import { follow, viewing } from "./timeline.js";

/* global cytoscape */

const LINK_SOURCE_KIND = { environment: "proposition", goal: "goal", protected_goal: "goal" };
const INHIBITORY = new Set(["conflictor", "protected_goal"]);
const RANKING = new Set(["goal", "protected_goal", "predecessor", "environment"]);
const LINK_STYLE = {
  predecessor: { color: "#2459c4", line: "solid" },
  successor: { color: "#1d7a44", line: "dashed" },
  conflictor: { color: "#b03125", line: "solid" },
  environment: { color: "#6b7684", line: "dotted" },
  goal: { color: "#b35a00", line: "solid" },
  protected_goal: { color: "#7a3b98", line: "dashed" },
};
const MIN_LABEL_PX = 12;
const MIN_ZOOM = 0.5; // labels are scaled up as the view zooms out, down to this zoom (below, the enlarged label textures crash headless Chromium)
const LIVE_MS = 2 * PAINT_MS; // while live, the graph is redrawn at most once per this
const TAGS_MS = 3000;
const STATE_MS = 1000;
const STORE_KEY = "dbn.network.positions";
const STORE_KEEP = 8;

const nodeCount = document.getElementById("node-count");
const linkCount = document.getElementById("link-count");
const selectedLabel = document.getElementById("network-selected");
const emptyMessage = document.getElementById("network-empty");
const searchInput = document.getElementById("node-search");
const searchResult = document.getElementById("search-result");
const goalFilter = document.getElementById("goal-filter");
const focusButton = document.getElementById("btn-focus");
const showAllButton = document.getElementById("btn-show-all");
const fitButton = document.getElementById("btn-fit");
const nodeTable = document.getElementById("node-table-body");
const tagList = document.getElementById("tag-list");
const propositionList = document.getElementById("proposition-list");
const details = {
  hint: document.getElementById("details-hint"),
  body: document.getElementById("details-body"),
  name: document.getElementById("details-name"),
  energy: document.getElementById("details-energy"),
  selected: document.getElementById("details-selected"),
  executable: document.getElementById("details-executable"),
  pre: document.getElementById("details-pre"),
  add: document.getElementById("details-add"),
  del: document.getElementById("details-del"),
  action: document.getElementById("details-action"),
  source: document.getElementById("details-source"),
  matches: document.getElementById("details-matches"),
  whyHint: document.getElementById("details-why-hint"),
  contributions: document.getElementById("details-contributions"),
};

const nodeId = (kind, name) => `${kind}:${name}`;
const edgeId = (link) => `${link.type}|${link.source}|${link.target}|${link.proposition ?? ""}`;

let selected = null; // name of the selected behaviour of the latest tick
let inspected = null; // name of the behaviour shown in the details panel
let focused = null; // name of the behaviour whose neighbourhood is shown, or null
let links = []; // the links of the latest network
let structure = ""; // key of the drawn structure (nodes and links)
let contributions = null; // contributions of the latest tick
let contributionsFor = null; // whose contributions they are
let behaviours = new Map(); // name → behaviour from /api/behaviours
let truths = new Set(); // true propositions (lower case) of the latest tick
let matches = new Map(); // node id → its ontology matches ("Have Cup ≡ Have Mug"), GET /api/network
let pendingEnergies = null;
let networkVersion = 0; // counts the networks pushed by the service (structure, snapshot)
let pastExecutable = null; // while a past tick is shown: its executable behaviours (timeline.js)
const rows = new Map(); // node id → {tr, energy, state} of the node table

const style = [
  {
    selector: "node",
    style: {
      label: "data(label)",
      "font-size": MIN_LABEL_PX,
      "text-wrap": "wrap",
      "text-max-width": 140,
      "text-valign": "bottom",
      "text-margin-y": 4,
      color: "#1d2430",
      "text-background-color": "#ffffff",
      "text-background-opacity": 0.85,
      "text-background-padding": 1,
    },
  },
  {
    selector: 'node[kind = "behaviour"]',
    style: {
      shape: "round-rectangle",
      width: 46,
      height: 30,
      "background-color": "mapData(share, 0, 1, #c9d8f6, #1f4fb0)",
      "border-width": 1,
      "border-color": "#1f3f80",
    },
  },
  {
    selector: 'node[kind = "behaviour"].executable',
    style: { "border-width": 4, "border-color": "#1d7a44", "border-style": "double" },
  },
  {
    selector: 'node[kind = "goal"]',
    style: { shape: "diamond", width: 40, height: 40, "background-color": "#e67e22", "border-width": 1, "border-color": "#8a4a10" },
  },
  {
    selector: 'node[kind = "proposition"]',
    style: { shape: "ellipse", width: 16, height: 16, "background-color": "#7f8c8d", color: "#3d4654" },
  },
  // A person's control (control_panel.js): forced purple and dashed, forbidden grey and dotted.
  { selector: 'node[kind = "behaviour"].forced', style: { "border-width": 5, "border-color": "#6a2dc2", "border-style": "dashed", "background-color": "#d9c8f5" } },
  { selector: 'node[kind = "behaviour"].forbidden', style: { "border-width": 5, "border-color": "#4a4f57", "border-style": "dotted", "background-color": "#d5d8dc" } },
  { selector: "node.selected", style: { "border-width": 6, "border-color": "#d4a800", "border-style": "solid", "font-weight": "bold" } },
  { selector: "node.inspected", style: { "overlay-color": "#2f6fde", "overlay-opacity": 0.18, "overlay-padding": 6 } },
  { selector: "node.match", style: { "underlay-color": "#d4a800", "underlay-opacity": 0.6, "underlay-padding": 8 } },
  { selector: ".faded", style: { opacity: 0.15 } },
  { selector: ".filtered", style: { display: "none" } },
  {
    selector: "edge",
    style: { width: 2, "curve-style": "bezier", "target-arrow-shape": "triangle", "arrow-scale": 0.9, opacity: 0.85 },
  },
  ...Object.entries(LINK_STYLE).map(([type, s]) => ({
    selector: `edge[type = "${type}"]`,
    style: {
      "line-color": s.color,
      "target-arrow-color": s.color,
      "line-style": s.line,
      "target-arrow-shape": INHIBITORY.has(type) ? "tee" : "triangle",
      width: type === "goal" || type === "protected_goal" ? 3 : 2,
    },
  })),
];

const cy = cytoscape({
  container: document.getElementById("graph"),
  style,
  elements: [],
  minZoom: MIN_ZOOM,
  maxZoom: 2.5,
  boxSelectionEnabled: false,
});
window.dbnGraph = cy; // for the browser tests and for people poking at the page
window.dbnNetwork = { truths: () => [...truths].sort() };

/** Font size in model units that is MIN_LABEL_PX on screen at the current zoom. */
function scaleLabels() {
  const zoom = Math.max(cy.zoom(), MIN_ZOOM); // huge label textures crash the renderer
  const size = Math.max(MIN_LABEL_PX, MIN_LABEL_PX / zoom);
  // A new stylesheet each time, not one more "node" rule appended to the old one: an
  // appended rule per zoom step grew the sheet without bound until the tab crashed.
  cy.style([...style, { selector: "node", style: { "font-size": size, "text-max-width": Math.max(140, 140 / zoom) } }]);
  document.body.dataset.labelPx = String(Math.round(size * zoom * 10) / 10);
}
let scaleScheduled = false;
cy.on("zoom", () => {
  if (scaleScheduled) return;
  scaleScheduled = true;
  window.requestAnimationFrame(() => {
    scaleScheduled = false;
    scaleLabels();
  });
});

// Forced and forbidden behaviours with their ticks left ("dbn:control" from control_panel.js).
let controlled = new Map(); // name → {what: "forced" | "forbidden", ticks}

function label(name, kind, energy) {
  const badge = kind === "behaviour" ? controlled.get(name) : undefined;
  if (badge) return `${name}\n${formatEnergy(energy)}\n[${badge.what}, ${badge.ticks} left]`;
  if (kind === "behaviour" || (kind === "goal" && typeof energy === "number")) return `${name}\n${formatEnergy(energy)}`;
  return name;
}

function markControl() {
  cy.batch(() => {
    cy.nodes('[kind = "behaviour"]').forEach((n) => {
      const badge = controlled.get(n.data("name"));
      setClass(n, "forced", badge?.what === "forced");
      setClass(n, "forbidden", badge?.what === "forbidden");
      const text = label(n.data("name"), "behaviour", n.data("energy"));
      if (n.data("label") !== text) n.data("label", text);
    });
  });
  for (const [id, row] of rows) {
    const text = stateText(cy.getElementById(id));
    if (row.state.textContent !== text) row.state.textContent = text;
  }
}

window.addEventListener("dbn:control", (event) => {
  const next = new Map();
  for (const f of event.detail.forbidden || []) next.set(f.behaviour, { what: "forbidden", ticks: f.ticks });
  for (const f of event.detail.forced || []) next.set(f.behaviour, { what: "forced", ticks: f.ticks });
  controlled = next;
  markControl();
});

/** The alternatives of a precondition entry: a proposition, or {"any": [...]} (OR entry). */
function alternativesOf(entry) {
  return entry && Array.isArray(entry.any) ? entry.any.map(String) : [String(entry)];
}

/** Every proposition a behaviour's preconditions name, OR entries flattened. */
function preconditionNames(b) {
  return (b?.preconditions || []).flatMap(alternativesOf);
}

function isExecutable(name) {
  if (pastExecutable) return pastExecutable.has(name);
  const b = behaviours.get(name);
  if (!b) return false;
  return (b.preconditions || []).every((p) => alternativesOf(p).some((x) => truths.has(x.toLowerCase())));
}

// --- layout ---------------------------------------------------------------------------

function readStore() {
  try {
    const stored = JSON.parse(window.localStorage.getItem(STORE_KEY) || "[]");
    return Array.isArray(stored) ? stored : [];
  } catch {
    return [];
  }
}

function storedPositions(key) {
  const entry = readStore().find((e) => e && e.key === key);
  return entry ? entry.positions : null;
}

function storePositions(key, positions) {
  const kept = readStore().filter((e) => e && e.key !== key).slice(-(STORE_KEEP - 1));
  kept.push({ key, positions });
  try {
    window.localStorage.setItem(STORE_KEY, JSON.stringify(kept));
  } catch {
    // storage full or disabled: the layout is deterministic, it is simply run again
  }
}

/** Positions of a layered, goal-rooted layout of `nodes` and the ranking links, computed
 * in a headless cytoscape so the drawn graph never moves while it runs. */
function computeLayout(nodes, rankingLinks) {
  const sortedNodes = [...nodes].sort((a, b) => a.id.localeCompare(b.id));
  const sortedLinks = [...rankingLinks].sort((a, b) => a.id.localeCompare(b.id));
  const headless = cytoscape({
    headless: true,
    styleEnabled: true,
    elements: [
      ...sortedNodes.map((n) => ({ group: "nodes", data: { id: n.id, w: n.kind === "proposition" ? 110 : 150 } })),
      ...sortedLinks.map((l) => ({ group: "edges", data: l })),
    ],
    style: [{ selector: "node", style: { width: "data(w)", height: 50 } }],
  });
  headless.layout({ name: "dagre", rankDir: "LR", nodeSep: 18, rankSep: 90, edgeSep: 8, animate: false, fit: false }).run();
  const positions = {};
  headless.nodes().forEach((n) => {
    const p = n.position();
    positions[n.id()] = { x: Math.round(p.x), y: Math.round(p.y) };
  });
  headless.destroy();
  return positions;
}

/** Edges that rank the nodes: goal → achiever (its goal links), A → B when B adds a
 * precondition of A (a predecessor link whenever that precondition is false), and
 * behaviour → each of its preconditions, so propositions sit beside their users. */
function rankingLinks(all, nodes) {
  const out = [];
  const seen = new Set();
  const add = (source, target) => {
    const id = `${source}>${target}`;
    if (source === target || seen.has(id) || !nodes.has(source) || !nodes.has(target)) return;
    seen.add(id);
    out.push({ id, source, target });
  }
  for (const link of all) {
    if (!RANKING.has(link.type) || link.type === "environment") continue;
    add(nodeId(LINK_SOURCE_KIND[link.type] || "behaviour", link.source), nodeId("behaviour", link.target));
  }
  const inNetwork = [...nodes.values()].filter((n) => n.kind === "behaviour").map((n) => n.name).sort();
  for (const a of inNetwork) {
    const pre = new Set(preconditionNames(behaviours.get(a)));
    for (const x of pre) add(nodeId("behaviour", a), nodeId("proposition", x));
    for (const b of inNetwork) {
      if ((behaviours.get(b)?.add || []).some((x) => pre.has(String(x)))) add(nodeId("behaviour", a), nodeId("behaviour", b));
    }
  }
  return out;
}

// --- drawing --------------------------------------------------------------------------

/** Replace the drawn network by `network` ({nodes, links}); lay it out again only when
 * its structure (the set of nodes and links) changed. */
function showNetwork(network, { details = true } = {}) {
  if (!network) return;
  const wanted = new Map();
  for (const node of network.nodes || []) {
    const kind = node.kind || "behaviour";
    wanted.set(nodeId(kind, node.id), { id: nodeId(kind, node.id), name: String(node.id), kind, energy: node.energy });
  }
  links = Array.isArray(network.links) ? network.links : [];
  matches = new Map((network.nodes || []).filter((n) => Array.isArray(n.matches)).map((n) => [nodeId(n.kind || "behaviour", n.id), n.matches]));
  const want = (kind, name) => {
    const id = nodeId(kind, name);
    if (!wanted.has(id)) wanted.set(id, { id, name: String(name), kind, energy: undefined });
  };
  for (const node of [...wanted.values()]) {
    if (node.kind !== "behaviour") continue;
    for (const x of preconditionNames(behaviours.get(node.name))) want("proposition", x);
  }
  for (const link of links) {
    want(LINK_SOURCE_KIND[link.type] || "behaviour", link.source);
    want("behaviour", link.target);
  }
  const edges = new Map(links.map((l) => [edgeId(l), l]));
  const key = [...wanted.keys()].sort().join("\n");
  const changed = key !== structure;
  structure = key;
  let positions = null;
  if (changed) {
    positions = storedPositions(key);
    if (!positions) {
      positions = computeLayout(wanted.values(), rankingLinks(links, wanted));
      storePositions(key, positions);
    }
  }
  cy.batch(() => {
    cy.nodes().forEach((n) => { if (!wanted.has(n.id())) n.remove(); });
    for (const node of wanted.values()) {
      const existing = cy.getElementById(node.id);
      const energy = node.energy ?? (existing.nonempty() ? existing.data("energy") : undefined);
      const data = { id: node.id, name: node.name, kind: node.kind, energy, label: label(node.name, node.kind, energy) };
      // Setting data restyles and redraws the node even when nothing changed: set only
      // the fields that differ (a refresh of the links mostly changes none).
      if (existing.nonempty()) setChanged(existing, data);
      else cy.add({ group: "nodes", data: { ...data, share: 0 }, position: (positions && positions[node.id]) || { x: 0, y: 0 } });
    }
    if (positions) cy.nodes().forEach((n) => { if (positions[n.id()]) n.position(positions[n.id()]); });
    cy.edges().forEach((e) => { if (!edges.has(e.id())) e.remove(); });
    for (const [id, link] of edges) {
      if (cy.getElementById(id).nonempty()) continue;
      const sourceKind = LINK_SOURCE_KIND[link.type] || "behaviour";
      cy.add({
        group: "edges",
        data: {
          id,
          type: link.type,
          source: nodeId(sourceKind, link.source),
          target: nodeId("behaviour", link.target),
          proposition: link.proposition ?? "",
          goals: Array.isArray(link.goals) ? link.goals : [],
        },
      });
    }
    updateShares();
  });
  if (changed) {
    cy.fit(undefined, 30);
    scaleLabels();
    fillGoalFilter();
    buildTable();
  }
  markExecutable();
  markControl();
  applyView();
  if (network.selected !== undefined) setSelected(network.selected);
  nodeCount.textContent = String(cy.nodes().length);
  linkCount.textContent = String(cy.edges().length);
  document.body.dataset.nodes = String(cy.nodes().length);
  document.body.dataset.layouts = String(Number(document.body.dataset.layouts || 0) + (changed ? 1 : 0));
  showEmpty();
  if (details && inspected) showDetails(inspected);
}

/** Set on `element` only those fields of `data` whose value differs from its own. */
function setChanged(element, data) {
  const changed = {};
  let any = false;
  for (const [k, v] of Object.entries(data)) {
    if (k === "id" || element.data(k) === v) continue;
    changed[k] = v;
    any = true;
  }
  if (any) element.data(changed);
}

/** Give `element` the class `name` exactly when `wanted`; a no-op when it already agrees
 * (a class change restyles the element). */
function setClass(element, name, wanted) {
  if (element.hasClass(name) !== wanted) element.toggleClass(name, wanted);
}

function updateShares() {
  const nodes = cy.nodes('[kind = "behaviour"]');
  let max = 0;
  nodes.forEach((n) => { max = Math.max(max, Math.abs(n.data("energy") || 0)); });
  // In steps of 5 %, so a tiny change of energy restyles nothing.
  nodes.forEach((n) => {
    const share = max > 0 ? Math.round((20 * Math.max(n.data("energy") || 0, 0)) / max) / 20 : 0;
    if (n.data("share") !== share) n.data("share", share);
  });
}

function markExecutable() {
  cy.batch(() => {
    cy.nodes('[kind = "behaviour"]').forEach((n) => {
      const yes = isExecutable(n.data("name"));
      if (yes !== n.hasClass("executable")) n.toggleClass("executable", yes);
    });
  });
  for (const [id, row] of rows) {
    const text = stateText(cy.getElementById(id));
    if (row.state.textContent !== text) row.state.textContent = text;
  }
}

function setSelected(name) {
  const now = name ?? null;
  if (now !== selected || cy.nodes(".selected").length !== (now === null ? 0 : 1)) {
    cy.nodes(".selected").removeClass("selected");
    if (now !== null) cy.getElementById(nodeId("behaviour", now)).addClass("selected");
  }
  selected = now;
  if (selectedLabel.textContent !== (selected ?? "none")) selectedLabel.textContent = selected ?? "none";
}

function showEnergies(energies) {
  if (!energies) return;
  cy.batch(() => {
    for (const [name, energy] of Object.entries(energies)) {
      const node = cy.getElementById(nodeId("behaviour", name));
      if (node.empty()) continue;
      const text = label(name, "behaviour", energy);
      if (node.data("label") === text) continue;
      node.data({ energy, label: text });
      const row = rows.get(node.id());
      if (row) row.energy.textContent = formatEnergy(energy);
    }
    updateShares();
  });
}

async function showEmpty() {
  const goals = cy.nodes('[kind = "goal"]').length;
  if (goals > 0) {
    emptyMessage.hidden = true;
    return;
  }
  let text = "No goal is in the network now, so there is nothing to spread energy from.";
  try {
    const all = await api("/api/goals");
    const done = all.filter((g) => g.status === "completed").length;
    const waiting = all.filter((g) => g.status === "new").length;
    if (all.length > 0 && done === all.length) text = `Every goal is done (${done} completed): the network is empty. Restart a goal on the Goals page to see it again.`;
    else if (waiting > 0) text = `No active goal: ${waiting} waiting for approval on the Goals page.`;
  } catch {
    // keep the general message
  }
  if (cy.nodes('[kind = "goal"]').length === 0) {
    emptyMessage.textContent = text;
    emptyMessage.hidden = false;
  }
}

// --- search, filter, focus ------------------------------------------------------------

/** The nodes a goal's energy reaches: links annotated with the goal (figure 4-4), the
 * goal's own links, and the propositions feeding the behaviours found. */
function goalSubnetwork(goal) {
  const goalNode = cy.getElementById(nodeId("goal", goal));
  let keep = goalNode.union(goalNode.outgoers());
  cy.edges().forEach((e) => {
    if ((e.data("goals") || []).includes(goal)) keep = keep.union(e).union(e.source()).union(e.target());
  });
  const behavioursKept = keep.nodes('[kind = "behaviour"]');
  keep = keep.union(behavioursKept.incomers('edge[type = "environment"]')).union(behavioursKept.incomers('node[kind = "proposition"]'));
  return keep.union(keep.nodes().edgesWith(keep.nodes()));
}

function applyView() {
  const goal = goalFilter.value;
  const query = searchInput.value.trim().toLowerCase();
  // Each element's classes are worked out first and changed only where they differ, so
  // a refresh that changes nothing restyles nothing.
  const filtered = goal ? cy.elements().difference(goalSubnetwork(goal)) : cy.collection();
  let faded = cy.collection();
  if (focused) {
    const node = cy.getElementById(nodeId("behaviour", focused));
    if (node.nonempty()) faded = cy.elements().difference(node.closedNeighborhood());
  }
  let hits = cy.collection();
  if (query) {
    const out = new Set(filtered.map((e) => e.id()));
    hits = cy.nodes().filter((n) => !out.has(n.id()) && n.data("name").toLowerCase().includes(query));
    faded = faded.union(cy.elements().difference(hits).difference(hits.connectedEdges()));
    searchResult.textContent = hits.length === 1 ? "1 node matches" : `${hits.length} nodes match`;
  } else {
    searchResult.textContent = "";
  }
  const ids = (collection) => new Set(collection.map((e) => e.id()));
  const [inFiltered, inFaded, inHits] = [ids(filtered), ids(faded), ids(hits)];
  cy.batch(() => {
    cy.elements().forEach((e) => {
      const id = e.id();
      setClass(e, "filtered", inFiltered.has(id));
      setClass(e, "faded", inFaded.has(id));
      setClass(e, "match", inHits.has(id));
    });
  });
  focusButton.disabled = inspected === null;
  showAllButton.disabled = !focused && !goal && !query;
  focusButton.setAttribute("aria-pressed", String(focused !== null));
  for (const [id, row] of rows) {
    const node = cy.getElementById(id);
    row.tr.hidden = node.empty() || node.hasClass("filtered") || (query && !node.hasClass("match")) || (focused && node.hasClass("faded"));
  }
}

function fillGoalFilter() {
  const goals = cy.nodes('[kind = "goal"]').map((n) => n.data("name")).sort();
  const current = goalFilter.value;
  clear(goalFilter);
  goalFilter.append(element("option", { text: "every goal", attrs: { value: "" } }));
  for (const g of goals) goalFilter.append(element("option", { text: g, attrs: { value: g } }));
  goalFilter.value = goals.includes(current) ? current : "";
}

searchInput.addEventListener("input", applyView);
searchInput.addEventListener("keydown", (event) => {
  if (event.key !== "Enter") return;
  event.preventDefault();
  const hit = cy.nodes(".match").first();
  if (hit.nonempty()) {
    cy.animate({ center: { eles: hit }, duration: 0 });
    if (hit.data("kind") === "behaviour") showDetails(hit.data("name"));
  }
});
goalFilter.addEventListener("change", () => {
  applyView();
  const shown = cy.elements().not(".filtered");
  if (shown.nonempty()) cy.fit(shown, 30);
});
focusButton.addEventListener("click", () => {
  focused = focused === null ? inspected : null;
  applyView();
});
showAllButton.addEventListener("click", () => {
  focused = null;
  searchInput.value = "";
  goalFilter.value = "";
  applyView();
  cy.fit(undefined, 30);
});
fitButton.addEventListener("click", () => cy.fit(cy.elements().not(".filtered"), 30));

// --- the node table (keyboard and text form of the graph) -----------------------------

function stateText(node) {
  if (node.empty()) return "";
  const parts = [];
  if (node.hasClass("selected")) parts.push("selected");
  if (node.hasClass("executable")) parts.push("executable");
  const badge = controlled.get(node.data("name"));
  if (badge && node.data("kind") === "behaviour") parts.push(`${badge.what} (${badge.ticks} ticks left)`);
  return parts.join(", ");
}

function buildTable() {
  clear(nodeTable);
  rows.clear();
  const order = { goal: 0, behaviour: 1, proposition: 2 };
  const nodes = cy.nodes().sort((a, b) => order[a.data("kind")] - order[b.data("kind")] || a.data("name").localeCompare(b.data("name")));
  nodes.forEach((node) => {
    const tr = element("tr");
    const th = element("th", { attrs: { scope: "row" } });
    const button = element("button", { text: node.data("name"), className: "link-button", attrs: { type: "button" } });
    button.addEventListener("click", () => {
      cy.animate({ center: { eles: node }, duration: 0 });
      if (node.data("kind") === "behaviour") showDetails(node.data("name"));
    });
    th.append(button);
    const energy = element("td", { text: node.data("kind") === "proposition" ? "" : formatEnergy(node.data("energy")), className: "num" });
    const state = element("td", { text: stateText(node) });
    tr.append(th, element("td", { text: node.data("kind") }), energy, state,
      element("td", { text: `${node.incomers("edge").length} in, ${node.outgoers("edge").length} out`, className: "num" }));
    nodeTable.append(tr);
    rows.set(node.id(), { tr, energy, state });
  });
}

// --- details --------------------------------------------------------------------------

function fillList(ul, items, marks) {
  clear(ul);
  const list = Array.isArray(items) ? items : [];
  if (list.length === 0) ul.append(element("li", { text: "(none)", className: "hint" }));
  for (const item of list) {
    const options = item && Array.isArray(item.any) ? alternativesOf(item) : null;
    const text = options ? `any of: ${options.join(" | ")}` : typeof item === "string" ? item : JSON.stringify(item);
    const held = (options || [text]).some((x) => truths.has(x.toLowerCase()));
    const suffix = marks ? (held ? " (true)" : " (false)") : "";
    ul.append(element("li", { text: text + suffix }));
  }
}

function contributionsOf(name) {
  if (!contributions) return null;
  if (Array.isArray(contributions)) return contributionsFor === name ? contributions : null;
  return null;
}

function row(cells, negative) {
  const tr = element("tr");
  cells.forEach((text, i) => {
    const td = element("td", { text, className: i === 3 ? "num" : "" });
    if (negative && i === 3) td.classList.add("negative");
    tr.append(td);
  });
  return tr;
}

function showDetails(name) {
  if (inspected !== name) {
    cy.nodes(".inspected").removeClass("inspected");
    cy.getElementById(nodeId("behaviour", name)).addClass("inspected");
    inspected = name;
    applyView();
  }
  const node = cy.getElementById(nodeId("behaviour", name));
  details.hint.hidden = true;
  details.body.hidden = false;
  details.body.dataset.behaviour = name;
  details.name.textContent = name;
  details.energy.textContent = node.nonempty() ? formatEnergy(node.data("energy")) : "not in the network";
  details.selected.hidden = name !== selected;
  details.executable.hidden = !isExecutable(name);
  const b = behaviours.get(name);
  fillList(details.pre, b ? b.preconditions : [], true);
  fillList(details.add, b ? b.add : []);
  fillList(details.del, b ? b.delete : []);
  details.action.textContent = b && b.action ? JSON.stringify(b.action) : "–";
  details.source.textContent = b && b.source ? b.source : "–";
  fillList(details.matches, matches.get(nodeId("behaviour", name)) || []);

  clear(details.contributions);
  const measured = contributionsOf(name);
  if (measured) {
    details.whyHint.textContent = "Energy each link brought at the last decision (largest first).";
    for (const c of measured) {
      const amount = Number(c.amount);
      details.contributions.append(row([c.type, c.source, c.proposition ?? "", formatEnergy(amount)], amount < 0));
    }
  } else {
    details.whyHint.textContent =
      "Active links into this behaviour: each brings energy (inhibitory ones, marked −, take it away). " +
      "The amounts are measured for the selected behaviour.";
    const incoming = links.filter((l) => l.target === name);
    if (incoming.length === 0) details.contributions.append(row(["(no incoming link)", "", "", ""], false));
    for (const l of incoming) {
      details.contributions.append(row([l.type, l.source, l.proposition ?? "", INHIBITORY.has(l.type) ? "−" : "+"], INHIBITORY.has(l.type)));
    }
  }
  if (!b) refreshBehaviours().then(() => behaviours.has(name) && inspected === name && showDetails(name));
}

// --- tags and propositions ------------------------------------------------------------

/** The propositions the last decision saw (they make a behaviour executable). */
function keepTruths(state) {
  if (Array.isArray(state)) truths = new Set(state.map((n) => String(n).toLowerCase()));
}

/** The panel of true propositions: GET /api/state, the world now (after the last action). */
function showPropositions(state) {
  if (!Array.isArray(state)) return;
  const names = state.map(String);
  const sorted = [...names].sort((a, b) => a.localeCompare(b));
  const shown = [...propositionList.children].map((li) => li.textContent);
  if (shown.length === sorted.length && shown.every((t, i) => t === sorted[i])) return;
  clear(propositionList);
  if (sorted.length === 0) propositionList.append(element("li", { text: "none", className: "hint" }));
  for (const n of sorted) propositionList.append(element("li", { text: n }));
}

function showTags(tags) {
  if (!Array.isArray(tags)) return;
  if (tagList.dataset.count === String(tags.length)) return;
  tagList.dataset.count = String(tags.length);
  clear(tagList);
  if (tags.length === 0) tagList.append(element("li", { text: "no tag read yet", className: "hint" }));
  for (const tag of tags) {
    const li = element("li", { className: tag.accepted ? "tag-accepted" : "tag-rejected" });
    const head = element("p", { className: "tag-head" });
    head.append(element("strong", { text: tag.object }), document.createTextNode(` · tick ${tag.tick} · `),
      element("span", { text: tag.accepted ? "read" : "rejected", className: tag.accepted ? "ok" : "bad" }));
    li.append(head);
    if (!tag.accepted && tag.reason) li.append(element("p", { text: `Reason: ${tag.reason}`, className: "tag-reason" }));
    if (tag.metadata) {
      const parts = Object.entries(tag.metadata).map(([k, v]) => `${k}: ${v}`);
      li.append(element("p", { text: `Metadata: ${parts.join(" · ")}`, className: "tag-meta" }));
    }
    const raw = element("details");
    raw.append(element("summary", { text: "raw JSON" }));
    let text = tag.raw;
    if (typeof text !== "string") text = JSON.stringify(text, null, 1);
    else {
      try {
        text = JSON.stringify(JSON.parse(text), null, 1);
      } catch {
        // not JSON: shown as it came
      }
    }
    raw.append(element("pre", { text, className: "tag-raw" }));
    li.append(raw);
    tagList.append(li);
  }
}

async function refreshTags() {
  try {
    showTags(await api("/api/tags"));
  } catch (err) {
    console.error("dbn: tags", err);
  }
}
const refreshTagsSoon = throttle(refreshTags, TAGS_MS);

// The list of true propositions changes as the robot moves: on the paint clock.
const showPropositionsSoon = paced((state) => viewing() === null && showPropositions(state), PAINT_MS);

async function refreshState() {
  if (viewing() !== null) return;
  try {
    const state = await api("/api/state");
    if (viewing() === null) showPropositionsSoon(state);
  } catch (err) {
    console.error("dbn: state", err);
  }
}
const refreshStateSoon = throttle(refreshState, STATE_MS);
// While the run goes, the panel shows the propositions of the newest tick (what its
// decision saw: the world after the tick before it) instead of asking for them each
// second (a request a second was ~1 % of the main thread at 100 ticks/s, issue 9, item 7);
// paused or stepped, it asks for the world after the last action, as before.
let running = false;
function keepRunning(runner) {
  if (runner && typeof runner.running === "boolean") running = runner.running;
}

let behavioursRequest = null; // the latest GET /api/behaviours

/** The behaviours' lists again. Answers may come back in another order than asked: only
 * the latest request's answer is kept, and every caller resumes once it is. */
async function refreshBehaviours() {
  behavioursRequest = api("/api/behaviours");
  for (;;) {
    const request = behavioursRequest;
    try {
      const list = await request;
      if (request !== behavioursRequest) continue; // asked again meanwhile: wait for that
      keepBehaviours(list);
      markExecutable();
    } catch (err) {
      if (request !== behavioursRequest) continue;
      console.error("dbn: behaviours", err);
    }
    return;
  }
}

async function refreshNetwork() {
  if (viewing() !== null) return;
  try {
    const network = await api("/api/network");
    if (viewing() === null) showNetwork(network);
  } catch (err) {
    console.error("dbn: network", err);
  }
}

function keepBehaviours(list) {
  if (Array.isArray(list)) behaviours = new Map(list.map((b) => [b.name, b]));
}

cy.on("tap", 'node[kind = "behaviour"]', (event) => showDetails(event.target.data("name")));

on("snapshot", (data) => {
  keepRunning(data.runner);
  networkVersion += 1;
  pendingNetwork = null;
  keepBehaviours(data.behaviours);
  if (data.tick) keepTruths(data.tick.state);
  refreshState();
  if (viewing() !== null) return;
  showNetwork(data.network);
  if (data.tick && data.tick.selected !== undefined) setSelected(data.tick.selected);
  if (data.tick && Array.isArray(data.tick.contributions)) {
    contributions = data.tick.contributions;
    contributionsFor = data.tick.selected ?? null;
  }
  refreshTags();
});
// A new structure: the behaviours' lists first (they place the nodes), then the drawing.
// Two structures pushed close together may have their behaviours' lists answered in the
// other order: only the latest structure is drawn (an older one drawn last would leave
// behaviours on the graph that have left the network).
on("network", async (data) => {
  networkVersion += 1;
  const version = networkVersion;
  pendingNetwork = null; // fetched before this structure: older
  await refreshBehaviours();
  if (version !== networkVersion) return; // a newer structure (or snapshot) came meanwhile
  if (viewing() === null) showNetwork(data);
  refreshTags();
});
let truthKey = null;
let linksStale = false;
let pendingNetwork = null; // active links fetched since the last live frame

/** One live frame (on the page's paint clock, every LIVE_MS): the active links fetched
 * since the last one, the latest tick's energies, the selected and executable marks and
 * the details: one redraw of the graph per LIVE_MS whatever the tick rate, no layout, no
 * rebuilt element. */
function drawLive() {
  if (viewing() !== null) return; // a past tick was chosen meanwhile
  const network = pendingNetwork;
  const data = pendingEnergies;
  pendingNetwork = null;
  pendingEnergies = null;
  if (!network && !data) return;
  if (data) keepTruths(data.state);
  // Both in this frame, before cytoscape's next render: the graph is drawn once.
  if (network) showNetwork(network, { details: false });
  if (data) {
    showEnergies(data.energies);
    setSelected(data.selected);
    markExecutable();
    if (Array.isArray(data.contributions)) {
      contributions = data.contributions;
      contributionsFor = data.selected ?? null;
    }
    document.body.dataset.tick = String(data.tick);
  }
  if (inspected) showDetails(inspected);
}
const drawLiveSoon = paced(drawLive, LIVE_MS);

/** The active links again (GET /api/network), drawn in the next live frame; dropped when
 * a newer network (a structure change, a snapshot) was drawn meanwhile. */
async function fetchLinks() {
  if (viewing() !== null || document.hidden) return;
  const asked = networkVersion;
  try {
    const network = await api("/api/network");
    if (viewing() !== null || asked !== networkVersion) return;
    pendingNetwork = network;
    drawLiveSoon();
  } catch (err) {
    console.error("dbn: network", err);
  }
}
const fetchLinksSoon = throttle(fetchLinks, LIVE_MS);

on("tick", (data) => {
  if (viewing() !== null) return; // a past tick is shown (timeline.js)
  pendingEnergies = data;
  // The active links follow the world state; the network event only says when the
  // structure changed.
  const key = Array.isArray(data.state) ? data.state.join("\n") : null;
  if (key !== null && truthKey !== null && key !== truthKey) linksStale = true;
  truthKey = key;
  // A hidden tab draws nothing and fetches nothing; it catches up when shown again.
  if (document.hidden) return;
  drawLiveSoon();
  refreshTagsSoon();
  if (running && Array.isArray(data.state)) showPropositionsSoon(data.state);
  else refreshStateSoon();
  if (linksStale) {
    linksStale = false;
    fetchLinksSoon();
  }
});
document.addEventListener("visibilitychange", () => {
  if (document.hidden) return;
  drawLiveSoon();
  refreshState();
  if (linksStale) {
    linksStale = false;
    fetchLinks();
  }
});

/** Draw a past tick's record (GET /api/ticks/{tick}): its network, energies, selection
 * and executable behaviours; and, when `null`, the live network again. */
function showPast(record) {
  pastExecutable = new Set((record.behaviours || []).filter((b) => b.executable).map((b) => String(b.name)));
  contributions = null;
  if (Array.isArray(record.state)) {
    keepTruths(record.state);
    showPropositions(record.state);
  }
  showNetwork(record.network);
  showEnergies(Object.fromEntries((record.behaviours || []).map((b) => [b.name, b.energy])));
  setSelected(record.selected ?? null);
  markExecutable();
  if (inspected) showDetails(inspected);
  document.body.dataset.tick = String(record.tick);
}
follow({
  show: showPast,
  live: () => {
    pastExecutable = null;
    truthKey = null;
    refreshState();
    refreshNetwork();
  },
});

refreshState();
on("runner", (data) => {
  keepRunning(data);
  refreshState();
});
refreshBehaviours().then(refreshNetwork);
refreshTags();
start();
