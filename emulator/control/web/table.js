// table.js: the servo table: one row per servo ([data-servo="ID"]), cells
// with [data-field=...] hooks, a dial of position and target, the LED swatch
// (blinking as LB says), power off/on/cycle buttons. Only cells whose value
// changed are written. A click on a row opens the servo panel.
import { store } from "./store.js";
import { busPath, post } from "./api.js";
import { deg, volts, celsius, int, statusName, reasonName, ledRgb, ledName, blinks, el } from "./format.js";
import { notify } from "./format.js";

const COLS = [
  ["id", "ID"], ["model", "model"], ["powered", "power"], ["status", "status"], ["reason", "safe-mode reason"],
  ["position_deg", "position °"], ["target_deg", "target °"], ["speed", "speed °/s"], ["current_ma", "current mA"],
  ["voltage_v", "supply V"], ["temperature_c", "temp °C"], ["led", "LED"], ["actions", ""],
];

let tbody = null;
const rows = new Map(); // slot -> {tr, cells: {field: td}, last: {field: text}, dial, swatch}
let seen = -1;

function dial() {
  const ns = "http://www.w3.org/2000/svg";
  const svg = document.createElementNS(ns, "svg");
  svg.setAttribute("viewBox", "-10 -10 20 20");
  svg.setAttribute("class", "dial");
  const c = document.createElementNS(ns, "circle");
  c.setAttribute("r", "9");
  const tgt = document.createElementNS(ns, "line");
  tgt.setAttribute("class", "tgt");
  const pos = document.createElementNS(ns, "line");
  pos.setAttribute("class", "pos");
  for (const l of [tgt, pos]) { l.setAttribute("x1", "0"); l.setAttribute("y1", "0"); l.setAttribute("x2", "0"); l.setAttribute("y2", "-8"); }
  svg.append(c, tgt, pos);
  return { svg, pos, tgt, lastPos: null, lastTgt: undefined };
}

function power(id, action, ev) {
  ev.stopPropagation();
  post(busPath("/servos/" + id + "/power"), { action }).catch((e) => notify("power " + action + " of servo " + id + ": " + e.message));
}

function makeRow(s) {
  const tr = el("tr", {});
  const cells = {};
  for (const [f] of COLS) {
    const td = el("td", { "data-field": f });
    cells[f] = td;
    tr.append(td);
  }
  const r = { tr, cells, last: {}, dial: dial(), id: s.id };
  const posText = el("span", {});
  cells.position_deg.append(r.dial.svg, posText);
  r.posText = posText;
  r.swatch = el("span", { class: "swatch" });
  r.ledText = el("span", {});
  cells.led.append(r.swatch, r.ledText);
  for (const a of ["off", "on", "cycle"]) {
    cells.actions.append(el("button", { "data-action": "power-" + a, onclick: (ev) => power(r.id, a, ev) }, a));
  }
  tr.addEventListener("click", () => { store.selected = r.id; store.version.meta++; });
  return r;
}

function set(r, field, text, node) {
  if (r.last[field] === text) return;
  r.last[field] = text;
  (node || r.cells[field]).textContent = text;
}

function rotate(line, ddeg) {
  line.setAttribute("transform", "rotate(" + (ddeg / 10) + ")");
}

function update(r, s) {
  if (r.id !== s.id || r.tr.dataset.servo !== String(s.id)) { r.id = s.id; r.tr.dataset.servo = String(s.id); }
  set(r, "id", String(s.id));
  set(r, "model", s.model);
  set(r, "powered", s.powered ? (s.power_state === "booting" ? "booting" : "on") : "off");
  set(r, "status", statusName(s.status));
  if (r.cells.status.dataset.value !== String(s.status)) r.cells.status.dataset.value = String(s.status);
  set(r, "reason", reasonName(s.safe_mode_reason));
  set(r, "position_deg", deg(s.position_ddeg), r.posText);
  set(r, "target_deg", deg(s.target_ddeg));
  set(r, "speed", deg(s.velocity_ddeg_s));
  set(r, "current_ma", int(s.current_ma));
  set(r, "voltage_v", volts(s.voltage_mv));
  set(r, "temperature_c", celsius(s.temperature_dc));
  if (r.dial.lastPos !== s.position_ddeg) { r.dial.lastPos = s.position_ddeg; rotate(r.dial.pos, s.position_ddeg); }
  if (r.dial.lastTgt !== s.target_ddeg) {
    r.dial.lastTgt = s.target_ddeg;
    r.dial.tgt.style.display = s.target_ddeg === null ? "none" : "";
    if (s.target_ddeg !== null) rotate(r.dial.tgt, s.target_ddeg);
  }
  const led = s.powered ? s.led : 0;
  const blink = s.powered && blinks(s.blink || 0, s.status);
  const key = led + "/" + blink;
  if (r.last.ledKey !== key) {
    r.last.ledKey = key;
    r.swatch.style.background = ledRgb(led);
    r.swatch.classList.toggle("blink", blink);
    r.ledText.textContent = ledName(led);
  }
  const sel = store.selected === s.id;
  if (r.last.sel !== sel) { r.last.sel = sel; r.tr.classList.toggle("selected", sel); }
  const safe = s.status === 10;
  if (r.last.safe !== safe) { r.last.safe = safe; r.tr.classList.toggle("safe", safe); }
}

/// Builds the table inside `root`.
export function mount(root) {
  const thead = el("thead", {}, el("tr", {}, ...COLS.map(([, h]) => el("th", {}, h))));
  tbody = el("tbody", {});
  root.append(el("table", { class: "servos" }, thead, tbody));
}

/// Called by the page's animation frame: brings the rows to the last state.
export function frame() {
  const v = store.version.state + store.version.meta * 1e6;
  if (v === seen) return;
  seen = v;
  const slots = new Set();
  for (const s of store.servos) {
    slots.add(s.slot);
    let r = rows.get(s.slot);
    if (!r) {
      r = makeRow(s);
      rows.set(s.slot, r);
      tbody.append(r.tr); // slot order: the stream lists servos in slot order
    }
    update(r, s);
  }
  for (const [slot, r] of rows) if (!slots.has(slot)) { r.tr.remove(); rows.delete(slot); }
}
