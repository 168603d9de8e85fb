// Small fetch helpers: JSON in, JSON out; problem+json errors become Error(detail).

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem && (problem.detail || problem.title) ? (problem.detail || problem.title) : `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

// A server started with --token-file answers 401 without its token: the page asks for it
// once and keeps it for the session (sessionStorage: this tab, until it is closed).
const TOKEN_KEY = "cocarry.token";

export function token() { return sessionStorage.getItem(TOKEN_KEY) || ""; }

function askForToken() {
  const given = window.prompt("This cocarry server needs its access token (the content of its --token-file):");
  if (!given || !given.trim()) return false;
  sessionStorage.setItem(TOKEN_KEY, given.trim());
  return true;
}

// fetch with the token; on 401 asks for it, unless another request has meanwhile stored
// a different one, and tries once more.
async function authorizedFetch(path, init = {}) {
  const send = (t) => fetch(path, { ...init, headers: { ...(init.headers || {}), ...(t ? { Authorization: `Bearer ${t}` } : {}) } });
  const used = token();
  const response = await send(used);
  if (response.status !== 401) return response;
  if (token() === used && !askForToken()) return response;
  return send(token());
}

// A WebSocket refused for want of the token looks like any failed connection: a plain
// request finds out (and asks for the token on 401).
export async function checkAccess() {
  try { await authorizedFetch("/api/version", { cache: "no-store" }); } catch { /* server down: retried */ }
}

async function parse(response) {
  const type = response.headers.get("content-type") || "";
  const body = type.includes("json") ? await response.json() : await response.text();
  if (!response.ok) throw new ApiError(response.status, typeof body === "object" ? body : null);
  return body;
}

export async function getJson(path, { signal } = {}) {
  return parse(await authorizedFetch(path, { headers: { Accept: "application/json" }, cache: "no-store", signal }));
}

export async function postJson(path, body) {
  return parse(await authorizedFetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  }));
}

// Fetches an image and decodes it off the main thread; null when the fetch was aborted.
export async function getBitmap(path) {
  const response = await authorizedFetch(path, { cache: "no-store" });
  if (!response.ok) throw new ApiError(response.status, null);
  return createImageBitmap(await response.blob());
}

// Fetches text (a CSV export) and hands it to the browser as a download named `filename`.
export async function downloadText(path, filename) {
  const text = await parse(await authorizedFetch(path, { cache: "no-store" }));
  const url = URL.createObjectURL(new Blob([text], { type: "text/csv" }));
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
