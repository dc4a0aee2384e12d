// store.js: the one store every view reads. The event stream (GET /v1/events,
// Server-Sent Events read with fetch so the token can go in a header) feeds
// it: `state` (servos, faults, environment, bus), `sniff` (wire records) and
// `world` (body poses). Views never render from here: they read the store in
// the page's one requestAnimationFrame loop (main.js) when its version moved.
import { busPath, headers, get, setBus, ApiError } from "./api.js";

export const STATE_HZ = 10;          // table and plots (the issue: >= 10 Hz)
export const WORLD_HZ = 20;          // poses (>= 20 Hz)
export const HISTORY_S = 60;         // the servo panel's plots
export const SNIFF_KEEP = 5000;      // wire monitor lines held

/// A fixed-capacity ring of numbers (oldest dropped).
export class Ring {
  constructor(cap) { this.buf = new Float64Array(cap); this.cap = cap; this.start = 0; this.size = 0; }
  push(v) {
    const i = (this.start + this.size) % this.cap;
    this.buf[i] = v;
    if (this.size < this.cap) this.size++; else this.start = (this.start + 1) % this.cap;
  }
  at(k) { return this.buf[(this.start + k) % this.cap]; }
  clear() { this.start = 0; this.size = 0; }
}

/// Series kept per servo for the panel's plots (values as the stream gives them).
export const SERIES = ["t_s", "position_ddeg", "target_ddeg", "current_ma", "winding_dc", "case_dc", "voltage_mv"];

export const store = {
  conn: "connecting",      // "connecting" | "live" | "disconnected" | "auth"
  connDetail: "",
  buses: [],               // /v1/buses names
  bus: null,
  schema: null,            // /v1/schema
  kinds: null,             // /v1/fault-kinds
  servos: [],              // brief servo objects of the last state event, slot order
  faults: [],
  environment: null,
  busInfo: null,
  t_us: 0,
  history: new Map(),      // servo id -> {series name: Ring}
  sniff: [],               // records, oldest first, at most SNIFF_KEEP
  sniffAdded: 0,           // records ever added (views track what they drew)
  sniffMissed: 0,          // ids skipped by the stream (lines not received)
  world: null,             // /v1/world
  poses: null,             // /v1/world/poses object
  selected: null,          // servo id of the panel
  version: { state: 0, sniff: 0, world: 0, conn: 0, meta: 0, poses: 0 },
};

function bump(k) { store.version[k]++; }

export function setConn(c, detail) {
  store.conn = c;
  store.connDetail = detail || "";
  bump("conn");
}

function historyOf(id) {
  let h = store.history.get(id);
  if (!h) {
    h = {};
    for (const s of SERIES) h[s] = new Ring(HISTORY_S * STATE_HZ + 1);
    store.history.set(id, h);
  }
  return h;
}

function onState(st) {
  store.t_us = st.t_us;
  store.servos = st.servos;
  store.faults = st.faults || [];
  store.environment = st.environment || null;
  store.busInfo = st.bus || null;
  const t = st.t_us / 1e6;
  for (const s of st.servos) {
    const h = historyOf(s.id);
    if (h.t_s.size && t < h.t_s.at(h.t_s.size - 1)) for (const k of SERIES) h[k].clear(); // daemon restarted
    h.t_s.push(t);
    for (const k of SERIES.slice(1)) {
      const v = s[k];
      h[k].push(v === null || v === undefined ? NaN : v);
    }
  }
  bump("state");
}

function onSniff(records) {
  for (const r of records) store.sniff.push(r);
  store.sniffAdded += records.length;
  if (store.sniff.length > SNIFF_KEEP) store.sniff.splice(0, store.sniff.length - SNIFF_KEEP);
  bump("sniff");
}

/// Empties the wire monitor's records.
export function clearSniff() {
  store.sniff = [];
  bump("sniff");
}

function onPoses(p) {
  store.poses = p;
  bump("poses");
}

/// Parses a text/event-stream body: calls handle(event, data, id) per event.
async function readEvents(body, handle, signal) {
  const reader = body.getReader();
  const dec = new TextDecoder();
  let buf = "";
  while (!signal.aborted) {
    const { value, done } = await reader.read();
    if (done) break;
    buf += dec.decode(value, { stream: true });
    let end;
    while ((end = buf.search(/\r?\n\r?\n/)) >= 0) {
      const block = buf.slice(0, end);
      buf = buf.slice(end).replace(/^\r?\n\r?\n/, "");
      let ev = "message", data = [], id = null;
      for (const line of block.split(/\r?\n/)) {
        if (!line || line[0] === ":") continue;
        const c = line.indexOf(":");
        const field = c < 0 ? line : line.slice(0, c);
        const val = c < 0 ? "" : line.slice(c + 1).replace(/^ /, "");
        if (field === "event") ev = val;
        else if (field === "data") data.push(val);
        else if (field === "id") id = val;
      }
      if (data.length) handle(ev, data.join("\n"), id);
    }
  }
}

// A table the page can do without (then shown as numbers, or no world): null when the
// daemon does not serve it; a refused token still stops the connection.
async function optional(path) {
  try { return await get(path); } catch (e) {
    if (e instanceof ApiError && e.status === 401) throw e;
    console.warn(path + ": " + e.message);
    return null;
  }
}

const STALL_MS = 5000;
let controller = null;
let retryTimer = null;
let lastId = null;

/// (Re)reads the tables and the world of the selected bus, then opens the stream.
export async function connect() {
  if (controller) controller.abort();
  clearTimeout(retryTimer);
  const ctl = new AbortController();
  controller = ctl;
  let watchdog = null;
  try {
    const buses = await get("/v1/buses");
    store.buses = buses.map((b) => b.name);
    if (!store.bus || !store.buses.includes(store.bus)) store.bus = store.buses[0];
    setBus(store.bus, store.buses[0]);
    if (!store.schema) store.schema = await optional("/v1/schema");
    store.kinds = await optional(busPath("/fault-kinds")); // ranges resolved for this bus (its baud)
    store.world = await optional(busPath("/world"));
    bump("meta");
    bump("world");
    const worldHz = store.world && store.world.physics === "mujoco" ? WORLD_HZ : 0;
    const url = busPath("/events") + "?state_hz=" + STATE_HZ + "&world_hz=" + worldHz + "&sniff=1";
    const r = await fetch(url, { headers: headers(), cache: "no-store", signal: ctl.signal });
    if (r.status === 401) throw new ApiError(401, "token required");
    if (!r.ok) throw new ApiError(r.status, await r.text());
    setConn("live");
    lastId = null;
    // State comes every 1/STATE_HZ s: a stream silent for STALL_MS is dead (a daemon gone without
    // closing the socket); abort it and reconnect.
    let heard = Date.now();
    watchdog = setInterval(() => { if (Date.now() - heard > STALL_MS) ctl.abort(); }, 1000);
    ctl.signal.addEventListener("abort", () => clearInterval(watchdog));
    await readEvents(r.body, (ev, data, id) => {
      heard = Date.now();
      if (id !== null) {
        const n = Number(id);
        if (lastId !== null && n > lastId + 1) store.sniffMissed += n - lastId - 1;
        lastId = n;
      }
      const j = JSON.parse(data);
      if (ev === "state") onState(j);
      else if (ev === "sniff") onSniff(j);
      else if (ev === "world") onPoses(j);
    }, ctl.signal);
    throw new Error(ctl.signal.aborted ? "stream stalled" : "stream ended");
  } catch (e) {
    clearInterval(watchdog);
    if (controller !== ctl) return; // replaced by a newer connection (another bus, a new token)
    if (e instanceof ApiError && e.status === 401) {
      setConn("auth", "this daemon needs its control token");
      return; // main.js reconnects once a token is given
    }
    setConn("disconnected", "disconnected, retrying");
    retryTimer = setTimeout(connect, 1000);
  }
}

/// Switches the page to another bus (a tab).
export function selectBus(name) {
  if (name === store.bus) return;
  store.bus = name;
  setBus(name, store.buses[0]);
  store.servos = [];
  store.faults = [];
  store.busInfo = null;
  store.environment = null;
  store.history.clear();
  store.sniff = [];
  store.selected = null;
  store.world = null;
  store.poses = null;
  bump("state"); bump("sniff"); bump("world");
  connect();
}
