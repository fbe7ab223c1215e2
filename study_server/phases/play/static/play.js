// The play page: the player runs the errand with the keyboard or the touch buttons. Every
// step goes to the server, which applies the world's rules and answers with the new state
// and a caption; the page only draws what the server says (with the replay player's
// drawing), and knows no world: the places, their colours, what is carried and the labels
// of the moves, of going inside and outside and of the actions available all come from the
// server (GET /api/play), whatever world the study's design names. Steps are sent one at a time, in order, each with its number, so a retried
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
  const pad = document.getElementById("pad");
  const enter = document.getElementById("enter");
  // An arrow key is the world's move with that step on the grid (y grows southwards).
  const DIRECTIONS = {"0,-1": ["ArrowUp", "north", "\u2191"], "0,1": ["ArrowDown", "south", "\u2193"],
                      "1,0": ["ArrowRight", "east", "\u2192"], "-1,0": ["ArrowLeft", "west", "\u2190"]};
  let keys = {};
  let controls = null;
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
            carrying: view.carrying, caption: caption};
  }

  // The walking pad: one button per move of the world, the arrows where their steps point.
  function buildPad() {
    keys = {};
    for (const button of pad.querySelectorAll("button.move")) { pad.removeChild(button); }
    controls.moves.forEach((move) => {
      const direction = DIRECTIONS[move.step.join(",")];
      const button = document.createElement("button");
      button.type = "button";
      button.className = "move";
      button.dataset.action = move.label;
      button.setAttribute("aria-label", move.label);
      if (direction) {
        keys[direction[0]] = move.label;
        button.dataset.direction = direction[1];
        button.textContent = direction[2];
      } else {
        button.textContent = move.label;
      }
      pad.appendChild(button);
    });
  }

  function doorLabel() {
    return state.inside ? controls.exit : controls.enter;
  }

  function isWalking(label) {
    return label === controls.enter || label === controls.exit ||
      controls.moves.some((move) => move.label === label);
  }

  function draw() {
    window.ReplayPlayer.mount(stage, {format: "participant-replay", version: 1, map: map,
                                      steps: frames}, {captions: true, start: frames.length - 1});
    const caption = frames[frames.length - 1].caption;
    captionBox.textContent = caption || ((state.inside ? "Inside the " + state.inside : "Outside") +
      ", carrying " + state.carrying + ". Off you go!");
    enter.dataset.action = doorLabel() || "";
    enter.textContent = doorLabel() || "";
    enter.hidden = !doorLabel();
    while (actionsBox.firstChild) { actionsBox.removeChild(actionsBox.firstChild); }
    buildingActions().forEach((label, i) => {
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
    const words = {home: "You have done the errand. Well done!",
                   step_limit: "That is the most steps a play may have.",
                   gave_up: "You stopped playing."};
    document.getElementById("play-result").textContent = words[ended] || "";
    document.getElementById("play-done").hidden = false;
    document.getElementById("continue").focus();
  }

  function buildingActions() {
    return state.available.filter((label) => !isWalking(label));
  }

  // A key pressed while earlier steps are still on their way is resolved when its turn
  // comes, against the state the server has answered by then: Enter goes inside or
  // outside, a number picks from the actions of the building the player will be in.
  function resolve(intent) {
    if (intent.enter) { return doorLabel() || null; }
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
    if (keys[event.key]) {
      intent = {label: keys[event.key]};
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
    if (controls === null) {
      controls = view.controls;
      buildPad();
    }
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
