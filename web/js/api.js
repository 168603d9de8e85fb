// Small fetch helpers: JSON in, JSON out; problem+json errors become Error(detail).

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem && (problem.detail || problem.title) ? (problem.detail || problem.title) : `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

async function parse(response) {
  const type = response.headers.get("content-type") || "";
  const body = type.includes("json") ? await response.json() : await response.text();
  if (!response.ok) throw new ApiError(response.status, typeof body === "object" ? body : null);
  return body;
}

export async function getJson(path, { signal } = {}) {
  return parse(await fetch(path, { headers: { Accept: "application/json" }, cache: "no-store", signal }));
}

export async function postJson(path, body) {
  return parse(await fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  }));
}

// Fetches an image and decodes it off the main thread; null when the fetch was aborted.
export async function getBitmap(path) {
  const response = await fetch(path, { cache: "no-store" });
  if (!response.ok) throw new ApiError(response.status, null);
  return createImageBitmap(await response.blob());
}
