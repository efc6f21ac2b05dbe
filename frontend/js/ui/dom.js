// Tiny DOM helpers. Text always goes in through textContent, never innerHTML, so study texts
// and server data can never inject markup.

/**
 * Build an element: h("button", {class: "primary", dataset: {testid: "x"}, onclick}, "Label").
 * Attribute values of false/null/undefined are skipped; children may be strings, nodes or arrays.
 */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs ?? {})) {
    if (value === false || value === null || value === undefined) continue;
    if (key === "dataset") {
      for (const [k, v] of Object.entries(value)) el.dataset[k] = String(v);
    } else if (key === "testid") {
      el.dataset.testid = String(value);
    } else if (key.startsWith("on") && typeof value === "function") {
      el.addEventListener(key.slice(2), value);
    } else if (key === "class") {
      el.className = value;
    } else if (key === "style" && typeof value === "object") {
      Object.assign(el.style, value);
    } else if (value === true) {
      el.setAttribute(key, "");
    } else {
      el.setAttribute(key, String(value));
    }
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    if (Array.isArray(child)) append(el, child);
    else el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
}

/** Replace everything inside `root` with `children`. */
export function mount(root, ...children) {
  root.replaceChildren();
  append(root, children);
  return root;
}

/** Paragraphs from a multi-line study text (blank lines separate paragraphs). */
export function paragraphs(text) {
  return String(text ?? "")
    .trim()
    .split(/\n\s*\n/)
    .map((p) => h("p", {}, p.replace(/\s*\n\s*/g, " ")));
}

/**
 * Move keyboard focus to the first element matching `selector` inside root (for keyboard-only
 * use). A page just mounted opens at its top: focusing a control low on a long page (the
 * instructions' Start) must not scroll its heading and text out of view.
 */
export function focusFirst(root, selector = "button, input, textarea, select, [tabindex]") {
  const el = root.querySelector(selector);
  if (el) el.focus({ preventScroll: true });
  window.scrollTo(0, 0);
}
