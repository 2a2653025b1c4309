// The live connection shared by every page: one EventSource on /api/events, handlers by
// event name, reconnection, and small fetch helpers for the JSON API.
//
// Every page module imports this one module, so a page holds exactly one stream. The
// browser's EventSource reconnects by itself after a dropped connection and sends
// Last-Event-ID, so the server can replay what was missed or send a snapshot. When the
// stream is closed for good (the server answered with an error, or restarted), a new
// EventSource is opened after a growing delay; the server then starts with a snapshot.

// A page that shows only the newest state (all but the Charts page) asks for at most one
// tick event per TICK_EVERY_MS, the newest (GET /api/events?ticks=latest, which merges the
// skipped ticks' faults, learned and succeeded and keeps every other event in order):
// at 100 ticks/s, parsing and dispatching 100 events a second was most of a live page's
// main thread (issue 9, item 7). A page that needs every tick says <body data-ticks="all">;
// one that repaints less often may ask for fewer, e.g. <body data-tick-ms="500">.
export const TICK_EVERY_MS = Number(document.body.dataset.tickMs) || 100;
const STREAM_URL = document.body.dataset.ticks === "all"
  ? "/api/events"
  : `/api/events?ticks=latest&every_ms=${TICK_EVERY_MS}`;

const EVENT_TYPES = ["snapshot", "tick", "goal", "network", "clients", "runner", "breakpoint", "control"];
const MAX_RETRY_MS = 10000;

const handlers = new Map();
let source = null;
let retryMs = 500;
let retryTimer = null;
let lastEventId = null;

/** Call `fn(data, event)` for every event named `type` (see EVENT_TYPES). */
export function on(type, fn) {
  if (!handlers.has(type)) handlers.set(type, []);
  handlers.get(type).push(fn);
}

/** The id of the last event received (for diagnostics and tests). */
export function lastId() {
  return lastEventId;
}

function dispatch(type, event) {
  let data;
  try {
    data = JSON.parse(event.data);
  } catch (err) {
    console.error(`dbn: ${type} event with malformed data`, err);
    return;
  }
  if (event.lastEventId) lastEventId = event.lastEventId;
  if (document.body.dataset.live !== "open" && source && source.readyState === EventSource.OPEN) setStatus("open", "live");
  for (const fn of handlers.get(type) || []) {
    try {
      fn(data, event);
    } catch (err) {
      console.error(`dbn: ${type} handler failed`, err);
    }
  }
}

function setStatus(state, text) {
  const el = document.getElementById("live-status");
  if (!el) return;
  const changed = document.body.dataset.live !== state;
  el.dataset.state = state;
  el.textContent = text;
  document.body.dataset.live = state;
  // "open" or not: pages disable what needs the server while it cannot be reached.
  if (changed) window.dispatchEvent(new CustomEvent("dbn:live", { detail: { state } }));
}

function scheduleReconnect() {
  if (retryTimer !== null) return;
  setStatus("closed", `disconnected, retrying in ${Math.round(retryMs / 100) / 10} s`);
  retryTimer = window.setTimeout(() => {
    retryTimer = null;
    open();
  }, retryMs);
  retryMs = Math.min(retryMs * 2, MAX_RETRY_MS);
}

function open() {
  if (source) source.close();
  setStatus("connecting", "connecting…");
  source = new EventSource(STREAM_URL);
  source.addEventListener("open", () => {
    retryMs = 500;
    setStatus("open", "live");
  });
  source.addEventListener("error", () => {
    if (source.readyState === EventSource.CLOSED) {
      scheduleReconnect();
    } else {
      setStatus("closed", "disconnected, reconnecting…");
    }
  });
  for (const type of EVENT_TYPES) {
    source.addEventListener(type, (event) => dispatch(type, event));
  }
}

// A page whose first view waits for one large answer (the Charts page's history window)
// says so with <body data-startup="deferred">: the shared modules' first questions to the
// server (runner, goals, names, control) wait until the page calls `started()`, so that
// answer does not share the busy server with a dozen others (issue 9, item 7). On every
// other page `atStartup` runs its function at once.
let startupQueue = document.body.dataset.startup === "deferred" ? [] : null;

/** Run `fn` now, or once the page has drawn its first data (see above). */
export function atStartup(fn) {
  if (startupQueue) startupQueue.push(fn);
  else fn();
}

/** The page's first data is drawn: run what waited for it. */
export function started() {
  const waiting = startupQueue || [];
  startupQueue = null;
  for (const fn of waiting) {
    try {
      fn();
    } catch (err) {
      console.error("dbn: start-up", err);
    }
  }
}

/** Open the stream once the page's modules have registered their handlers. */
export function start() {
  if (source === null && retryTimer === null) open();
}

window.addEventListener("pagehide", () => {
  if (source) source.close();
});

/** An error from the API, carrying the HTTP status and the server's message. */
export class ApiError extends Error {
  constructor(status, message, data) {
    super(message);
    this.status = status;
    this.data = data;
  }
}

/** The message of an error body's `detail` (a problem's sentence; a list of FastAPI-style
 * validation items from an older service). */
function describeDetail(detail) {
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) {
    return detail
      .map((item) => {
        const where = Array.isArray(item.loc) ? item.loc.filter((p) => p !== "body").join(".") : "";
        return where ? `${where}: ${item.msg}` : String(item.msg);
      })
      .join("; ");
  }
  return JSON.stringify(detail);
}

const STATE_CHANGING = new Set(["POST", "PATCH", "PUT", "DELETE"]);

/** fetch a JSON API path; `body` is sent as JSON, `headers` added. Resolves to the parsed
 * answer (or null); rejects with an ApiError carrying the parsed error body as `data`.
 * A state-changing call always sends JSON (`{}` when there is no body): the server refuses
 * anything else, which is what keeps other sites from changing the robot (issue 8). */
export async function api(path, { method = "GET", body, headers = {} } = {}) {
  const verb = method.toUpperCase();
  const init = {
    method: verb,
    headers: { Accept: "application/json", ...headers },
    credentials: "same-origin",
  };
  if (body !== undefined || STATE_CHANGING.has(verb)) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body === undefined ? {} : body);
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (err) {
    setStatus("closed", "disconnected");
    throw new ApiError(0, "the server cannot be reached", null);
  }
  const text = await response.text();
  let data = null;
  if (text) {
    try {
      data = JSON.parse(text);
    } catch {
      data = text;
    }
  }
  if (!response.ok) {
    // An RFC 9457 problem: `detail` is the sentence to show; for invalid input it already
    // names the failing fields ("motivation: Input should be …"), listed in `errors`.
    const detail = data && typeof data === "object" && "detail" in data ? data.detail : data;
    throw new ApiError(response.status, `${response.status}: ${describeDetail(detail)}`, data);
  }
  return data;
}

/** Remove every child of `el`. */
export function clear(el) {
  while (el.firstChild) el.removeChild(el.firstChild);
}

/** A new element with text set through textContent (never parsed as HTML). */
export function element(tag, { text, className, attrs } = {}) {
  const el = document.createElement(tag);
  if (className) el.className = className;
  if (text !== undefined && text !== null) el.textContent = String(text);
  if (attrs) for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  return el;
}

/** Call `fn` at most once per `ms`, always with the latest arguments (trailing call kept). */
export function throttle(fn, ms) {
  let timer = null;
  let pending = null;
  return (...args) => {
    pending = args;
    if (timer !== null) return;
    timer = window.setTimeout(() => {
      timer = null;
      const call = pending;
      pending = null;
      fn(...call);
    }, ms);
  };
}

/** Call `fn` once before the next repaint with the latest arguments given meanwhile, so a
 * fast tick rate costs one redraw per frame (and none while the tab is hidden). */
export function onNextFrame(fn) {
  let scheduled = false;
  let latest = null;
  return (...args) => {
    latest = args;
    if (scheduled) return;
    scheduled = true;
    window.requestAnimationFrame(() => {
      scheduled = false;
      fn(...latest);
    });
  };
}

/** Call `fn` with the latest arguments at the next multiple of `ms` on the page's clock
 * (performance.now()), in an animation frame; calls meanwhile only replace the arguments.
 * Parts of a page paced with the same `ms` (or multiples of it) change in the same frame,
 * so a live page repaints once per `ms` however many of them change. A repaint costs
 * more than the change itself: Chromium copies every canvas of the page again (the
 * graph's three, the charts'), measured with CDP tracing while live (issue 9, item 7).
 * Nothing runs while the tab is hidden (no animation frame); the latest call runs when
 * it is shown again. */
export function paced(fn, ms) {
  let scheduled = false;
  let latest = null;
  return (...args) => {
    latest = args;
    if (scheduled) return;
    scheduled = true;
    window.setTimeout(() => {
      window.requestAnimationFrame(() => {
        scheduled = false;
        const call = latest;
        latest = null;
        fn(...call);
      });
    }, ms - (performance.now() % ms));
  };
}

/** The interval on which live pages change their text and graphs (see `paced`). */
export const PAINT_MS = 500;

/** Format an energy for display. */
export function formatEnergy(value) {
  if (typeof value !== "number" || !Number.isFinite(value)) return "–";
  const abs = Math.abs(value);
  if (abs !== 0 && (abs < 0.01 || abs >= 10000)) return value.toExponential(2);
  return value.toFixed(2);
}
