// The drawn behaviour network as an SVG document: every node and link where cytoscape
// drew it, with its colours, line style, arrowhead and label. Labels come from tags, so
// every text is XML-escaped before it is written (nothing is parsed as markup).

const ESCAPES = { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" };

function esc(value) {
  return String(value).replace(/[&<>"']/g, (c) => ESCAPES[c]);
}

function num(value) {
  return Number.isFinite(value) ? value.toFixed(1) : "0";
}

function nodeShape(node) {
  const { x, y } = node.position();
  const w = node.width();
  const h = node.height();
  const fill = esc(node.style("background-color"));
  const stroke = esc(node.style("border-color"));
  const strokeWidth = parseFloat(node.style("border-width")) || 0;
  const paint = `fill="${fill}" stroke="${stroke}" stroke-width="${strokeWidth}"`;
  const shape = node.style("shape");
  if (shape === "ellipse") {
    return `<ellipse cx="${num(x)}" cy="${num(y)}" rx="${num(w / 2)}" ry="${num(h / 2)}" ${paint}/>`;
  }
  const rx = shape.includes("round") ? 6 : 0;
  return `<rect x="${num(x - w / 2)}" y="${num(y - h / 2)}" width="${num(w)}" height="${num(h)}" rx="${rx}" ${paint}/>`;
}

function nodeLabel(node) {
  const label = node.style("label");
  if (!label) return "";
  const { x, y } = node.position();
  const color = esc(node.style("color"));
  const size = parseFloat(node.style("font-size")) || 12;
  return `<text x="${num(x)}" y="${num(y)}" font-size="${size}" fill="${color}" text-anchor="middle" dominant-baseline="middle" font-family="sans-serif">${esc(label)}</text>`;
}

function edgeLine(edge, markers) {
  const s = edge.sourceEndpoint();
  const t = edge.targetEndpoint();
  const color = edge.style("line-color");
  const width = parseFloat(edge.style("width")) || 1;
  const dash = { dashed: ' stroke-dasharray="6 4"', dotted: ' stroke-dasharray="2 3"' };
  const style = dash[edge.style("line-style")] || "";
  let marker = "";
  if (edge.style("target-arrow-shape") !== "none") {
    const id = `arrow-${markers.size}`;
    if (!markers.has(color)) markers.set(color, id);
    marker = ` marker-end="url(#${markers.get(color)})"`;
  }
  return `<line x1="${num(s.x)}" y1="${num(s.y)}" x2="${num(t.x)}" y2="${num(t.y)}" stroke="${esc(color)}" stroke-width="${width}"${style}${marker}/>`;
}

export function networkSvg(cy) {
  const box = cy.elements().boundingBox();
  const pad = 20;
  const markers = new Map();
  const edges = cy.edges(":visible").map((edge) => edgeLine(edge, markers));
  const nodes = cy.nodes(":visible").map((node) => nodeShape(node) + nodeLabel(node));
  const defs = [...markers].map(
    ([color, id]) =>
      `<marker id="${id}" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" markerHeight="8" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="${esc(color)}"/></marker>`,
  );
  const width = num(box.w + 2 * pad);
  const height = num(box.h + 2 * pad);
  return [
    '<?xml version="1.0" encoding="UTF-8"?>',
    `<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${height}" viewBox="${num(box.x1 - pad)} ${num(box.y1 - pad)} ${width} ${height}">`,
    `<rect x="${num(box.x1 - pad)}" y="${num(box.y1 - pad)}" width="${width}" height="${height}" fill="#ffffff"/>`,
    `<defs>${defs.join("")}</defs>`,
    ...edges,
    ...nodes,
    "</svg>",
  ].join("\n");
}
