// The comparison page: mounts the two replays, reports each one's end (and how long it
// played) to the server, and sends the answer once the server knows both have ended.
// The page names the comparison only by its opaque token.
"use strict";
(function () {
  const main = document.getElementById("main");
  if (!main || !main.dataset.token) { return; }
  const token = main.dataset.token;
  const csrf = document.querySelector('meta[name="csrf-token"]').content;
  const api = "/api/comparisons/" + encodeURIComponent(token);
  const errorBox = document.getElementById("error");
  const fieldset = document.getElementById("answer");
  const hint = document.getElementById("answer-hint");
  const players = {};
  const started = {};
  const ended = [false, false];
  let stimulus = null;

  function showError(message) {
    errorBox.textContent = message;
    errorBox.hidden = false;
  }

  async function post(path, body) {
    const response = await fetch(api + path, {
      method: "POST",
      credentials: "same-origin",
      headers: {"Content-Type": "application/json", "X-CSRF-Token": csrf},
      body: JSON.stringify(body),
    });
    const payload = await response.json().catch(() => ({}));
    if (!response.ok) { throw new Error(payload.error || ("HTTP " + response.status)); }
    return payload;
  }

  function button(kind, replay) {
    return document.querySelector("button." + kind + '[data-replay="' + replay + '"]');
  }

  function refresh() {
    const both = ended[0] && ended[1];
    fieldset.disabled = !both;
    hint.hidden = both;
    for (const replay of [1, 2]) {
      const status = document.getElementById("status-" + replay);
      const waiting = stimulus.layout === "sequential" && replay === 2 && !ended[0];
      document.getElementById("replay-" + replay).dataset.waiting = String(waiting);
      button("play", replay).disabled = waiting || ended[replay - 1] || started[replay] !== undefined;
      button("again", replay).hidden = !(stimulus.rewatch && ended[replay - 1]);
      status.textContent = ended[replay - 1] ? "Watched to the end." :
        (started[replay] !== undefined ? "Playing..." : (waiting ? "Starts after the first one." : "Not watched yet."));
    }
  }

  function start(replay, fromStart) {
    started[replay] = performance.now();
    if (fromStart) { players[replay].restart(); }
    players[replay].play();
    refresh();
  }

  async function onEnded(replay) {
    if (started[replay] === undefined) { return; }
    const seconds = (performance.now() - started[replay]) / 1000;
    delete started[replay];
    if (ended[replay - 1]) { refresh(); return; }
    try {
      const result = await post("/ended", {replay: replay, watch_seconds: seconds});
      ended[0] = result.ended[0];
      ended[1] = result.ended[1];
    } catch (error) {
      showError("Could not save that the replay ended: " + error.message);
    }
    refresh();
    if (stimulus.layout === "sequential" && replay === 1 && !ended[1]) {
      start(2, false);
    }
  }

  async function answer(choice) {
    fieldset.disabled = true;
    try {
      const result = await post("/answer", {answer: choice});
      window.location.assign(result.next);
    } catch (error) {
      showError("Your answer was not saved: " + error.message);
      refresh();
    }
  }

  async function load() {
    const response = await fetch(api, {credentials: "same-origin"});
    const data = await response.json();
    if (!response.ok) { showError(data.error || "could not load the comparison"); return; }
    stimulus = data.stimulus;
    ended[0] = data.ended[0];
    ended[1] = data.ended[1];
    for (const replay of [1, 2]) {
      const stage = document.getElementById("stage-" + replay);
      players[replay] = window.ReplayPlayer.mount(stage, data.replays[replay - 1],
        {speed: stimulus.speed, captions: stimulus.captions,
         stepCounter: stimulus.step_counter});
      players[replay].pause();
      stage.addEventListener("replay-ended", () => onEnded(replay));
      button("play", replay).addEventListener("click", () => start(replay, true));
      button("again", replay).addEventListener("click", () => start(replay, true));
    }
    for (const choice of document.querySelectorAll("button[data-answer]")) {
      choice.addEventListener("click", () => answer(choice.dataset.answer));
    }
    refresh();
    main.dataset.ready = "true";
  }

  load().catch((error) => showError(error.message));
})();
