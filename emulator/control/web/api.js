// api.js: every request the dashboard makes to the control API. It adds the
// bus prefix (/v1/buses/<name>/...), sends the token as Authorization: Bearer
// (never in a URL: a #token=... fragment is read once and removed from the
// address bar), and turns an error reply into an ApiError carrying the
// server's own message.

const TOKEN_KEY = "lss-emu-token";
let token = null;
let bus = null; // null: the first bus, through the plain /v1/... paths
let onAuthNeeded = () => {};

/// An HTTP error from the API: status and the server's "error" text.
export class ApiError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

/// Reads the token from the URL fragment (then removes it) or the tab's session storage.
export function initToken(authNeeded) {
  onAuthNeeded = authNeeded;
  const m = location.hash.match(/(?:^#|&)token=([^&]*)/);
  if (m) {
    setToken(decodeURIComponent(m[1]));
    history.replaceState(null, "", location.pathname + location.search);
  } else {
    token = sessionStorage.getItem(TOKEN_KEY);
  }
}

/// Remembers the token for this tab (asked once).
export function setToken(t) {
  token = t || null;
  if (token) sessionStorage.setItem(TOKEN_KEY, token);
  else sessionStorage.removeItem(TOKEN_KEY);
}

/// Selects the bus the bus-scoped paths act on (a name from /v1/buses).
export function setBus(name, first) {
  bus = name === first ? null : name;
}

/// The path of a bus-scoped resource: "/servos" -> /v1/servos or /v1/buses/<bus>/servos.
export function busPath(rest) {
  return bus ? "/v1/buses/" + encodeURIComponent(bus) + rest : "/v1" + rest;
}

/// Headers of every request: the token when there is one.
export function headers(extra) {
  const h = Object.assign({}, extra || {});
  if (token) h.Authorization = "Bearer " + token;
  return h;
}

/// One JSON request; resolves to the parsed body, rejects with ApiError.
export async function request(method, path, body) {
  const init = { method, headers: headers(body === undefined ? {} : { "Content-Type": "application/json" }),
                 cache: "no-store" };
  if (body !== undefined) init.body = JSON.stringify(body);
  const r = await fetch(path, init);
  const text = await r.text();
  let j = null;
  try { j = text ? JSON.parse(text) : null; } catch (e) { j = null; }
  if (r.status === 401) onAuthNeeded();
  if (!r.ok) throw new ApiError(r.status, (j && j.error) || text || r.statusText);
  return j;
}

export const get = (path) => request("GET", path);
export const post = (path, body) => request("POST", path, body);
export const put = (path, body) => request("PUT", path, body);
export const del = (path) => request("DELETE", path);
