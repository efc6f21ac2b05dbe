// The admin token: kept in sessionStorage (gone when the tab closes), sent as a bearer token.
// A 401 anywhere means the token is wrong or was rotated: forget it and show the login again.

import { ApiError, downloadBlob, request } from "../net/api.js";

const KEY = "steakhouse:admin-token";

export const auth = {
  get token() {
    return sessionStorage.getItem(KEY);
  },
  set(token) {
    sessionStorage.setItem(KEY, token);
  },
  clear() {
    sessionStorage.removeItem(KEY);
  },
};

/** Called on a 401 (set by main.js: back to the login page). */
let onUnauthorized = () => {};
export function setUnauthorizedHandler(fn) {
  onUnauthorized = fn;
}

async function guarded(promise) {
  try {
    return await promise;
  } catch (err) {
    if (err instanceof ApiError && err.status === 401) {
      auth.clear();
      onUnauthorized();
    }
    throw err;
  }
}

/**
 * A trial's admin record with `seed` as the exact decimal string: seeds are 64-bit and a
 * JavaScript number would round them (a replay must name the seed that really ran).
 */
async function trialWithSeed(trialId) {
  const response = await guarded(request("GET", `/api/admin/trials/${encodeURIComponent(trialId)}`, { token: auth.token, raw: true }));
  const text = await response.text();
  const trial = JSON.parse(text);
  // The exact digits are the "seed" value that rounds to the parsed number (planner_params may
  // hold a "seed" of its own).
  const exact = [...text.matchAll(/"seed"\s*:\s*(-?\d+)/g)].map((m) => m[1]).find((d) => Number(d) === trial.seed);
  trial.seed = exact ?? String(trial.seed);
  return trial;
}

export const adminApi = {
  get: (path) => guarded(request("GET", path, { token: auth.token })),
  trial: trialWithSeed,
  put: (path, body) => guarded(request("PUT", path, { token: auth.token, body })),
  post: (path, body) => guarded(request("POST", path, { token: auth.token, body })),
  download: (path, filename) => guarded(downloadBlob(path, auth.token, filename)),
  blob: async (path) => (await guarded(request("GET", path, { token: auth.token, raw: true, headers: { Accept: "*/*" } }))).blob(),
};
