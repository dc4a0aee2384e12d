// format.js: the stream carries numbers (tenths of a degree, mA, mV, tenths
// of a degree C); these turn them into the text the views show, and name
// codes (status, safe-mode reason, LED colour) from GET /v1/schema.
import { store } from "./store.js";

/// "90.0" from 900 tenths of a degree; "—" without a value.
export const deg = (ddeg) => (ddeg === null || ddeg === undefined ? "—" : (ddeg / 10).toFixed(1));
export const volts = (mv) => (mv === null || mv === undefined ? "—" : (mv / 1000).toFixed(2));
export const celsius = (dc) => (dc === null || dc === undefined ? "—" : (dc / 10).toFixed(1));
export const int = (v) => (v === null || v === undefined ? "—" : String(v));

function named(table, code) {
  const row = table && table.find((r) => r.code === code);
  return row ? row.name : String(code);
}

/// A Q status code by name ("holding"), the number while the schema is not read.
export const statusName = (code) => named(store.schema && store.schema.statuses, code);
/// A Q1 safe-mode reason by name; "" for none.
export const reasonName = (code) => (code ? named(store.schema && store.schema.safe_mode_reasons, code) : "");

/// The swatch colour of an LED colour code.
export function ledRgb(code) {
  const row = store.schema && store.schema.led_colors && store.schema.led_colors.find((r) => r.code === code);
  return row ? row.rgb : "#000000";
}
export function ledName(code) {
  return named(store.schema && store.schema.led_colors, code);
}

// The LB blink mask's bit for each Q status (1 limp, 2 holding, 4 accelerating,
// 8 decelerating, 16 free, 32 travelling: the protocol's CLB table).
const BLINK_BIT = { 1: 1, 6: 2, 3: 4, 5: 8, 2: 16, 4: 32 };
/// Whether an LED with blink mask `mask` blinks in status `status`.
export const blinks = (mask, status) => !!(mask & (BLINK_BIT[status] || 0));

/// Seconds, for remaining times: "12.3 s", "until removed" for null.
export const remaining = (ms) => (ms === null || ms === undefined ? "until removed" : (ms / 1000).toFixed(1) + " s");

/// Creates an element with attributes and children (text or nodes).
export function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const k in attrs || {}) {
    if (k === "class") e.className = attrs[k];
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), attrs[k]);
    else e.setAttribute(k, attrs[k]);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

let noticeTimer = null;
/// Shows a message (a refused request, a failed action) in the page's notice bar for a few seconds.
export function notify(text) {
  const n = document.getElementById("notice");
  if (!n) return;
  n.textContent = text;
  n.hidden = false;
  clearTimeout(noticeTimer);
  noticeTimer = setTimeout(() => { n.hidden = true; }, 6000);
}
