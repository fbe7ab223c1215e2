// The story-writing page: one sentence per line, with a live count and the design's limits;
// lines can be added, edited, moved and deleted. The draft is saved on the server shortly
// after each change (and when the page is hidden), naming the revision it was made from,
// so a reload or another device shows the same story. A pasted text is split into
// sentences, or refused with a message when a sentence or the story would be too long.
// The rules mirror study_server/phases/writing/validation.py; the server checks them again.
"use strict";
(function () {
  const main = document.getElementById("main");
  if (!main || main.dataset.phase !== "writing") { return; }
  const csrf = document.querySelector('meta[name="csrf-token"]').content;
  const list = document.getElementById("lines");
  const countBox = document.getElementById("count");
  const savedBox = document.getElementById("saved");
  const errorBox = document.getElementById("error");
  const submitButton = document.getElementById("submit");
  const addButton = document.getElementById("add-line");
  const SAVE_DELAY_MS = 600;
  const RETRY_MS = 3000;
  const LINE_BREAKS = /[\n\r\v\f\x1c-\x1e\x85\u2028\u2029]/;
  const CONTROL = /[\u0000-\u0008\u000e-\u001f\u007f-\u009f\u200b-\u200d\u2060\ufeff]|\p{Cs}/gu;
  // A letter that shows (not a Hangul filler or another default-ignorable code point), and a
  // word: letters with their marks, an apostrophe or hyphen kept between two letters
  // (agents/story_learning/sentence_text.py).
  const LETTER = /(?=\p{L})\P{Default_Ignorable_Code_Point}/u;
  const WORD = new RegExp("(?:" + LETTER.source + ")(?:\\p{M}|['\\-\u2019\u2010\u2011](?=" +
                          LETTER.source + ")|" + LETTER.source + ")*", "gu");
  const SENTENCE_END = /[.!?]+["')\]]*\s+(?=["'(\[]?[A-Z0-9])/g;

  let lines = [];
  let limits = null;
  let revision = 0;
  let timer = null;
  let saving = false;
  let dirty = false;
  let submitting = false;

  function showError(message) {
    errorBox.textContent = message;
    errorBox.hidden = !message;
  }

  async function request(method, path, body, keepalive) {
    const response = await fetch(path, {
      method: method,
      credentials: "same-origin",
      keepalive: Boolean(keepalive),
      headers: body ? {"Content-Type": "application/json", "X-CSRF-Token": csrf} : {},
      body: body ? JSON.stringify(body) : undefined,
    });
    const payload = await response.json().catch(() => ({}));
    if (!response.ok) {
      const error = new Error(payload.error || ("HTTP " + response.status));
      error.status = response.status;
      throw error;
    }
    return payload;
  }

  function clean(text) {
    return text.replace(/\t/g, " ").replace(CONTROL, "").normalize("NFC");
  }

  function splitSentences(text) {
    const pieces = [];
    for (const line of text.split(LINE_BREAKS)) {
      let start = 0;
      for (const end of line.matchAll(SENTENCE_END)) {
        const head = " " + line.slice(start, end.index + 1);
        if (limits.abbreviations.some((a) => head.endsWith(" " + a))) { continue; }
        pieces.push(line.slice(start, end.index + end[0].length));
        start = end.index + end[0].length;
      }
      pieces.push(line.slice(start));
    }
    return pieces.map((p) => p.replace(/\s+/g, " ").trim()).filter((p) => p !== "");
  }

  function problemOf(line) {
    if (line === "") { return ""; }
    if (!LETTER.test(line)) { return "Not a sentence: write it in words."; }
    if ((line.match(WORD) || []).length < limits.min_words) {
      return "Not a sentence yet: a sentence has at least " + limits.min_words + " words.";
    }
    if (line.length > limits.max_sentence_chars) {
      return "Too long: at most " + limits.max_sentence_chars + " characters.";
    }
    if (splitSentences(line).length > 1) {
      return "This line holds more than one sentence: put each on its own line.";
    }
    return "";
  }

  // -- drawing ---------------------------------------------------------------------------
  function iconButton(label, text, action, index) {
    const button = document.createElement("button");
    button.type = "button";
    button.className = "secondary";
    button.textContent = text;
    button.setAttribute("aria-label", label + " " + (index + 1));
    button.dataset.action = action;
    return button;
  }

  function render(focusIndex) {
    list.replaceChildren();
    lines.forEach((line, index) => {
      const item = document.createElement("li");
      item.className = "line";
      const input = document.createElement("input");
      input.type = "text";
      input.value = line;
      input.maxLength = limits.max_sentence_chars;
      input.setAttribute("aria-label", "Sentence " + (index + 1));
      input.dataset.index = String(index);
      const chars = document.createElement("span");
      chars.className = "chars";
      const problem = document.createElement("p");
      problem.className = "problem";
      problem.setAttribute("aria-live", "polite");
      const up = iconButton("Move up sentence", "\u2191", "up", index);
      const down = iconButton("Move down sentence", "\u2193", "down", index);
      up.disabled = index === 0;
      down.disabled = index === lines.length - 1;
      item.append(input, chars, up, down, iconButton("Delete sentence", "\u2715", "delete", index),
                  problem);
      list.append(item);
    });
    refresh();
    if (focusIndex !== undefined && list.children[focusIndex]) {
      list.children[focusIndex].querySelector("input").focus();
    }
  }

  function sentences() {
    return lines.map((line) => line.replace(/\s+/g, " ").trim()).filter((line) => line !== "");
  }

  function refresh() {
    let problems = 0;
    lines.forEach((line, index) => {
      const item = list.children[index];
      const problem = problemOf(clean(line).replace(/\s+/g, " ").trim());
      item.querySelector(".chars").textContent = line.length + "/" + limits.max_sentence_chars;
      item.querySelector(".problem").textContent = problem;
      item.querySelector(".problem").hidden = !problem;
      if (problem) { item.dataset.problem = "true"; problems += 1; } else { delete item.dataset.problem; }
    });
    const n = sentences().length;
    const ok = n >= limits.min_sentences && n <= limits.max_sentences && problems === 0;
    let message = n + (n === 1 ? " sentence" : " sentences") + " (between " +
      limits.min_sentences + " and " + limits.max_sentences + ").";
    if (n < limits.min_sentences) {
      message += " Write " + (limits.min_sentences - n) + " more to submit.";
    }
    countBox.textContent = message;
    countBox.dataset.ok = String(ok);
    countBox.dataset.count = String(n);
    submitButton.disabled = !ok || submitting;
    addButton.disabled = lines.length >= limits.max_sentences;
  }

  // -- saving ----------------------------------------------------------------------------
  function changed() {
    dirty = true;
    main.dataset.saved = "false";
    savedBox.textContent = "Saving\u2026";
    clearTimeout(timer);
    timer = setTimeout(save, SAVE_DELAY_MS);
  }

  async function save(keepalive) {
    if (saving || !dirty || submitting) { return; }
    saving = true;
    dirty = false;
    const sent = lines.map(clean);
    try {
      const result = await request("POST", "/api/story/draft",
                                   {lines: sent, revision: revision}, keepalive);
      revision = result.revision;
      showError("");
      if (!dirty) {
        main.dataset.saved = "true";
        savedBox.textContent = "Saved.";
      }
    } catch (error) {
      if (error.status === 409 && error.message.startsWith("not allowed in state")) {
        window.location.reload();  // the study moved on (another window submitted or left)
      } else if (error.status === 409) {
        await load("This story was changed in another window; this is its latest version.");
      } else if (error.status === 400) {
        showError(error.message);
      } else {
        dirty = true;
        savedBox.textContent = "Not saved yet (" + error.message + "); trying again.";
        clearTimeout(timer);
        timer = setTimeout(save, RETRY_MS);
      }
    } finally {
      saving = false;
    }
    if (dirty) { save(); }
  }

  async function load(notice) {
    const story = await request("GET", "/api/story");
    limits = story.limits;
    revision = story.revision;
    lines = story.lines.length ? story.lines.slice() : [""];
    dirty = false;
    render();
    main.dataset.saved = "true";
    savedBox.textContent = notice || (story.revision ? "Your saved story is back." : "");
    main.dataset.ready = "true";
  }

  // -- editing ---------------------------------------------------------------------------
  function insertPieces(index, before, pasted, after) {
    const pieces = splitSentences(clean(before + pasted + after));
    const tooLong = pieces.find((p) => p.length > limits.max_sentence_chars);
    if (tooLong) {
      showError("Not pasted: it has a sentence of " + tooLong.length + " characters, and at " +
                "most " + limits.max_sentence_chars + " are allowed. Split it into simple " +
                "sentences, one per line.");
      return;
    }
    const total = lines.length - 1 + Math.max(pieces.length, 1);
    if (total > limits.max_sentences) {
      showError("Not pasted: it would make " + total + " lines, and at most " +
                limits.max_sentences + " are allowed.");
      return;
    }
    showError("");
    lines.splice(index, 1, ...(pieces.length ? pieces : [""]));
    render(index + Math.max(pieces.length, 1) - 1);
    changed();
  }

  list.addEventListener("input", (event) => {
    const index = Number(event.target.dataset.index);
    lines[index] = event.target.value;
    refresh();
    changed();
  });

  list.addEventListener("paste", (event) => {
    const input = event.target;
    if (input.tagName !== "INPUT") { return; }
    event.preventDefault();
    const text = (event.clipboardData || window.clipboardData).getData("text");
    const index = Number(input.dataset.index);
    insertPieces(index, input.value.slice(0, input.selectionStart), text,
                 input.value.slice(input.selectionEnd));
  });

  list.addEventListener("keydown", (event) => {
    const input = event.target;
    if (input.tagName !== "INPUT") { return; }
    const index = Number(input.dataset.index);
    if (event.key === "Enter") {
      event.preventDefault();
      if (lines.length >= limits.max_sentences) {
        showError("A story has at most " + limits.max_sentences + " sentences.");
        return;
      }
      const rest = input.value.slice(input.selectionEnd);
      lines[index] = input.value.slice(0, input.selectionStart);
      lines.splice(index + 1, 0, rest);
      render(index + 1);
      changed();
    } else if (event.key === "Backspace" && input.value === "" && lines.length > 1) {
      event.preventDefault();
      lines.splice(index, 1);
      render(Math.max(index - 1, 0));
      changed();
    }
  });

  list.addEventListener("click", (event) => {
    const button = event.target.closest("button");
    if (!button) { return; }
    const index = Number(button.closest("li").querySelector("input").dataset.index);
    const action = button.dataset.action;
    if (action === "delete") {
      lines.splice(index, 1);
      if (!lines.length) { lines.push(""); }
      render(Math.min(index, lines.length - 1));
    } else {
      const other = action === "up" ? index - 1 : index + 1;
      if (other < 0 || other >= lines.length) { return; }
      [lines[index], lines[other]] = [lines[other], lines[index]];
      render();
      list.children[other].querySelector('button[data-action="' + action + '"]').focus();
    }
    changed();
  });

  addButton.addEventListener("click", () => {
    if (lines.length >= limits.max_sentences) { return; }
    lines.push("");
    render(lines.length - 1);
    changed();
  });

  submitButton.addEventListener("click", async () => {
    submitting = true;
    refresh();
    clearTimeout(timer);
    try {
      const result = await request("POST", "/api/story/submit", {lines: lines.map(clean)});
      window.location.assign(result.next);
    } catch (error) {
      showError("Not submitted: " + error.message);
      submitting = false;
      refresh();
    }
  });

  document.addEventListener("visibilitychange", () => {
    if (document.visibilityState === "hidden" && dirty) { clearTimeout(timer); save(true); }
  });

  load().catch((error) => showError("Could not load your story: " + error.message));
})();
