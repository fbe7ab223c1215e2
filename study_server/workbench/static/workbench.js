// The workbench's pages: every form sends one JSON edit naming the version it was made on;
// the answer is the new version (the page reloads to show it) or a refusal, shown as is.
"use strict";
(function () {
  const body = document.body;
  const csrf = document.querySelector('meta[name="csrf-token"]').content;
  const project = body.dataset.project;
  const base = () => Number(body.dataset.version);
  const message = document.getElementById("message");
  const root = "/researcher/workbench";

  function say(text, kind) {
    message.textContent = text;
    message.className = "message " + (kind || "");
    message.hidden = !text;
  }

  async function send(url, payload, isForm) {
    const options = {method: "POST", credentials: "same-origin",
                     headers: {"X-CSRF-Token": csrf}};
    if (isForm) {
      options.body = payload;
    } else {
      options.headers["Content-Type"] = "application/json";
      options.body = JSON.stringify(payload);
    }
    const response = await fetch(url, options);
    let data = {};
    try { data = await response.json(); } catch (error) {
      data = {error: response.status === 413 ? "the upload is too large; expected at most " +
        (document.getElementById("upload") || body).dataset.limit + " bytes" :
        response.statusText};
    }
    if (!response.ok) {
      const problem = new Error(data.error || ("HTTP " + response.status));
      problem.line = data.line;
      problem.status = response.status;
      throw problem;
    }
    return data;
  }

  // While an upload or edit is learnt, the server says its stage: shown under the message.
  function follow() {
    const bar = document.createElement("progress");
    bar.max = 1;
    bar.value = 0;
    bar.id = "work-progress";
    message.appendChild(document.createTextNode(" "));
    message.appendChild(bar);
    const timer = window.setInterval(async function () {
      const response = await fetch(root + "/api/p/" + project + "/progress",
                                   {credentials: "same-origin"});
      if (!response.ok) { return; }
      const step = await response.json();
      if (!step.running) { return; }
      bar.value = step.fraction;
      message.firstChild.textContent = "Working: " + step.label + " (" +
        Math.round(100 * step.fraction) + "%, " + Math.round(step.seconds) + " s)";
    }, 500);
    return function () { window.clearInterval(timer); };
  }

  function latest(note) {
    if (note) { sessionStorage.setItem("workbench-note", note); }
    window.location.assign(window.location.pathname);
  }

  function editOf(form, submitter) {
    const data = new FormData(form);
    const pressed = submitter ? submitter.name : "";
    const op = form.dataset.op;
    const edit = {op: op};
    if (op === "rename") { edit.event = data.get("event"); edit.name = data.get("name"); }
    if (op === "merge") { edit.events = data.getAll("events"); }
    if (op === "split") {
      edit.event = data.get("event");
      edit.sentences = data.getAll("sentences").flatMap(function (ids) {
        return ids.split(",");
      });
      edit.name = data.get("name");
    }
    if (op === "move") { edit.sentence = data.get("sentence"); edit.to = data.get("to"); }
    if (op === "discard") { edit.event = data.get("event"); }
    if (op === "stories") {
      edit.text = data.get("text"); edit.format = data.get("format");
      edit.source = data.get("source");
    }
    if (op === "restore") { edit.version = Number(data.get("version")); }
    if (op === "thresholds") {
      edit.values = {};
      for (const input of form.querySelectorAll("input[type=number]:not([disabled])")) {
        edit.values[input.name] = Number(input.value);
      }
      for (const select of form.querySelectorAll("select:not([disabled])")) {
        edit.values[select.name] = select.value;
      }
    }
    if (op === "map") {
      edit.event = data.get("event");
      edit.actions = pressed === "none" ? [] : pressed === "proposal" ? null :
        data.getAll("actions");
    }
    return edit;
  }

  function showLine(form, line) {
    const area = form.querySelector("textarea");
    if (!area || !line) { return; }
    const lines = area.value.split("\n");
    const start = lines.slice(0, line - 1).join("\n").length + (line > 1 ? 1 : 0);
    area.focus();
    area.setSelectionRange(start, start + (lines[line - 1] || "").length);
  }

  const actions = {
    async create(form) {
      const data = new FormData(form);
      const made = await send(root + "/api/projects", {name: data.get("name"),
                                                       world: data.get("world")});
      window.location.assign(root + "/p/" + made.id + "/stories");
    },
    async edit(form, submitter) {
      const stop = follow();
      const done = await send(root + "/api/p/" + project + "/edit",
                              {base: base(), edit: editOf(form, submitter)}).finally(stop);
      latest("Saved version " + done.version + ": " + done.summary +
             (done.note ? " (" + done.note + ")" : ""));
    },
    async upload(form) {
      const data = new FormData(form);
      data.append("base", String(base()));
      const stop = follow();
      const done = await send(root + "/api/p/" + project + "/upload", data,
                              true).finally(stop);
      latest("Saved version " + done.version + ": " + done.summary +
             (done.note ? " (" + done.note + ")" : ""));
    },
    async train(form) {
      const data = new FormData(form);
      await send(root + "/api/p/" + project + "/train",
                 {version: base(), episodes: Number(data.get("episodes")),
                  seed: Number(data.get("seed")), options: data.getAll("option")});
      latest("Training started in the background");
    },
    async publish(form) {
      const done = await send(root + "/api/jobs/" + form.dataset.job + "/publish",
                              {name: new FormData(form).get("name")});
      latest("Published " + done.agent + ". Its study design: " + done.design +
             " (serve it with: " + done.serve + ")");
    },
    async compare(form) {
      const data = new FormData(form);
      const response = await fetch(root + "/api/p/" + project + "/compare?old=" +
                                   data.get("old") + "&new=" + data.get("new"),
                                   {credentials: "same-origin"});
      const diff = await response.json();
      const out = document.getElementById("diff");
      out.textContent = response.ok ? (Object.keys(diff).length ?
        JSON.stringify(diff, null, 1) : "No difference.") : diff.error;
      out.hidden = false;
    }
  };

  document.addEventListener("submit", function (event) {
    const form = event.target;
    const action = actions[form.dataset.action];
    if (!action) { return; }
    event.preventDefault();
    const buttons = form.querySelectorAll("button");
    buttons.forEach(function (b) { b.disabled = true; });
    say("Working...", "busy");
    action(form, event.submitter).catch(function (error) {
      say(error.message + (error.line ? " (line " + error.line + ")" : ""), "error");
      showLine(form, error.line);
    }).finally(function () { buttons.forEach(function (b) { b.disabled = false; }); });
  });

  const note = sessionStorage.getItem("workbench-note");
  if (note) { sessionStorage.removeItem("workbench-note"); say(note, "ok"); }

  // Training jobs: follow the running ones until they end.
  for (const row of document.querySelectorAll("#jobs tr[data-job]")) {
    if (row.dataset.status !== "queued" && row.dataset.status !== "running") { continue; }
    const timer = window.setInterval(async function () {
      const response = await fetch(root + "/api/jobs/" + row.dataset.job,
                                   {credentials: "same-origin"});
      if (!response.ok) { return; }
      const job = await response.json();
      row.querySelector("progress").value = job.progress;
      row.querySelector(".message").textContent = job.message;
      row.querySelector(".status").textContent = job.status;
      row.dataset.status = job.status;
      if (job.status === "done" || job.status === "failed") {
        window.clearInterval(timer);
        window.location.reload();
      }
    }, 500);
  }

  // The agent page: each condition's rollout in the replay player.
  for (const holder of document.querySelectorAll(".player[data-replay]")) {
    const replay = JSON.parse(document.getElementById(holder.dataset.replay).textContent);
    if (window.ReplayPlayer) {
      window.ReplayPlayer.mount(holder, replay, {speed: 8, captions: true, controls: true});
    }
  }
})();
