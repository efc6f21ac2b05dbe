// fetch wrapper: JSON in and out, bearer token, errors as ApiError with the server's message.

export class ApiError extends Error {
  constructor(status, message, body) {
    super(message);
    this.name = "ApiError";
    this.status = status;
    this.body = body;
  }
}

/** The human-readable reason from a FastAPI error body ({detail: "..."} or a validation list). */
function reasonOf(body, status) {
  const detail = body?.detail ?? body?.message ?? body?.error;
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) {
    // {loc, msg, type} problems; loc[0] is "body"/"query"/"path", the rest names the field (if any).
    return detail.map((d) => (d.loc?.length > 1 ? `${d.loc.slice(1).join(".")}: ${d.msg}` : (d.msg ?? JSON.stringify(d)))).join("; ");
  }
  if (detail && typeof detail === "object") return detail.message ?? JSON.stringify(detail);
  return `request failed (HTTP ${status})`;
}

/**
 * request("GET", "/api/...", {token, body, raw}) -> parsed JSON (or the Response when raw).
 * A network failure is an ApiError with status 0, so callers can tell "offline" from "refused".
 */
export async function request(method, path, { token = null, body = undefined, raw = false, headers = {} } = {}) {
  const init = { method, headers: { Accept: "application/json", ...headers } };
  if (token) init.headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) {
    if (typeof body === "string") {
      init.body = body;
    } else {
      init.headers["Content-Type"] = "application/json";
      init.body = JSON.stringify(body);
    }
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (err) {
    throw new ApiError(0, `cannot reach the server (${err.message})`, null);
  }
  if (!response.ok) {
    let parsed = null;
    try {
      parsed = await response.json();
    } catch {
      parsed = null;
    }
    throw new ApiError(response.status, reasonOf(parsed, response.status), parsed);
  }
  if (raw) return response;
  if (response.status === 204) return null;
  const text = await response.text();
  return text ? JSON.parse(text) : null;
}

export const api = {
  get: (path, opts) => request("GET", path, opts),
  post: (path, body, opts = {}) => request("POST", path, { ...opts, body }),
  put: (path, body, opts = {}) => request("PUT", path, { ...opts, body }),
};

/** Retry a call on network errors and 5xx (not on 4xx: those will not get better). */
export async function withRetry(fn, { attempts = 5, baseMs = 400 } = {}) {
  let last;
  for (let i = 0; i < attempts; i++) {
    try {
      return await fn();
    } catch (err) {
      last = err;
      if (!(err instanceof ApiError) || (err.status !== 0 && err.status < 500)) throw err;
      await new Promise((r) => setTimeout(r, baseMs * 2 ** i));
    }
  }
  throw last;
}

/** Fetch a file with the admin token and save it under `filename` (downloads need the header). */
export async function downloadBlob(path, token, filename) {
  const response = await request("GET", path, { token, raw: true, headers: { Accept: "*/*" } });
  const blob = await response.blob();
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}
