// The play page: the player runs the errand with the keyboard or the touch buttons. Every
// step goes to the server, which applies the world's rules and answers with the new state
// and a caption; the page only draws what the server says (with the replay player's
// drawing). Steps are sent one at a time, in order, each with its number, so a retried
// request is stored once. Each step is shown at least the design's min_step_seconds (the
// least time between two steps that the server accepts: a person's pace, see
// default_study.toml) before the next one is sent; keys pressed meanwhile wait their turn,
// so a person playing here is never refused for speed. Should the server still find a step
// too soon (after a reload, say), the page waits as long as it says and sends it again.
"use strict";
(function () {
  const main = document.getElementById("main");
  if (!main || main.dataset.phase !== "play") { return; }
  const csrf = document.querySelector('meta[name="csrf-token"]').content;
  const stage = document.getElementById("play-stage");
  const captionBox = document.getElementById("play-caption");
  const errorBox = document.getElementById("error");
  const actionsBox = document.getElementById("building-actions");
  const enter = document.getElementById("enter");
  const KEYS = {ArrowUp: "Move north", ArrowDown: "Move south", ArrowRight: "Move east",
                ArrowLeft: "Move west"};
  const MAX_QUEUED = 20;
  const MAX_TOO_SOON = 10;
  let map = null;
  let playId = null;
  let frames = [];
  let state = null;
  let steps = 0;
  let ended = null;
  let queue = [];
  let sending = false;
  let minStepMs = 0;
  let shownAt = 0;  // when the latest step was drawn (performance.now())

  function showError(message) {
    errorBox.textContent = message;
    errorBox.hidden = !message;
  }

  async function call(method, path, body) {
    const response = await fetch(path, {
      method: method,
      credentials: "same-origin",
      headers: body === undefined ? {"X-CSRF-Token": csrf} :
        {"Content-Type": "application/json", "X-CSRF-Token": csrf},
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const payload = await response.json().catch(() => ({}));
    if (!response.ok) {
      const error = new Error(payload.error || ("HTTP " + response.status));
      error.status = response.status;
      error.retryAfter = payload.retry_after;
      throw error;
    }
    return payload;
  }

  function frame(view, caption) {
    return {x: view.x, y: view.y, inside: view.inside, inventory: view.inventory,
            caption: caption};
  }

  function draw() {
    window.ReplayPlayer.mount(stage, {format: "participant-replay", version: 1, map: map,
                                      steps: frames}, {captions: true, start: frames.length - 1});
    const caption = frames[frames.length - 1].caption;
    captionBox.textContent = caption || "At home with nothing. Off you go!";
    enter.dataset.action = state.inside ? "Go outside" : "Go inside";
    enter.textContent = state.inside ? "Go outside" : "Go inside";
    while (actionsBox.firstChild) { actionsBox.removeChild(actionsBox.firstChild); }
    state.available.filter((label) => !label.startsWith("Go ") && !label.startsWith("Move "))
      .forEach((label, i) => {
        const button = document.createElement("button");
        button.type = "button";
        button.dataset.action = label;
        button.textContent = (i + 1) + ". " + label;
        actionsBox.appendChild(button);
      });
    main.dataset.steps = String(steps);
    main.dataset.inside = state.inside || "";
    if (ended) { finish(); }
  }

  function finish() {
    queue = [];
    main.dataset.ended = ended;
    for (const button of document.querySelectorAll(".play-controls button")) {
      button.disabled = true;
    }
    const words = {home: "You are home with the drugs. Well done!",
                   step_limit: "That is the most steps a play may have.",
                   gave_up: "You stopped playing."};
    document.getElementById("play-result").textContent = words[ended] || "";
    document.getElementById("play-done").hidden = false;
    document.getElementById("continue").focus();
  }

  function buildingActions() {
    return state.available.filter((label) => !label.startsWith("Go ") && !label.startsWith("Move "));
  }

  // A key pressed while earlier steps are still on their way is resolved when its turn
  // comes, against the state the server has answered by then: Enter goes inside or
  // outside, a number picks from the actions of the building the player will be in.
  function resolve(intent) {
    if (intent.enter) { return state.inside ? "Go outside" : "Go inside"; }
    if (intent.number) { return buildingActions()[intent.number - 1] || null; }
    return intent.label;
  }

  function pause(ms) {
    return new Promise((resolve) => setTimeout(resolve, ms));
  }

  // The latest step stays on screen for minStepMs before the next one is sent.
  async function paced() {
    const wait = shownAt + minStepMs - performance.now();
    if (wait > 0) { await pause(wait); }
  }

  function act(intent) {
    if (!playId || ended || queue.length >= MAX_QUEUED) { return; }
    queue.push(typeof intent === "string" ? {label: intent} : intent);
    pump();
  }

  async function pump() {
    while (!sending && queue.length && resolve(queue[0]) === null) { queue.shift(); }
    if (sending || !queue.length) { return; }
    sending = true;
    const label = resolve(queue[0]);
    const number = steps + 1;
    let result = null;
    let tooSoon = 0;
    await paced();
    for (let attempt = 0; attempt < 6 && result === null; attempt += 1) {
      try {
        result = await call("POST", "/api/plays/" + encodeURIComponent(playId) + "/steps",
                            {step: number, action: label});
      } catch (error) {
        if (error.status === 429 && tooSoon < MAX_TOO_SOON) {  // sooner than a person acts:
          tooSoon += 1;                                         // nothing stored, wait
          attempt -= 1;
          await pause(1000 * (Number(error.retryAfter) || minStepMs / 1000 || 0.2));
          continue;
        }
        if (error.status) {  // refused: nothing was stored; show why and resynchronise
          queue = [];
          showError(error.message);
          sending = false;
          await load();
          return;
        }
        await new Promise((resolve) => setTimeout(resolve, 300 * (attempt + 1)));
      }
    }
    sending = false;
    if (result === null) {
      queue = [];
      showError("The server cannot be reached; your last step was not saved. Try again.");
      return;
    }
    queue.shift();
    showError("");
    steps = result.step;
    state = result.state;
    ended = result.ended;
    frames.push(frame(result.state, result.caption));
    draw();
    shownAt = performance.now();
    pump();
  }

  document.addEventListener("keydown", (event) => {
    if (event.altKey || event.ctrlKey || event.metaKey) { return; }
    const onButton = document.activeElement && document.activeElement.tagName === "BUTTON";
    let intent = null;
    if (KEYS[event.key]) {
      intent = {label: KEYS[event.key]};
    } else if (event.key === "Enter" && !onButton && state) {
      intent = {enter: true};
    } else if (/^[1-9]$/.test(event.key) && state) {
      intent = {number: Number(event.key)};
    }
    if (intent) {
      event.preventDefault();
      act(intent);
    }
  });

  document.querySelector(".play-controls").addEventListener("click", (event) => {
    const button = event.target.closest("button[data-action]");
    if (button) { act(button.id === "enter" ? {enter: true} : button.dataset.action); }
  });

  document.getElementById("give-up").addEventListener("click", async () => {
    if (!playId || ended) { return; }
    try {
      const result = await call("POST", "/api/plays/" + encodeURIComponent(playId) + "/give-up");
      ended = result.ended;
      queue = [];
      draw();
    } catch (error) {
      showError("Could not save that you stopped: " + error.message);
    }
  });

  async function load() {
    const view = await call("GET", "/api/play");
    if (!view.play) { throw new Error("no play has been started for this session"); }
    map = view.map;
    playId = view.play;
    steps = view.steps;
    state = view.state;
    ended = view.ended;
    frames = view.frames.map((f) => frame(f, f.caption));
    minStepMs = 1000 * (view.min_step_seconds || 0);
    draw();
    shownAt = performance.now();
    main.dataset.ready = "true";
  }

  load().catch((error) => showError(error.message));
})();
