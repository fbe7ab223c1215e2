// Keeps the researcher's live report current: re-reads its content every ten seconds.
"use strict";
(function () {
  const container = document.getElementById("live-analysis");
  if (!container) { return; }
  async function update() {
    const response = await fetch(container.dataset.source, {credentials: "same-origin"});
    if (!response.ok) { return; }
    container.innerHTML = await response.text();
  }
  window.setInterval(() => { update().catch(() => {}); }, 10000);
})();
