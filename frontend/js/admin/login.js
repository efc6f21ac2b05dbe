// Login with the admin token (STEAKHOUSE_ADMIN_TOKEN, or the one printed at first start).

import { ApiError, request } from "../net/api.js";
import { h, mount } from "../ui/dom.js";
import { auth } from "./auth.js";

/** Resolves once a token the server accepts is stored. */
export function showLogin(app, reason = "") {
  return new Promise((resolve) => {
    const input = h("input", { type: "password", id: "admin-token", name: "token", autocomplete: "current-password", required: true, testid: "admin-token" });
    const status = h("p", { class: "message", role: "alert" }, reason);
    const button = h("button", { type: "submit", class: "primary", testid: "admin-login" }, "Log in");
    const form = h(
      "form",
      { class: "card login" },
      h("h1", {}, "Researcher login"),
      h("label", { for: "admin-token" }, "Admin token"),
      input,
      h("p", { class: "muted" }, "Set with STEAKHOUSE_ADMIN_TOKEN, or printed by `steakhouse serve` at its first start."),
      h("div", { class: "actions" }, button),
      status,
    );
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      const token = input.value.trim();
      if (!token) {
        status.textContent = "Enter the admin token.";
        return;
      }
      button.disabled = true;
      status.textContent = "";
      try {
        await request("GET", "/api/admin/studies", { token });
        auth.set(token);
        resolve();
      } catch (err) {
        button.disabled = false;
        status.textContent = err instanceof ApiError && err.status === 401 ? "That token was not accepted." : `Login failed: ${err.message}`;
        input.select();
      }
    });
    mount(app, form);
    input.focus();
  });
}
