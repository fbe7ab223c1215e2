// Keeps the researcher's Table 1 live: re-reads the counts every five seconds.
"use strict";
(function () {
  async function update() {
    const response = await fetch("/researcher/table1.json", {credentials: "same-origin"});
    if (!response.ok) { return; }
    const table = await response.json();
    for (const cell of document.querySelectorAll("#table1 td[data-agent]")) {
      const row = table.counts[cell.dataset.agent] || {};
      cell.textContent = String(row[cell.dataset.condition] || 0);
    }
  }
  window.setInterval(() => { update().catch(() => {}); }, 5000);
})();
