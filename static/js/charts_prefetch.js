// Charts page, loaded as a classic script in the head: asks for the history window and
// the runner at once, while the page's modules and uPlot are still loading, so the data
// is on its way before charts.js runs (issue 9, item 7: data on screen ≤ 1 s).
// charts.js takes these responses (or asks again if they failed).
window.dbnChartsPrefetch = {
  last: 3000,
  window: fetch("/api/history/window?last=3000", { headers: { Accept: "application/json" }, credentials: "same-origin" }),
  runner: fetch("/api/runner", { headers: { Accept: "application/json" }, credentials: "same-origin" }),
};
