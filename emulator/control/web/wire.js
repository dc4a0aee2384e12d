// wire.js: the wire monitor ([data-pane="wire"]): the sniffer's records live,
// host frames, servo replies (with their latency) and events each in their
// own style; filters by servo and by text; pause/resume (the view stops, the
// records are still held); clear; download of what is held as JSON lines in
// the --sniff format. New lines are drawn in batches, once per animation
// frame, never one by one as they arrive; at most SNIFF_KEEP are kept.
import { store, clearSniff, SNIFF_KEEP } from "./store.js";
import { el } from "./format.js";

let list, servoFilter, textFilter, pauseBtn, countText;
let paused = false;
let drawnAdded = 0;  // store.sniffAdded when last drawn
let drawnVersion = -1;
let filterKey = "";

/// A record's bytes as text: the final \r dropped, other control bytes as \r, \n, \xNN.
function printable(raw) {
  if (typeof raw !== "string") return "";
  return raw.replace(/\r$/, "").replace(/[\x00-\x1f\x7f-\uffff]/g, (c) => {
    if (c === "\r") return "\\r";
    if (c === "\n") return "\\n";
    return "\\x" + c.charCodeAt(0).toString(16).padStart(2, "0");
  });
}

/// [direction column, text, style class] of one record.
function describe(r) {
  if (r.dir === "host") return ["host→", printable(r.raw), "host"];
  if (r.dir === "servo") {
    const lat = typeof r.latency_us === "number" ? " (+" + r.latency_us + " µs)" : "";
    return ["←" + r.id, printable(r.raw) + lat, "servo"];
  }
  const rest = [];
  for (const k in r) if (!["t_us", "wall", "bus", "event"].includes(k)) rest.push(k + "=" + JSON.stringify(r[k]));
  return ["**", r.event + ": " + rest.join(" "), "event ev-" + r.event];
}

function servoOf(r) {
  if (typeof r.id === "number") return r.id;
  return null;
}

function matches(r, text) {
  const sid = servoFilter.value;
  if (sid !== "") {
    const n = Number(sid);
    if (servoOf(r) !== n && !(Array.isArray(r.ids) && r.ids.includes(n))) return false;
  }
  return !text || text.every((w) => r._text.includes(w));
}

function lineOf(r) {
  const [dir, text, cls] = describe(r);
  const t = (r.t_us / 1e6).toFixed(6);
  return el("div", { class: "line " + cls }, el("span", { class: "t" }, t), el("span", { class: "dir" }, dir),
            el("span", { class: "txt" }, text));
}

function ensureText(r) {
  if (r._text === undefined) {
    const [dir, text] = describe(r);
    Object.defineProperty(r, "_text", { value: (dir + " " + text).toLowerCase() });
  }
}

function words() {
  const v = textFilter.value.trim().toLowerCase();
  return v ? v.split(/\s+/) : null;
}

function download() {
  const text = store.sniff.map((r) => JSON.stringify(r)).join("\n") + (store.sniff.length ? "\n" : "");
  const url = URL.createObjectURL(new Blob([text], { type: "application/x-ndjson" }));
  const a = el("a", { href: url, download: "lss-sniff-" + (store.bus || "bus") + ".jsonl" });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/// Builds the monitor inside `root`.
export function mount(root) {
  servoFilter = el("input", { type: "number", min: "0", max: "254", placeholder: "all", "data-filter": "servo", class: "num" });
  textFilter = el("input", { type: "search", placeholder: "text", "data-filter": "text" });
  pauseBtn = el("button", { "data-action": "pause", onclick: () => {
    paused = !paused;
    pauseBtn.textContent = paused ? "resume" : "pause";
    root.classList.toggle("paused", paused);
  } }, "pause");
  const clearBtn = el("button", { "data-action": "clear", onclick: () => { clearSniff(); list.textContent = ""; drawnAdded = store.sniffAdded; } }, "clear");
  const dl = el("button", { "data-action": "download", onclick: download }, "download .jsonl");
  countText = el("span", { class: "hint", "data-field": "count" });
  list = el("div", { class: "lines", "data-lines": "" });
  root.append(el("div", { class: "bar" }, "servo ", servoFilter, " ", textFilter, " ", pauseBtn, clearBtn, dl, " ", countText), list);
  for (const i of [servoFilter, textFilter]) i.addEventListener("input", () => { filterKey = ""; });
}

/// Called by the page's animation frame: appends what arrived since the last frame.
export function frame() {
  const key = servoFilter.value + "\u0000" + textFilter.value;
  const text = words();
  if (key !== filterKey) {
    filterKey = key;
    drawnAdded = store.sniffAdded - store.sniff.length; // redraw everything held
    list.textContent = "";
    drawnVersion = -1;
  }
  if (paused || drawnVersion === store.version.sniff) return;
  drawnVersion = store.version.sniff;
  const fresh = Math.min(store.sniffAdded - drawnAdded, store.sniff.length);
  drawnAdded = store.sniffAdded;
  if (fresh <= 0) {
    if (!store.sniff.length) list.textContent = "";
    countText.textContent = store.sniff.length + " held";
    return;
  }
  const atBottom = list.scrollTop + list.clientHeight >= list.scrollHeight - 4;
  if (fresh >= SNIFF_KEEP) list.textContent = "";
  const frag = document.createDocumentFragment();
  for (let k = store.sniff.length - fresh; k < store.sniff.length; k++) {
    const r = store.sniff[k];
    ensureText(r);
    if (matches(r, text)) frag.append(lineOf(r));
  }
  list.append(frag);
  let extra = list.childElementCount - SNIFF_KEEP;
  while (extra-- > 0) list.firstElementChild.remove();
  if (atBottom) list.scrollTop = list.scrollHeight;
  countText.textContent = store.sniff.length + " held" + (store.sniffMissed ? ", " + store.sniffMissed + " event(s) missed" : "");
}
