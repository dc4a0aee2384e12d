// main.js: the dashboard's entry: the token prompt, the bus tabs, the
// connection banner, and the page's one requestAnimationFrame loop, which
// calls every view's frame() so views draw what the store holds at most once
// per frame (the stream only updates the store).
import { initToken, setToken, setBus } from "./api.js";
import { store, connect, selectBus } from "./store.js";
import { el, volts, celsius } from "./format.js";
import * as table from "./table.js";
import * as panel from "./panel.js";
import * as wire from "./wire.js";
import * as faults from "./faults.js";
import * as world from "./world.js";
import * as console_ from "./console.js";

const views = [table, panel, wire, faults, world]; // the console has nothing to draw per frame
const $ = (sel) => document.querySelector(sel);

function askToken() {
  const dlg = $("#token");
  if (!dlg.hidden) return;
  dlg.hidden = false;
  $("#token input").focus();
}

function mountToken() {
  $("#token form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    setToken($("#token input").value.trim());
    $("#token input").value = "";
    $("#token").hidden = true;
    connect();
  });
}

let tabsFor = null, connSeen = -1, busSeen = -1;

function header() {
  if (tabsFor !== store.buses.join() + "/" + store.bus) {
    tabsFor = store.buses.join() + "/" + store.bus;
    setBus(store.bus, store.buses[0]);
    $("#tabs").replaceChildren(...store.buses.map((b) => el("button", {
      "data-bus": b, class: b === store.bus ? "tab active" : "tab",
      onclick: () => { selectBus(b); tabsFor = null; },
    }, b)));
  }
  if (connSeen !== store.version.conn) {
    connSeen = store.version.conn;
    const c = $("#conn");
    c.dataset.state = store.conn;
    c.textContent = store.conn === "live" ? "live" : store.conn === "connecting" ? "connecting…" : store.connDetail;
    if (store.conn === "auth") askToken();
  }
  if (busSeen !== store.version.state) {
    busSeen = store.version.state;
    const b = store.busInfo;
    const t = b ? b.name + " · " + b.baud + " baud · " + b.servo_count + " servo(s) · supply " +
      volts(b.environment.supply_mv) + " V · ambient " + celsius(b.environment.ambient_dc) + " °C · t " +
      (store.t_us / 1e6).toFixed(1) + " s · replies " + b.counters.replies_out : "";
    if ($("#businfo").textContent !== t) $("#businfo").textContent = t;
  }
}

function loop(now) {
  header();
  for (const v of views) {
    try { v.frame(now); } catch (e) { console.error(e); }
  }
  requestAnimationFrame(loop);
}

initToken(askToken);
mountToken();
table.mount($('[data-pane="table"]'));
panel.mount($('[data-pane="panel"]'));
wire.mount($('[data-pane="wire"]'));
faults.mount($('[data-pane="faults"]'));
world.mount($('[data-pane="world"]'));
console_.mount($('[data-pane="console"]'));
requestAnimationFrame(loop);
connect();
