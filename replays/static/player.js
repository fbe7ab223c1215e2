/*
 * Replay player: animates a participant replay in SVG (Pharmacy World's, or another world's,
 * whose view gives each building its colour and each step what is carried in words).
 *
 * One dependency-free script, shared by the exported HTML players (inlined) and the study
 * server (served as a static file, loaded with <script src>; it needs no inline script and
 * sets styles only through the CSSOM, so a strict Content-Security-Policy allows it).
 *
 *   var player = window.ReplayPlayer.mount(element, participantReplay,
 *                                           {speed: 2, captions: true, controls: false});
 *   player.play(); player.pause(); player.restart(); player.setSpeed(4);
 *
 * `participantReplay` is the output of replays.participant_view (format
 * "participant-replay", version 1). Options: `speed` in steps per second (default 2),
 * `captions` (default true) shows the action's caption, `stepCounter` (default true) shows
 * "Step n of N" (which tells the replay's length), `controls` (default false) adds
 * play/pause, restart and speed controls under the picture, `start` (default 0) is the step
 * shown first (the play page shows a live play's latest step this way).
 *
 * The element's `data-state` attribute is "paused", "playing" or "ended". Each step is shown
 * for 1/speed seconds; after the last step has been shown that long the state becomes
 * "ended" and a bubbling `replay-ended` CustomEvent (detail: {steps}) is dispatched.
 * play() after the end starts again from the beginning; restart() always does.
 */
(function (global) {
  "use strict";

  var SVG_NS = "http://www.w3.org/2000/svg";
  var FORMAT = "participant-replay";
  var VERSION = 1;
  var CELL = 64;
  var PAD = 8;
  var TOP = 46;
  var BOTTOM = 58;
  var FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, 'DejaVu Sans', sans-serif";
  // The same palette as agents/world_drawing.py (a test checks that they agree).
  var BUILDING_COLOURS = {
    "House": "#e07a5f",
    "Clinic": "#81b29a",
    "Bank": "#f2cc8f",
    "Doctor's office": "#3d85c6",
    "Pharmacy": "#b07cc6"
  };
  var GROUND = "#f4f1ea";
  var WALL = "#5b5b5b";
  var GRIDLINE = "#d8d2c4";
  var AGENT = "#222222";
  var SPEEDS = [0.5, 1, 2, 4, 8];

  function svgElement(tag, attributes, parent) {
    var node = document.createElementNS(SVG_NS, tag);
    Object.keys(attributes || {}).forEach(function (name) {
      node.setAttribute(name, String(attributes[name]));
    });
    if (parent) { parent.appendChild(node); }
    return node;
  }

  function htmlElement(tag, text, parent) {
    var node = document.createElement(tag);
    if (text !== undefined) { node.textContent = text; }
    if (parent) { parent.appendChild(node); }
    return node;
  }

  function describe(value) {
    try { return JSON.stringify(value); } catch (error) { return String(value); }
  }

  function isCount(value) {
    return typeof value === "number" && Math.floor(value) === value && value >= 0;
  }

  function checkReplay(replay) {
    if (!replay || typeof replay !== "object") {
      throw new TypeError("ReplayPlayer: expected a participant replay object, got " +
                          describe(replay));
    }
    if (replay.format !== FORMAT || replay.version !== VERSION) {
      throw new TypeError("ReplayPlayer: expected format " + describe(FORMAT) + " version " +
                          VERSION + ", got " + describe(replay.format) + " version " +
                          describe(replay.version));
    }
    var map = replay.map;
    if (!map || !isCount(map.width) || !isCount(map.height) || !Array.isArray(map.walls) ||
        !Array.isArray(map.buildings)) {
      throw new TypeError("ReplayPlayer: map must have width, height, walls and buildings, got " +
                          describe(map));
    }
    if (!Array.isArray(replay.steps) || replay.steps.length === 0) {
      throw new TypeError("ReplayPlayer: steps must be a non-empty array, got " +
                          describe(replay.steps));
    }
    replay.steps.forEach(function (step, index) {
      if (!step || !isCount(step.x) || !isCount(step.y) || !step.inventory) {
        throw new TypeError("ReplayPlayer: step " + index + " needs x, y and inventory, got " +
                            describe(step));
      }
    });
  }

  function checkSpeed(speed) {
    if (typeof speed !== "number" || !isFinite(speed) || speed <= 0) {
      throw new RangeError("ReplayPlayer: speed must be a positive number of steps per " +
                           "second, got " + describe(speed));
    }
    return speed;
  }

  function inventoryText(inventory, carrying) {
    if (typeof carrying === "string") { return carrying; }
    var held = [];
    if (inventory.money) { held.push("money"); }
    if (inventory.prescription) { held.push("prescription"); }
    if (inventory.drug) { held.push(inventory.drug + " drugs"); }
    return held.length ? held.join(", ") : "nothing";
  }

  function whereText(step) {
    return step.inside ? "inside the " + step.inside : "outside at (" + step.x + ", " + step.y + ")";
  }

  function nameLines(name) {
    var space = name.lastIndexOf(" ");
    return name.length > 9 && space > 0 ? [name.slice(0, space), name.slice(space + 1)] : [name];
  }

  function drawMap(svg, map) {
    var left = PAD;
    var top = TOP;
    svgElement("rect", {x: left, y: top, width: map.width * CELL, height: map.height * CELL,
                        fill: GROUND, stroke: GRIDLINE}, svg);
    var grid = svgElement("g", {stroke: GRIDLINE, "stroke-width": 1}, svg);
    for (var x = 0; x <= map.width; x += 1) {
      svgElement("line", {x1: left + x * CELL, y1: top, x2: left + x * CELL,
                          y2: top + map.height * CELL}, grid);
    }
    for (var y = 0; y <= map.height; y += 1) {
      svgElement("line", {x1: left, y1: top + y * CELL, x2: left + map.width * CELL,
                          y2: top + y * CELL}, grid);
    }
    map.walls.forEach(function (cell) {
      svgElement("rect", {x: left + cell[0] * CELL, y: top + cell[1] * CELL, width: CELL,
                          height: CELL, fill: WALL, "class": "replay-wall"}, svg);
    });
    var outlines = {};
    map.buildings.forEach(function (building) {
      var group = svgElement("g", {"class": "replay-building", "data-name": building.name}, svg);
      outlines[building.name] = svgElement("rect", {
        x: left + building.x * CELL + 3, y: top + building.y * CELL + 3, width: CELL - 6,
        height: CELL - 6, rx: 4,
        fill: building.colour || BUILDING_COLOURS[building.name] || "#cccccc",
        stroke: "#333333", "stroke-width": 1.2
      }, group);
      var lines = nameLines(building.name);
      var label = svgElement("text", {
        x: left + (building.x + 0.5) * CELL, "text-anchor": "middle", "font-family": FONT,
        "font-size": 10.5, "font-weight": "bold", fill: "#1b1b1b"
      }, group);
      lines.forEach(function (line, i) {
        var tspan = svgElement("tspan", {
          x: left + (building.x + 0.5) * CELL,
          y: top + (building.y + 0.42) * CELL + 4 + (i - (lines.length - 1) / 2) * 12
        }, label);
        tspan.textContent = line;
      });
    });
    return outlines;
  }

  function buildControls(container, player, speed) {
    var bar = htmlElement("div", undefined, container);
    bar.className = "replay-controls";
    bar.style.display = "flex";
    bar.style.gap = "0.5em";
    bar.style.alignItems = "center";
    bar.style.marginTop = "0.4em";
    bar.style.fontFamily = FONT;
    var toggle = htmlElement("button", "Play", bar);
    toggle.type = "button";
    toggle.setAttribute("data-control", "toggle");
    toggle.addEventListener("click", function () {
      if (player.state() === "playing") { player.pause(); } else { player.play(); }
    });
    var restart = htmlElement("button", "Restart", bar);
    restart.type = "button";
    restart.setAttribute("data-control", "restart");
    restart.addEventListener("click", function () { player.restart(); });
    var label = htmlElement("label", "Speed ", bar);
    var select = htmlElement("select", undefined, label);
    select.setAttribute("data-control", "speed");
    var speeds = SPEEDS.indexOf(speed) < 0 ? SPEEDS.concat([speed]).sort(function (a, b) {
      return a - b;
    }) : SPEEDS;
    speeds.forEach(function (value) {
      var option = htmlElement("option", value + " steps/s", select);
      option.value = String(value);
    });
    select.value = String(speed);
    select.addEventListener("change", function () { player.setSpeed(Number(select.value)); });
    return {
      update: function (state, currentSpeed) {
        toggle.textContent = state === "playing" ? "Pause" : (state === "ended" ? "Play again" : "Play");
        if (select.value !== String(currentSpeed)) {
          var known = Array.prototype.some.call(select.options, function (option) {
            return option.value === String(currentSpeed);
          });
          if (!known) {
            var option = htmlElement("option", currentSpeed + " steps/s", select);
            option.value = String(currentSpeed);
          }
          select.value = String(currentSpeed);
        }
      }
    };
  }

  function mount(element, replay, options) {
    if (!element || element.nodeType !== 1) {
      throw new TypeError("ReplayPlayer.mount: expected a DOM element, got " + describe(element));
    }
    checkReplay(replay);
    options = options || {};
    var speed = checkSpeed(options.speed === undefined ? 2 : options.speed);
    var captions = options.captions === undefined ? true : Boolean(options.captions);
    var stepCounter = options.stepCounter === undefined ? true : Boolean(options.stepCounter);
    var map = replay.map;
    var steps = replay.steps;
    var last = steps.length - 1;
    var width = map.width * CELL + 2 * PAD;
    var height = TOP + map.height * CELL + BOTTOM;

    while (element.firstChild) { element.removeChild(element.firstChild); }
    var container = htmlElement("div", undefined, element);
    container.className = "replay-player";
    container.style.maxWidth = width + "px";
    var svg = svgElement("svg", {viewBox: "0 0 " + width + " " + height, width: "100%",
                                 role: "img", "class": "replay-replay"}, container);
    svgElement("rect", {x: 0, y: 0, width: width, height: height, fill: "#ffffff"}, svg);
    var outlines = drawMap(svg, map);
    var caption = svgElement("text", {x: PAD + 2, y: TOP - 16, "font-family": FONT,
                                      "font-size": 17, "font-weight": "bold", fill: "#1b1b1b",
                                      "class": "replay-caption"}, svg);
    var counter = svgElement("text", {x: width - PAD - 2, y: TOP - 16, "text-anchor": "end",
                                      "font-family": FONT, "font-size": 12, fill: "#555555",
                                      "class": "replay-step"}, svg);
    var where = svgElement("text", {x: PAD + 2, y: TOP + map.height * CELL + 22,
                                    "font-family": FONT, "font-size": 13, fill: "#1b1b1b",
                                    "class": "replay-where"}, svg);
    var carrying = svgElement("text", {x: PAD + 2, y: TOP + map.height * CELL + 44,
                                       "font-family": FONT, "font-size": 13, fill: "#1b1b1b",
                                       "class": "replay-inventory"}, svg);
    var agent = svgElement("circle", {cx: 0, cy: 0, r: CELL * 0.28, fill: AGENT,
                                      stroke: "#ffffff", "stroke-width": 2.5,
                                      "class": "replay-agent"}, svg);

    var doors = {};
    map.buildings.forEach(function (building) { doors[building.x + "," + building.y] = true; });
    var index = 0;
    var timer = null;
    var state = "paused";
    var controls = null;

    function render(i) {
      var step = steps[i];
      // On a building's cell the agent moves to a corner, so the name stays legible: small
      // in the lower right when inside, larger in the lower left at the door (as in
      // agents/world_drawing.py).
      var spot = step.inside ? [0.77, 0.77, 0.15] :
        (doors[step.x + "," + step.y] ? [0.26, 0.74, 0.2] : [0.5, 0.5, 0.28]);
      agent.setAttribute("cx", String(PAD + (step.x + spot[0]) * CELL));
      agent.setAttribute("cy", String(TOP + (step.y + spot[1]) * CELL));
      agent.setAttribute("r", String(CELL * spot[2]));
      Object.keys(outlines).forEach(function (name) {
        outlines[name].setAttribute("stroke-width", name === step.inside ? "4" : "1.2");
      });
      var text = captions && step.caption ? step.caption : "";
      caption.textContent = text;
      counter.textContent = stepCounter ? "Step " + i + " of " + last : "";
      where.textContent = "Where: " + whereText(step);
      carrying.textContent = "Carrying: " + inventoryText(step.inventory, step.carrying);
      svg.setAttribute("aria-label", (text ? text + ". " : "") + "Agent " + whereText(step) +
                       ", carrying " + inventoryText(step.inventory, step.carrying) + ".");
      element.setAttribute("data-step", String(i));
    }

    function setState(next) {
      state = next;
      element.setAttribute("data-state", next);
      if (controls) { controls.update(state, speed); }
    }

    function stopTimer() {
      if (timer !== null) { clearTimeout(timer); timer = null; }
    }

    function schedule() {
      timer = setTimeout(tick, 1000 / speed);
    }

    function tick() {
      timer = null;
      if (index < last) {
        index += 1;
        render(index);
        schedule();
        return;
      }
      setState("ended");
      element.dispatchEvent(new CustomEvent("replay-ended", {bubbles: true,
                                                             detail: {steps: last}}));
    }

    var player = {
      play: function () {
        if (state === "playing") { return; }
        if (state === "ended") { index = 0; render(0); }
        setState("playing");
        schedule();
      },
      pause: function () {
        if (state !== "playing") { return; }
        stopTimer();
        setState("paused");
      },
      restart: function () {
        stopTimer();
        index = 0;
        render(0);
        setState("playing");
        schedule();
      },
      setSpeed: function (value) {
        speed = checkSpeed(value);
        if (state === "playing") { stopTimer(); schedule(); }
        if (controls) { controls.update(state, speed); }
      },
      state: function () { return state; },
      step: function () { return index; },
      destroy: function () {
        stopTimer();
        while (element.firstChild) { element.removeChild(element.firstChild); }
        element.removeAttribute("data-state");
        element.removeAttribute("data-step");
      }
    };
    if (options.controls) { controls = buildControls(container, player, speed); }
    if (options.start !== undefined) {
      if (!isCount(options.start) || options.start > last) {
        throw new RangeError("ReplayPlayer: start must be a step from 0 to " + last + ", got " +
                             describe(options.start));
      }
      index = options.start;
    }
    render(index);
    setState("paused");
    return player;
  }

  global.ReplayPlayer = {mount: mount, format: FORMAT, version: VERSION};
}(window));
