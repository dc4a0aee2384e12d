// console.js: puts one line of raw LSS text on the bus as a host would
// (POST /v1/console); it and its replies appear in the wire monitor. The line
// shares the wire with the host under test: the page says so.
import { busPath, post } from "./api.js";
import { el } from "./format.js";

/// Builds the console inside `root`.
export function mount(root) {
  const input = el("input", { type: "text", maxlength: "256", placeholder: "#1QD", "data-field": "console-line", spellcheck: "false" });
  const msg = el("span", { class: "msg", "data-field": "console-message" });
  const history = [];
  let back = 0;
  const form = el("form", { "data-form": "console" }, input, el("button", { type: "submit", "data-action": "send" }, "send"), " ", msg);
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const line = input.value;
    if (!line) return;
    history.push(line);
    back = 0;
    post(busPath("/console"), { line }).then((r) => {
      msg.textContent = "sent " + r.bytes + " byte(s)";
      msg.dataset.state = "sent";
      input.value = "";
    }).catch((e) => { msg.textContent = "refused (" + e.status + "): " + e.message; msg.dataset.state = "refused"; });
  });
  input.addEventListener("keydown", (ev) => {
    if ((ev.key === "ArrowUp" || ev.key === "ArrowDown") && history.length) {
      back = Math.max(0, Math.min(history.length, back + (ev.key === "ArrowUp" ? 1 : -1)));
      input.value = back ? history[history.length - back] : "";
      ev.preventDefault();
    }
  });
  root.append(el("p", { class: "hint warn" }, "This line shares the wire with the host under test: its bytes and the replies reach every endpoint, and can collide with the host's own frames."), form);
}
