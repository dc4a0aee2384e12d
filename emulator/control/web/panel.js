// panel.js: the servo panel (a click on a table row): live plots of the last
// 60 s (position and target, current, winding and case temperature, voltage;
// dygraphs: see docs/benchmarks.md "Dashboard plots" for why), the session and
// EEPROM parameters (names from the parameter table in GET /v1/schema), and
// the RC-mode choice (POST .../mode, in force after the next power cycle).
import { store } from "./store.js";
import { busPath, get, post } from "./api.js";
import { el, notify } from "./format.js";

// One plot per quantity: its series (store SERIES names), labels and the scale to the shown unit.
const PLOTS = [
  { title: "position / target (°)", series: ["position_ddeg", "target_ddeg"], labels: ["position", "target"], scale: 0.1 },
  { title: "current (mA)", series: ["current_ma"], labels: ["current"], scale: 1 },
  { title: "temperature (°C)", series: ["winding_dc", "case_dc"], labels: ["winding", "case"], scale: 0.1 },
  { title: "voltage (V)", series: ["voltage_mv"], labels: ["voltage"], scale: 0.001, digits: 3 },
];
const PARAMS_EVERY_MS = 1000;

let root, title, plotsBox, paramsBody, modeSelect, modeNow;
let graphs = [];
let shownId = null;
let seen = -1;
let paramsAt = 0;
let paramsBusy = false;
let onScreen = true;     // the plots are redrawn only while the panel is visible

/// Builds the panel inside `root`.
export function mount(r) {
  root = r;
  title = el("h2", {}, "servo");
  plotsBox = el("div", { class: "plots" });
  modeSelect = el("select", { "data-field": "mode-choice" }); // options: GET /v1/schema "modes"
  modeNow = el("span", { "data-field": "mode" });
  const store_ = el("button", { "data-action": "store-mode", onclick: storeMode }, "store");
  paramsBody = el("tbody", {});
  root.append(title,
    el("p", { class: "hint", "data-hint": "pick" }, "Click a row of the table to see a servo here."),
    plotsBox,
    el("div", { class: "mode" }, "mode now: ", modeNow, " · after the next power cycle: ", modeSelect, store_,
       el("span", { class: "hint" }, " (the LSS button menu's choice, kept in EEPROM)")),
    el("div", { class: "params-box" }, el("table", { class: "params" },
       el("thead", {}, el("tr", {}, el("th", {}, "parameter"), el("th", {}, "commands"), el("th", {}, "session"),
                        el("th", {}, "EEPROM"), el("th", {}, "unit"))),
       paramsBody)));
  root.classList.add("empty");
  new IntersectionObserver((es) => { onScreen = es[es.length - 1].isIntersecting; seen = -1; }).observe(root);
}

function storeMode() {
  const id = shownId;
  if (id === null) return;
  post(busPath("/servos/" + id + "/mode"), { mode: modeSelect.value })
    .then(() => notify("servo " + id + ": mode " + modeSelect.value + " stored; in force after the next power cycle"))
    .catch((e) => notify("mode of servo " + id + ": " + e.message));
}

function makeGraphs() {
  plotsBox.textContent = "";
  graphs = PLOTS.map((p) => {
    const box = el("div", { class: "plot", "data-plot": p.series[0] });
    const legend = el("span", { class: "legend" });
    plotsBox.append(el("div", { class: "plot-title" }, p.title, " ", legend), box);
    const g = new Dygraph(box, [[0].concat(p.series.map(() => null))], {
      labels: ["t"].concat(p.labels), legend: "always", labelsDiv: legend, labelsSeparateLines: false, height: 110,
      xlabel: "", axisLabelFontSize: 11, colors: ["#1f77b4", "#d95f02"], connectSeparatedPoints: false,
      digitsAfterDecimal: p.digits || 1,
      axes: { x: { axisLabelFormatter: (x) => Number(x).toFixed(0) + " s" }, y: { pixelsPerLabel: 18, axisLabelWidth: 44 } },
    });
    return { g, p, box };
  });
}

function plotData(h, p) {
  const n = h.t_s.size;
  const rows = new Array(n);
  for (let k = 0; k < n; k++) {
    const row = [h.t_s.at(k)];
    for (const s of p.series) {
      const v = h[s].at(k);
      row.push(Number.isNaN(v) ? null : v * p.scale);
    }
    rows[k] = row;
  }
  return rows;
}

async function loadParams(id) {
  if (paramsBusy) return;
  paramsBusy = true;
  try {
    const s = await get(busPath("/servos/" + id));
    if (id !== shownId) return;
    const defs = (store.schema && store.schema.parameters) || [];
    const keys = defs.length ? defs.map((d) => d.key)
      : Array.from(new Set(Object.keys(s.session || {}).concat(Object.keys(s.eeprom || {}))));
    const rows = keys.map((k) => {
      const d = defs.find((x) => x.key === k) || {};
      const sv = s.session && k in s.session ? String(s.session[k]) : "";
      const ev = s.eeprom && k in s.eeprom ? String(s.eeprom[k]) : "";
      return el("tr", { "data-param": k, title: d.doc || "" }, el("td", {}, k), el("td", {}, [d.query, d.config, d.action].filter(Boolean).join(" ")),
                el("td", { "data-field": "session" }, sv), el("td", { "data-field": "eeprom" }, ev), el("td", {}, d.unit || ""));
    });
    paramsBody.replaceChildren(...rows);
    modeNow.textContent = s.mode;
  } catch (e) {
    notify("servo " + id + ": " + e.message);
  } finally {
    paramsBusy = false;
  }
}

let modesFrom = null;

/// Called by the page's animation frame: redraws the plots when a new state arrived.
export function frame(now) {
  if (store.schema && store.schema.modes && modesFrom !== store.schema) {
    modesFrom = store.schema;
    modeSelect.replaceChildren(...store.schema.modes.map((m) => el("option", { value: m }, m)));
  }
  if (store.selected !== shownId) {
    shownId = store.selected;
    root.classList.toggle("empty", shownId === null);
    root.dataset.servo = shownId === null ? "" : String(shownId);
    paramsBody.textContent = "";
    modeNow.textContent = "";
    if (shownId !== null && !graphs.length) makeGraphs();
    paramsAt = 0;
    seen = -1;
  }
  if (shownId === null) return;
  const s = store.servos.find((x) => x.id === shownId);
  const t = "servo " + shownId + (s ? " · " + s.model : "");
  if (title.textContent !== t) title.textContent = t;
  if (now - paramsAt > PARAMS_EVERY_MS) { paramsAt = now; loadParams(shownId); }
  if (seen === store.version.state || !onScreen) return;
  seen = store.version.state;
  const h = store.history.get(shownId);
  if (!h || !h.t_s.size) return;
  for (const { g, p, box } of graphs) {
    const rows = plotData(h, p);
    g.updateOptions({ file: rows });
    const last = rows[rows.length - 1][1];
    box.dataset.last = last === null ? "" : last.toFixed(2); // the newest plotted value (a test hook)
  }
}
