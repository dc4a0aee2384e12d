// faults.js: faults and environment ([data-pane="faults"]): the active faults
// with their remaining time and a remove button; the "add fault" form,
// generated from GET /v1/fault-kinds (each parameter's unit, range, default,
// required, doc) plus the common fields of POST /v1/faults (servo,
// probability, duration_ms), checking ranges before sending and showing the
// server's message when it refuses; supply voltage and ambient controls.
import { store } from "./store.js";
import { busPath, post, put, del } from "./api.js";
import { el, notify, remaining, volts, celsius } from "./format.js";

// The fields every fault takes (docs/control-api.md, POST /v1/faults).
const COMMON = [
  { name: "servo", type: "integer", unit: "ID", min: 0, max: 250, default: null, required: false, doc: "target servo (empty: the whole bus)" },
  { name: "probability", type: "number", unit: "", min: 0, max: 1, default: 1, required: false, doc: "chance per reply or frame (per-event kinds)" },
  { name: "duration_ms", type: "integer", unit: "ms", min: 1, max: 604800000, default: null, required: false, doc: "lifetime (empty: until removed)" },
];

let listBody, kindSelect, fieldsBox, formMsg, supplyIn, ambientIn, envNow;
let builtKinds = null;
let seen = -1;
const faultRows = new Map(); // fid -> {tr, rem}

function paramsOf(kind) {
  const k = store.kinds && store.kinds.find((x) => x.kind === kind);
  if (!k) return [];
  // k.servo: "optional" (one servo, or the whole bus when empty), "required", "forbidden" (whole bus only).
  const common = COMMON.filter((c) => !(k.servo === "forbidden" && c.name === "servo") && !(!k.per_event && c.name === "probability"))
    .map((c) => (c.name === "servo" && k.servo === "required" ? Object.assign({}, c, { required: true, doc: "target servo" }) : c));
  return common.concat(k.params);
}

function range(p) {
  const lo = p.min === undefined || p.min === null ? "" : p.min;
  const hi = p.max === undefined || p.max === null ? "" : p.max;
  return lo === "" && hi === "" ? "" : lo + "…" + hi;
}

function buildFields() {
  fieldsBox.textContent = "";
  formMsg.textContent = "";
  const k = store.kinds.find((x) => x.kind === kindSelect.value);
  fieldsBox.append(el("p", { class: "hint" }, k ? k.doc + " (acts on " + k.acts_on + ")" : ""));
  for (const p of paramsOf(kindSelect.value)) {
    const input = el("input", { name: p.name, "data-param": p.name, class: "num", type: "number",
                                step: p.type === "integer" ? "1" : "any", title: p.doc || "" });
    if (p.default !== null && p.default !== undefined) input.value = String(p.default);
    fieldsBox.append(el("label", { title: p.doc || "" }, p.name + (p.required ? " *" : ""), " ", input, " ",
                        el("span", { class: "hint" }, [p.unit, range(p)].filter(Boolean).join(", "))));
  }
}

/// The body of POST /v1/faults from the form, or throws a message naming the field out of range.
function body() {
  const b = { kind: kindSelect.value };
  for (const p of paramsOf(kindSelect.value)) {
    const input = fieldsBox.querySelector('[name="' + p.name + '"]');
    const text = input.value.trim();
    if (text === "") {
      if (p.required) throw new Error("field '" + p.name + "': is required for kind '" + b.kind + "'");
      continue;
    }
    const v = Number(text);
    if (!Number.isFinite(v) || (p.type === "integer" && !Number.isInteger(v)))
      throw new Error("field '" + p.name + "': " + text + " is not " + (p.type === "integer" ? "an integer" : "a number"));
    if ((p.min !== null && p.min !== undefined && v < p.min) || (p.max !== null && p.max !== undefined && v > p.max))
      throw new Error("field '" + p.name + "': " + text + " is out of range " + range(p) + (p.unit ? " " + p.unit : ""));
    b[p.name] = v;
  }
  return b;
}

function refuse(text) {
  formMsg.textContent = text;
  formMsg.dataset.state = "refused";
}

function add(ev) {
  ev.preventDefault();
  let b;
  try { b = body(); } catch (e) { refuse(e.message); return; }
  post(busPath("/faults"), b).then((f) => {
    formMsg.textContent = "added " + f.id;
    formMsg.dataset.state = "added";
  }).catch((e) => refuse("refused by the daemon (" + e.status + "): " + e.message));
}

function setEnv(ev) {
  ev.preventDefault();
  const b = {};
  if (supplyIn.value !== "") b.supply_mv = Math.round(Number(supplyIn.value) * 1000);
  if (ambientIn.value !== "") b.ambient_dc = Math.round(Number(ambientIn.value) * 10);
  put(busPath("/environment"), b).catch((e) => notify("environment: " + e.message));
}

/// Builds the pane inside `root`.
export function mount(root) {
  listBody = el("tbody", {});
  kindSelect = el("select", { name: "kind", "data-param": "kind" });
  kindSelect.addEventListener("change", buildFields);
  fieldsBox = el("div", { class: "fields" });
  formMsg = el("p", { class: "msg", "data-field": "fault-message" });
  const form = el("form", { class: "add-fault", "data-form": "add-fault", novalidate: "" },
    el("h3", {}, "add fault"), el("label", {}, "kind ", kindSelect), fieldsBox,
    el("button", { type: "submit", "data-action": "add-fault" }, "add"), formMsg);
  form.addEventListener("submit", add);
  supplyIn = el("input", { type: "number", step: "0.1", min: "0", max: "24", class: "num", "data-env": "supply_v" });
  ambientIn = el("input", { type: "number", step: "0.5", min: "-40", max: "125", class: "num", "data-env": "ambient_c" });
  envNow = el("span", { class: "hint", "data-field": "environment" });
  const env = el("form", { class: "env", "data-form": "environment" }, el("h3", {}, "environment"),
    el("label", {}, "supply ", supplyIn, " V"), " ", el("label", {}, "ambient ", ambientIn, " °C"), " ",
    el("button", { type: "submit", "data-action": "set-environment" }, "set"), " ", envNow);
  env.addEventListener("submit", setEnv);
  root.append(
    el("table", { class: "faults" }, el("thead", {}, el("tr", {}, ...["id", "kind", "servo", "parameters", "remaining", ""].map((h) => el("th", {}, h)))), listBody),
    form, env);
}

function faultParams(f) {
  const skip = ["id", "kind", "servo", "added_us", "expires_us", "remaining_ms", "duration_ms"];
  return Object.keys(f).filter((k) => !skip.includes(k) && !(k === "probability" && f[k] === 1)).map((k) => k + "=" + f[k]).join(" ");
}

/// Called by the page's animation frame.
export function frame() {
  if (store.kinds && builtKinds !== JSON.stringify(store.kinds)) { // rebuilt only when the table changed
    builtKinds = JSON.stringify(store.kinds);
    const was = kindSelect.value;
    kindSelect.replaceChildren(...store.kinds.map((k) => el("option", { value: k.kind }, k.kind)));
    if (store.kinds.some((k) => k.kind === was)) kindSelect.value = was;
    buildFields();
  }
  if (seen === store.version.state) return;
  seen = store.version.state;
  const ids = new Set();
  for (const f of store.faults) {
    ids.add(f.id);
    let r = faultRows.get(f.id);
    if (!r) {
      const rem = el("td", { "data-field": "remaining" });
      const fid = f.id;
      const tr = el("tr", { "data-fault": fid }, el("td", {}, fid), el("td", { "data-field": "kind" }, f.kind),
        el("td", {}, f.servo === null ? "bus" : String(f.servo)), el("td", {}, faultParams(f)), rem,
        el("td", {}, el("button", { "data-action": "remove-fault", onclick: () => del(busPath("/faults/" + fid)).catch((e) => notify(e.message)) }, "remove")));
      r = { tr, rem, last: null };
      faultRows.set(f.id, r);
      listBody.append(tr);
    }
    const t = remaining(f.remaining_ms);
    if (r.last !== t) { r.last = t; r.rem.textContent = t; }
  }
  for (const [fid, r] of faultRows) if (!ids.has(fid)) { r.tr.remove(); faultRows.delete(fid); }
  const e = store.environment;
  const t = e ? "now " + volts(e.supply_mv) + " V, " + celsius(e.ambient_dc) + " °C" : "";
  if (envNow.textContent !== t) envNow.textContent = t;
}
