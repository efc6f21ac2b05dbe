// The participant's session: who they are (recruitment ids from the link), their bearer token,
// and the study's progress. The token is kept in sessionStorage so a reload does not enter again;
// if it is gone or refused, entering with the same recruitment ids resumes the same participant.

import { ApiError, api, withRetry } from "../net/api.js";

// Query parameters that identify a participant (the first present one is what resumes them).
const ID_KEYS = ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID", "participant", "workerId", "assignmentId", "hitId"];
const KEY_PATTERN = /^[A-Za-z][A-Za-z0-9_]{0,63}$/;

export function studySlug() {
  const match = location.pathname.match(/\/study\/([^/]+)/);
  return match ? decodeURIComponent(match[1]) : null;
}

// The ids the server resumes a participant by (server/services/enrollment.py IDENTITY_KEYS).
const IDENTITY_KEYS = ["PROLIFIC_PID", "participant"];

/**
 * Recruitment ids from the link. Without an identifying one, a random `participant` id is made
 * and written into the address bar, so a reload (or a bookmarked link) resumes the same session.
 */
export function externalIds() {
  const params = new URLSearchParams(location.search);
  const ids = {};
  for (const [k, v] of params) {
    if (KEY_PATTERN.test(k) && v.trim() && (ID_KEYS.includes(k) || k === k.toUpperCase())) ids[k] = v.trim().slice(0, 128);
  }
  if (!IDENTITY_KEYS.some((k) => ids[k])) {
    const id = `p_${crypto.getRandomValues(new Uint32Array(2)).join("")}`;
    params.set("participant", id);
    history.replaceState(null, "", `${location.pathname}?${params}`);
    ids.participant = id;
  }
  return ids;
}

export class Session {
  constructor(slug, ids) {
    this.slug = slug;
    this.ids = ids;
    this.storageKey = `steakhouse:${slug}:${JSON.stringify(ids)}`;
    const saved = JSON.parse(sessionStorage.getItem(this.storageKey) ?? "null");
    this.participantId = saved?.participant_id ?? null;
    this.token = saved?.token ?? null;
  }

  async enter() {
    return this.adopt(await withRetry(() => api.post(`/api/studies/${encodeURIComponent(this.slug)}/participants`, { external_ids: this.ids })));
  }

  /** Keep an entry (from the entry route, or from a passed browser check). */
  adopt(entry) {
    this.participantId = entry.participant_id;
    this.token = entry.token;
    sessionStorage.setItem(this.storageKey, JSON.stringify({ participant_id: this.participantId, token: this.token }));
    return entry;
  }

  /** Progress from the server; enters (or re-enters) first when there is no usable token. */
  async progress() {
    if (!this.token) await this.enter();
    try {
      return await withRetry(() => api.get(`/api/participants/${this.participantId}`, { token: this.token }));
    } catch (err) {
      if (err instanceof ApiError && (err.status === 401 || err.status === 403)) {
        await this.enter();
        return withRetry(() => api.get(`/api/participants/${this.participantId}`, { token: this.token }));
      }
      throw err;
    }
  }

  consent() {
    return withRetry(() => api.post(`/api/participants/${this.participantId}/consent`, {}, { token: this.token }));
  }

  trial(trialId) {
    return withRetry(() => api.get(`/api/trials/${trialId}`, { token: this.token }));
  }

  submitAnswers(trialId, answers) {
    return withRetry(() => api.post(`/api/trials/${trialId}/questionnaire`, { answers }, { token: this.token }));
  }
}
