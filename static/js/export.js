// Export buttons of the behaviour net page: the drawing as PNG (cy.png), SVG
// (svg_export.js, from the drawn graph) and cytoscape's own JSON (cy.json), each
// downloaded as a file named after the tick shown. The cytoscape instance belongs to
// network.js; it is looked up when a button is pressed (window.dbnGraph, which the page
// module publishes, else the one cytoscape registers on its container).

import { networkSvg } from "./svg_export.js";

const message = document.getElementById("export-message");

function instance() {
  if (window.dbnGraph) return window.dbnGraph;
  const container = document.getElementById("graph");
  return container && container._cyreg ? container._cyreg.cy : null;
}

function filename(extension) {
  const tick = (document.getElementById("tick-number") || {}).textContent || "";
  const suffix = /^\d+$/.test(tick.trim()) ? `-tick-${tick.trim()}` : "";
  return `dbn-network${suffix}.${extension}`;
}

function download(blob, name) {
  const url = URL.createObjectURL(blob);
  const link = document.createElement("a");
  link.href = url;
  link.download = name;
  document.body.appendChild(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
  message.textContent = `saved ${name}`;
}

const EXPORTS = {
  "export-png": (cy) => [cy.png({ full: true, bg: "#ffffff", scale: 2, output: "blob" }), "png"],
  "export-svg": (cy) => {
    const text = networkSvg(cy);
    return [new Blob([text], { type: "image/svg+xml" }), "svg"];
  },
  "export-json": (cy) => {
    const text = JSON.stringify(cy.json(), null, 2);
    return [new Blob([text], { type: "application/json" }), "json"];
  },
};

for (const [id, make] of Object.entries(EXPORTS)) {
  const button = document.getElementById(id);
  if (!button) continue;
  button.addEventListener("click", () => {
    const cy = instance();
    if (!cy) {
      message.textContent = "the network is not drawn yet";
      return;
    }
    try {
      const [blob, extension] = make(cy);
      download(blob, filename(extension));
    } catch (err) {
      message.textContent = `export failed: ${err.message}`;
    }
  });
}
