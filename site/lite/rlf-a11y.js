// Accessibility mends for JupyterLab's notebook UI (JupyterLite 0.6.4 / Notebook 7.4), loaded by
// lite/notebooks/index.html (tools/build.py puts it there). Each mend names the axe rule it
// answers; what only JupyterLab can fix is listed in site/src/shell/README.md. The DOM changes
// all the time (cells, outputs, toolbars), so the mends run again after each batch of changes.
(function () {
  "use strict";
  const label = (el, text) => {
    if (!el.getAttribute("aria-label") && !el.getAttribute("aria-labelledby")) el.setAttribute("aria-label", text);
  };

  function mend(root) {
    // skip-link: a tabindex above 0 reorders the whole page (axe "tabindex")
    for (const el of root.querySelectorAll("[tabindex]")) {
      if (Number(el.getAttribute("tabindex")) > 0) el.setAttribute("tabindex", "0");
    }
    // the heading fold button has an icon only (axe "button-name")
    for (const el of root.querySelectorAll(".jp-collapseHeadingButton")) {
      label(el, el.getAttribute("data-heading-collapsed") === "true" ? "Show this section" : "Hide this section");
    }
    // code editors: CodeMirror's role=textbox has no name (axe "aria-input-field-name")
    for (const el of root.querySelectorAll(".cm-content[role='textbox']")) {
      const cell = el.closest(".jp-Cell");
      const kind = cell && cell.classList.contains("jp-MarkdownCell") ? "Markdown" : cell && cell.classList.contains("jp-RawCell") ? "Raw" : "Code";
      label(el, `${kind} cell input`);
    }
    // the notebook logo: a link with an image only (axe "link-name")
    for (const el of root.querySelectorAll("#jp-NotebookLogo a, a#jp-NotebookLogo, .jp-NotebookKernelLogo a")) label(el, "Jupyter: list of files");
    for (const el of root.querySelectorAll("a")) {
      if (!el.textContent.trim() && !el.getAttribute("aria-label") && el.querySelector("svg, img:not([alt])")) label(el, el.title || "Jupyter");
    }
    // figures (matplotlib's image/png outputs) come without alt text (axe "image-alt"): name
    // them after their cell; what they show is in the lesson's text and printed numbers
    for (const el of root.querySelectorAll(".jp-RenderedImage > img:not([alt])")) {
      const cell = el.closest(".jp-Cell");
      const prompt = cell && cell.querySelector(".jp-InputPrompt");
      const n = prompt && /\[(\d+)\]/.exec(prompt.textContent || "");
      el.setAttribute("alt", n ? `Figure drawn by code cell [${n[1]}]` : "Figure drawn by the code cell above");
    }
    // the windowed list: role=list whose children are not list items (axe "aria-required-children")
    for (const el of root.querySelectorAll(".jp-WindowedPanel-viewport[role='list'], .jp-WindowedPanel-viewport[role='feed']")) {
      const ok = [...el.children].every((c) => ["listitem", "article"].includes(c.getAttribute("role")));
      if (!ok) el.removeAttribute("role");
    }
    // the windowed scrollbar's buttons carry list-item ARIA a button may not have (axe "aria-allowed-attr")
    for (const el of root.querySelectorAll(".jp-WindowedPanel-scrollbar button[aria-selected], .jp-WindowedPanel-scrollbar button[aria-posinset]")) {
      el.removeAttribute("aria-selected");
      el.removeAttribute("aria-posinset");
      el.removeAttribute("aria-setsize");
    }
  }

  // Reflow on phones (WCAG 1.4.10): at 390 px the Run menu's keyboard shortcuts were cut off by
  // the screen's edge; a phone has no keyboard to use them, so they go, and no menu is wider
  // than the screen. (Code lines wrap: codeCellConfig.lineWrap in overrides.json.)
  const reflow = document.createElement("style");
  reflow.id = "rlf-reflow";
  reflow.textContent = "@media (max-width: 600px) {"
    + " .lm-Menu .lm-Menu-itemShortcut { display: none; }"
    + " .lm-Menu { max-width: calc(100vw - 8px); }"
    + " .lm-Menu .lm-Menu-itemLabel { white-space: normal; }"
    + " }";
  (document.head || document.documentElement).append(reflow);

  let queued = false;
  const run = () => {
    queued = false;
    try {
      mend(document);
    } catch (err) {
      console.warn("rlf-a11y:", err);
    }
  };
  const start = () => {
    run();
    new MutationObserver(() => {
      if (!queued) {
        queued = true;
        setTimeout(run, 50);
      }
    }).observe(document.body, { subtree: true, childList: true, attributes: true, attributeFilter: ["tabindex", "role", "data-heading-collapsed"] });
  };
  if (document.body) start();
  else document.addEventListener("DOMContentLoaded", start);
})();
