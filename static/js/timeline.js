// Time travel (issue 9, item 2): one tick scrubber shared by every page.
//
// The scrubber (templates/timeline.html) spans the stored ticks of the run: the first
// one (GET /api/history?limit=1) to the latest (the live stream). Choosing a tick (the
// slider, step back and forth, play, a number, a click on a chart) fetches that tick's
// decision record, GET /api/ticks/{tick}, once, and hands it to every page module that
// follows the timeline (`follow`); "Live" returns to the stream and the pages fetch
// their live views again. While a past tick is shown, pages ignore live updates (they
// ask `viewing()`), and a banner says "Viewing tick N — Live".
//
// The chosen tick is kept across pages: in the URL (`?tick=N`, also on the navigation
// links) and in sessionStorage (per tab). Records are fetched one at a time; a request
// made while one is in flight replaces any waiting one, so dragging the slider costs at
// most one request at a time and ends on the last tick chosen. A few records are kept
// (step back and forth again costs nothing).

import { ApiError, PAINT_MS, api, atStartup, on, paced } from "./live.js";

const STORE_KEY = "dbn.timeline.tick";
const PLAY_MS = 300; // one tick per this many ms while playing
const CACHE_SIZE = 64;

const root = document.getElementById("timeline");
const slider = document.getElementById("tl-slider");
const position = document.getElementById("tl-position");
const backButton = document.getElementById("tl-back");
const forwardButton = document.getElementById("tl-forward");
const playButton = document.getElementById("tl-play");
const liveButton = document.getElementById("tl-live");
const jumpForm = document.getElementById("tl-jump");
const jumpInput = document.getElementById("tl-tick");
const message = document.getElementById("tl-message");
const banner = document.getElementById("past-banner");
const bannerTick = document.getElementById("past-tick");
const bannerLive = document.getElementById("past-live");

const followers = [];
const cache = new Map(); // tick → record, least recently used first
let first = null; // first stored tick of the run
let latest = null; // latest tick of the run (live)
let view = null; // the tick shown, or null: live
let shown = null; // the tick whose record the pages show
let wanted = null; // the tick to fetch next
let fetching = false;
let playing = false;
let playTimer = null;

/** The tick the pages show, or null while live. */
export function viewing() {
  return view;
}

/** Follow the timeline: `show(record)` draws a past tick's record (GET /api/ticks/{tick});
 * `live()` returns the page to the live stream. */
export function follow({ show, live }) {
  followers.push({ show, live });
  if (view !== null && shown === view && cache.has(view)) call(show, cache.get(view));
}

function call(fn, arg) {
  if (!fn) return;
  try {
    fn(arg);
  } catch (err) {
    console.error("dbn: timeline follower failed", err);
  }
}

function remember(tick, record) {
  cache.delete(tick);
  cache.set(tick, record);
  while (cache.size > CACHE_SIZE) cache.delete(cache.keys().next().value);
}

/** The record of `tick` (cached), for modules that compare ticks (the diff). */
export async function record(tick) {
  if (cache.has(tick)) {
    const r = cache.get(tick);
    remember(tick, r);
    return r;
  }
  const r = await api(`/api/ticks/${encodeURIComponent(tick)}`);
  remember(tick, r);
  return r;
}

function clamp(tick) {
  let t = Math.round(Number(tick));
  if (!Number.isFinite(t)) return null;
  if (latest !== null) t = Math.min(t, latest);
  if (first !== null) t = Math.max(t, first);
  return t;
}

function keep() {
  const url = new URL(window.location.href);
  if (view === null) {
    url.searchParams.delete("tick");
    window.sessionStorage.removeItem(STORE_KEY);
  } else {
    url.searchParams.set("tick", String(view));
    window.sessionStorage.setItem(STORE_KEY, String(view));
  }
  window.history.replaceState(null, "", url);
  for (const link of document.querySelectorAll(".site-nav a, #approval-link")) {
    const target = new URL(link.getAttribute("href"), window.location.origin);
    if (view === null) target.searchParams.delete("tick");
    else target.searchParams.set("tick", String(view));
    link.setAttribute("href", target.pathname + target.search);
  }
}

/** Set `el[key]` (a property) only when it differs: writing an equal value still
 * invalidates the element's style and paint, and the scrubber is refreshed while live. */
function put(el, key, value) {
  if (el[key] !== value) el[key] = value;
}

function putAttr(el, name, value) {
  if (el.getAttribute(name) !== value) el.setAttribute(name, value);
}

function showControls() {
  const past = view !== null;
  if (first !== null) putAttr(slider, "min", String(first));
  if (latest !== null) putAttr(slider, "max", String(latest));
  const value = past ? view : latest;
  if (value !== null) put(slider, "value", String(value));
  const text = past ? `tick ${view} of ${latest ?? "?"}` : `live, tick ${latest ?? "–"}`;
  putAttr(slider, "aria-valuetext", text);
  put(position, "textContent", past ? `tick ${view}` : "live");
  putAttr(liveButton, "aria-pressed", String(!past));
  put(liveButton, "disabled", !past);
  put(backButton, "disabled", latest === null || (first !== null && (past ? view : latest) <= first));
  put(forwardButton, "disabled", !past);
  put(playButton, "textContent", playing ? "Pause replay" : "Play");
  putAttr(playButton, "aria-pressed", String(playing));
  put(banner, "hidden", !past);
  put(bannerTick, "textContent", past ? String(view) : "");
  const viewTick = past ? String(view) : "";
  if (document.body.dataset.viewTick !== viewTick) document.body.dataset.viewTick = viewTick;
  const mode = past ? "past" : "live";
  if (root.dataset.mode !== mode) root.dataset.mode = mode;
}

function say(text) {
  message.textContent = text || "";
}

/** Fetch the wanted tick's record (one request at a time) and show it. */
async function pump() {
  if (fetching) return;
  fetching = true;
  while (wanted !== null) {
    const tick = wanted;
    wanted = null;
    try {
      const r = await record(tick);
      if (view !== tick) continue; // live again, or another tick chosen meanwhile
      shown = tick;
      for (const f of followers) call(f.show, r);
      document.body.dataset.shownTick = String(tick);
      say("");
    } catch (err) {
      if (view !== tick) continue;
      say(err instanceof ApiError && err.status === 404 ? `Tick ${tick} is not stored.` : `Tick ${tick}: ${err.message}`);
      stopPlaying();
    }
  }
  fetching = false;
  if (playing) schedulePlay();
}

/** Show past tick `tick` (clamped to the stored ticks); the latest tick or beyond is live
 * only when `toLive` says so (play reaching the end). */
export function go(tick, { toLive = false } = {}) {
  const t = clamp(tick);
  if (t === null) return;
  if (toLive && latest !== null && t >= latest) {
    goLive();
    return;
  }
  if (t === view) return;
  view = t;
  wanted = t;
  keep();
  showControls();
  pump();
}

/** Back to the live stream. */
export function goLive() {
  stopPlaying();
  const was = view;
  view = null;
  shown = null;
  wanted = null;
  keep();
  showControls();
  say("");
  document.body.dataset.shownTick = "";
  if (was !== null) for (const f of followers) call(f.live);
}

function step(delta) {
  const from = view ?? latest;
  if (from === null) return;
  go(from + delta, { toLive: delta > 0 && view !== null && from + delta > (latest ?? Infinity) });
}

function schedulePlay() {
  if (playTimer !== null) return;
  playTimer = window.setTimeout(() => {
    playTimer = null;
    if (!playing) return;
    if (view === null || (latest !== null && view >= latest)) {
      goLive();
      return;
    }
    go(view + 1, { toLive: true });
  }, PLAY_MS);
}

function stopPlaying() {
  playing = false;
  if (playTimer !== null) window.clearTimeout(playTimer);
  playTimer = null;
  showControls();
}

function startPlaying() {
  if (view === null) {
    say("Choose a past tick first (step back or the slider), then play from there.");
    return;
  }
  playing = true;
  showControls();
  if (!fetching) schedulePlay();
}

/** The range of stored ticks: the first from the history, the latest from the runner. */
async function loadRange() {
  try {
    const [rows, runner] = await Promise.all([api("/api/history?limit=1"), api("/api/runner")]);
    first = rows.length ? Number(rows[0].tick) : null;
    if (typeof runner.tick === "number") latest = Math.max(latest ?? runner.tick, runner.tick);
  } catch (err) {
    console.error("dbn: timeline range", err);
  }
  if (first === null && latest !== null) first = latest;
  if (view !== null && latest !== null && view > latest) {
    goLive();
    return;
  }
  showControls();
}

// The live end of the slider follows the stream on the page's paint clock.
const followStream = paced(() => showControls(), PAINT_MS);

on("tick", (data) => {
  const tick = Number(data.tick);
  if (!Number.isFinite(tick)) return;
  latest = tick;
  if (first === null) first = tick;
  followStream();
});
on("snapshot", (data) => {
  const tick = Number(data.runner && data.runner.tick);
  // A reset (another run) or a restore starts the range again.
  if (Number.isFinite(tick) && latest !== null && tick < latest) {
    cache.clear();
    first = null;
    latest = tick;
    loadRange();
    return;
  }
  if (Number.isFinite(tick)) latest = Math.max(latest ?? tick, tick);
  followStream();
});

slider.addEventListener("input", () => {
  const t = Number(slider.value); // before stopPlaying redraws the slider at the old tick
  stopPlaying();
  if (latest !== null && t >= latest && view === null) return;
  go(t);
});
backButton.addEventListener("click", () => {
  stopPlaying();
  step(-1);
});
forwardButton.addEventListener("click", () => {
  stopPlaying();
  step(1);
});
playButton.addEventListener("click", () => (playing ? stopPlaying() : startPlaying()));
liveButton.addEventListener("click", goLive);
bannerLive.addEventListener("click", goLive);
jumpForm.addEventListener("submit", (event) => {
  event.preventDefault();
  const value = Number.parseInt(jumpInput.value, 10);
  stopPlaying();
  if (!Number.isFinite(value)) {
    say("Tick: a whole number is needed.");
    return;
  }
  if (latest !== null && value >= latest) goLive();
  else go(value);
});

window.dbnTimeline = { viewing, go, goLive, range: () => ({ first, latest }) };

/** The tick asked for by the URL (`?tick=N`) or kept by this tab, or null. */
function initialTick() {
  const fromUrl = new URL(window.location.href).searchParams.get("tick");
  const text = fromUrl ?? window.sessionStorage.getItem(STORE_KEY);
  if (text === null || text === "" || text === "live") return null;
  const t = Number.parseInt(text, 10);
  return Number.isFinite(t) ? t : null;
}

const startAt = initialTick();
if (startAt !== null) {
  view = startAt;
  wanted = startAt;
}
keep();
showControls();
// The range is asked for with the page's other first questions (live.js, `atStartup`).
atStartup(() =>
  loadRange().then(() => {
    if (view !== null) {
      const t = clamp(view);
      if (t !== view && t !== null) {
        view = t;
        wanted = t;
        keep();
        showControls();
      }
      pump();
    }
  }),
);
