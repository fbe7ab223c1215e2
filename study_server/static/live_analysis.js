// Keeps the researcher's live report current: re-reads its content every few seconds.
"use strict";
(function () {
  const container = document.getElementById("live-analysis");
  if (!container) { return; }
  async function update() {
    const response = await fetch(container.dataset.source, {credentials: "same-origin"});
    if (!response.ok) { return; }
    container.innerHTML = await response.text();
  }
  const seconds = Number(container.dataset.refreshSeconds) || 10;
  window.setInterval(() => { update().catch(() => {}); }, 1000 * seconds);
})();
