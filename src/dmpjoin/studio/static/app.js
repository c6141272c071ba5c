// dmpjoin studio: record, learn, write. Plain JavaScript, no build step, no network
// beyond this page's own server. Every request carries the token of the page's URL.
"use strict";

const TOKEN = document.querySelector('meta[name="studio-token"]').content;
const $ = (id) => document.getElementById(id);

const studio = {
  project: null, // GET /api/project
  name: null, // current glyph (file name)
  sample: 0, // current sample index
  strokes: [], // strokes of the current sample
  redo: [],
  drawing: null, // stroke being written
  saves: 0, // completed saves (tests wait on it)
  pending: 0,
  report: null, // last learn report
  written: null, // last write answer
};
window.studio = studio;

// ------------------------------------------------------------------ helpers
function status(text, error = false) {
  const bar = $("status");
  bar.textContent = text;
  bar.className = error ? "error" : "";
}

async function api(method, path, body, raw = false) {
  const options = { method, headers: { "X-Studio-Token": TOKEN } };
  if (body !== undefined) {
    if (raw) {
      options.body = body;
    } else {
      options.headers["Content-Type"] = "application/json";
      options.body = JSON.stringify(body);
    }
  }
  const response = await fetch(path, options);
  const data = await response.json().catch(() => ({ error: response.statusText }));
  if (!response.ok) {
    const error = new Error(data.error || response.statusText);
    error.status = response.status;
    throw error;
  }
  return data;
}

function withToken(path) {
  return path + (path.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(TOKEN);
}

function fileName(ch) {
  const names = { ".": "period", ",": "comma", ":": "colon", ";": "semicolon", "!": "exclam",
    "?": "question", "'": "quotesingle", '"': "quotedbl", "-": "hyphen", "(": "parenleft",
    ")": "parenright", "&": "ampersand", "/": "slash", "\\": "backslash", "*": "asterisk" };
  if (names[ch]) return names[ch];
  if (/^[a-z0-9]$/.test(ch)) return ch;
  return "u" + ch.codePointAt(0).toString(16).padStart(4, "0");
}

function subset() {
  return Array.from(new Set(Array.from($("subset").value).filter((c) => c.trim())));
}

function target() {
  return Math.max(1, Math.min(20, parseInt($("target").value, 10) || 3));
}

function samplesOf(name) {
  const glyph = studio.project && studio.project.glyphs[name];
  return glyph ? glyph.samples.length : 0;
}

// ------------------------------------------------------------------ tabs
document.querySelectorAll("button.tab").forEach((button) => {
  button.addEventListener("click", () => showTab(button.dataset.tab));
});

function showTab(name) {
  document.querySelectorAll("button.tab").forEach((b) => b.classList.toggle("active", b.dataset.tab === name));
  document.querySelectorAll(".panel").forEach((p) => p.classList.toggle("active", p.id === "panel-" + name));
  if (name === "record") layoutPad();
}

// ------------------------------------------------------------------ record
// The pad's coordinates are the project's units (px of the 100-unit x-height guide,
// y down, 0..PAD_HEIGHT), whatever size the canvas is shown at: the canvas is scaled
// to the screen (studio.view().scale CSS px per unit) and every point is divided by
// that scale, so a letter written between the guides has the same size in the project
// on a phone, a tablet or a desktop.
const pad = $("pad");
const ctx = pad.getContext("2d");
const PAD_HEIGHT = 480; // units shown from top to bottom
const PAD_WIDTH = 900; // widest the pad is shown (CSS px)
const view = { scale: 1, width: PAD_WIDTH, height: PAD_HEIGHT };

function guides() {
  return studio.project ? studio.project.guides : { x_height: 100, ascender: 180, descender: -80, baseline_px: 330 };
}

// size the canvas to its box: as wide as the page allows (at most PAD_WIDTH CSS px),
// PAD_HEIGHT units tall in at most 480 CSS px and at most the window's height less the
// status bar and a margin (so all of it can be in sight above the bar)
function layoutPad() {
  const box = $("pad-box");
  const available = box.clientWidth;
  if (!available) return; // hidden (another tab): laid out when shown
  const room = window.innerHeight - $("status").offsetHeight - 16;
  const high = Math.max(200, Math.min(PAD_HEIGHT, room));
  view.scale = high / PAD_HEIGHT;
  view.width = Math.min(PAD_WIDTH, available) / view.scale;
  const css = [view.width * view.scale, PAD_HEIGHT * view.scale];
  pad.style.width = `${css[0]}px`;
  pad.style.height = `${css[1]}px`;
  const dpr = window.devicePixelRatio || 1;
  pad.width = Math.round(css[0] * dpr);
  pad.height = Math.round(css[1] * dpr);
  ctx.setTransform(view.scale * dpr, 0, 0, view.scale * dpr, 0, 0);
  drawPad();
}
window.addEventListener("resize", layoutPad);

// where the pad's units are on the screen (tests and the replay of recordings use it)
studio.view = () => {
  const rect = pad.getBoundingClientRect();
  return { left: rect.left + pad.clientLeft, top: rect.top + pad.clientTop, scale: view.scale, width: view.width, height: PAD_HEIGHT };
};

function inkPath(strokes, colour) {
  ctx.strokeStyle = colour;
  ctx.lineCap = "round";
  for (const s of strokes) {
    for (let i = 1; i < s.x.length; i++) {
      ctx.lineWidth = 1 + 3 * s.pressure[i];
      ctx.beginPath();
      ctx.moveTo(s.x[i - 1], s.y[i - 1]);
      ctx.lineTo(s.x[i], s.y[i]);
      ctx.stroke();
    }
  }
}

function drawPad() {
  const g = guides();
  ctx.clearRect(0, 0, view.width, PAD_HEIGHT);
  const lines = [
    [g.baseline_px - g.ascender, "#c9d6e8", "ascender"],
    [g.baseline_px - g.x_height, "#8fb0dc", "x-height"],
    [g.baseline_px, "#2f6fb2", "baseline"],
    [g.baseline_px - g.descender, "#c9d6e8", "descender"],
  ];
  ctx.font = `${11 / view.scale}px sans-serif`; // 11 CSS px whatever the scale
  for (const [y, colour, label] of lines) {
    ctx.strokeStyle = colour;
    ctx.lineWidth = (label === "baseline" ? 2 : 1) / view.scale;
    ctx.beginPath();
    ctx.moveTo(0, y);
    ctx.lineTo(view.width, y);
    ctx.stroke();
    ctx.fillStyle = colour;
    ctx.fillText(label, 4, y - 3);
  }
  if (studio.replacing) inkPath(studio.replacing, "#d8d8d8"); // the sample being replaced
  inkPath(studio.drawing ? [...studio.strokes, studio.drawing] : studio.strokes, "#111");
}

function position(event) {
  const v = studio.view();
  return [(event.clientX - v.left) / v.scale, (event.clientY - v.top) / v.scale];
}

function addPoint(event) {
  const s = studio.drawing;
  const t = event.timeStamp;
  if (s.t.length && t <= s.t[s.t.length - 1]) return; // time must increase
  const [x, y] = position(event);
  s.t.push(t);
  s.x.push(x);
  s.y.push(y);
  // a mouse reports 0.5 while a button is down; pens and touch their real pressure
  s.pressure.push(event.pressure || 0);
}

pad.addEventListener("pointerdown", (event) => {
  if (studio.drawing || !studio.name) return;
  event.preventDefault();
  pad.setPointerCapture(event.pointerId);
  studio.drawing = { t: [], x: [], y: [], pressure: [], pointer: event.pointerType || "mouse", id: event.pointerId };
  addPoint(event);
});

pad.addEventListener("pointermove", (event) => {
  const s = studio.drawing;
  if (!s || event.pointerId !== s.id) return;
  const events = typeof event.getCoalescedEvents === "function" ? event.getCoalescedEvents() : [];
  for (const e of events.length ? events : [event]) addPoint(e);
  drawPad();
});

// A later stroke of a sample must start after the one before it; one written after a
// reload (the page's clock starts again) or after a long pause is moved in time to
// start PEN_UP ms after it, so the sample stays within the server's duration limit.
const PEN_UP = 400;
const LONGEST_PAUSE = 10000;

function followOn(stroke) {
  const last = studio.strokes[studio.strokes.length - 1];
  if (!last) return stroke;
  const gap = stroke.t[0] - last.t[last.t.length - 1];
  if (gap > 0 && gap <= LONGEST_PAUSE) return stroke;
  const shift = last.t[last.t.length - 1] + PEN_UP - stroke.t[0];
  return { ...stroke, t: stroke.t.map((t) => t + shift) };
}

function endStroke(event) {
  const s = studio.drawing;
  if (!s || event.pointerId !== s.id) return;
  studio.drawing = null;
  delete s.id;
  if (s.t.length < 4) {
    status("stroke too short (fewer than 4 samples): ignored; draw a dot as a tiny stroke", true);
    drawPad();
    return;
  }
  if (studio.replacing) {
    studio.replacing = null; // the first stroke of the new take replaces the old sample
    studio.strokes = [];
  }
  studio.strokes.push(followOn(s));
  studio.redo = [];
  studio.touched = true;
  drawPad();
  saveCurrent();
}

pad.addEventListener("pointerup", endStroke);
pad.addEventListener("pointercancel", endStroke);

let saving = Promise.resolve();

function saveCurrent() {
  // saves are chained so that they reach the server in the order they were made
  const name = studio.name;
  const sample = studio.sample;
  const strokes = studio.strokes.map((s) => ({ ...s }));
  studio.pending += 1;
  updatePrompt();
  saving = saving.then(async () => {
    try {
      if (strokes.length) {
        await api("PUT", `/api/glyphs/${name}/samples/${sample}`, { strokes });
        status(`saved ${charOf(name)} sample ${sample + 1} (${strokes.length} stroke${strokes.length > 1 ? "s" : ""})`);
      } else if (sample < samplesOf(name)) {
        await api("DELETE", `/api/glyphs/${name}/samples/${sample}`);
        const later = sample + 1 < samplesOf(name) ? `; samples ${sample + 2}-${samplesOf(name)} are now ${sample + 1}-${samplesOf(name) - 1}` : "";
        status(`removed ${charOf(name)} sample ${sample + 1} (its last stroke undone)${later}`);
      }
      await refresh();
    } catch (error) {
      status(`not saved: ${error.message}`, true);
      await refresh().catch(() => {});
    } finally {
      studio.pending -= 1;
      studio.saves += 1;
      updatePrompt();
    }
  });
  return saving;
}

function charOf(name) {
  return subset().find((c) => fileName(c) === name) || ((studio.project && studio.project.glyphs[name]) || {}).char || name;
}

function recorded(name, sample) {
  const glyph = studio.project && studio.project.glyphs[name];
  return glyph && glyph.samples[sample] ? glyph.samples[sample] : null;
}

// Pick a glyph and one of its samples. Without a sample: the next one to record, or
// the last one when the glyph has all its samples (shown, not overwritten).
function select(name, sample) {
  studio.name = name;
  const count = samplesOf(name);
  if (sample === undefined) sample = count < target() ? count : count - 1;
  studio.sample = Math.max(0, Math.min(sample, count, 19));
  const saved = recorded(name, studio.sample);
  // a stroke the page cannot show (a CSV written by hand) cannot be edited here
  studio.strokes = saved && saved.every((s) => s) ? saved.map((s) => ({ ...s })) : [];
  studio.foreign = Boolean(saved && !saved.every((s) => s));
  studio.redo = [];
  studio.replacing = null;
  studio.touched = false;
  updatePrompt();
  drawPad();
}

// what the page says about the current sample and the set
function promptText() {
  const name = studio.name;
  const count = samplesOf(name);
  const k = studio.sample;
  const want = target();
  const of = k < want ? `sample ${k + 1} of ${want}` : `extra sample ${k + 1} (${want} wanted)`;
  const n = studio.strokes.length;
  const strokes = `${n} stroke${n === 1 ? "" : "s"}`;
  if (studio.replacing) return [`re-recording ${of}`, "write it again: your first stroke replaces the old sample"];
  if (studio.foreign) return [`${of}, recorded outside the studio`, "Re-record it, or Delete it"];
  if (k >= count && !n) return [of, "as many strokes as the glyph needs, in writing order; then Next"];
  if (studio.touched || studio.pending) return [`${of}: ${strokes}`, "write the next stroke (a dot, a cross), or Next"];
  return [`${of}, recorded (${strokes})`, "write to add a stroke; Re-record or Delete it; + for a new sample"];
}

function updatePrompt() {
  const name = studio.name;
  if (!name) return;
  $("prompt-char").textContent = charOf(name);
  const [text, hint] = promptText();
  $("prompt-sample").textContent = text;
  $("prompt-hint").textContent = `(${hint})`;
  $("rerecord").disabled = !(studio.sample < samplesOf(name)) || Boolean(studio.replacing);
  $("delete-sample").disabled = !(studio.sample < samplesOf(name));
  renderStrip();
  renderSamples();
  renderProgress();
}

function renderStrip() {
  const strip = $("glyph-strip");
  strip.innerHTML = "";
  for (const char of subset()) {
    const name = fileName(char);
    const count = samplesOf(name);
    const button = document.createElement("button");
    button.dataset.glyph = name;
    button.className = (count >= target() ? "done" : count ? "partial" : "") + (name === studio.name ? " current" : "");
    button.append(char);
    const small = document.createElement("small");
    small.textContent = `${count}/${target()}`;
    button.appendChild(small);
    button.addEventListener("click", () => pick(name));
    strip.appendChild(button);
  }
}

// the current glyph's samples: one button each (a thumbnail), and + for a new one
function renderSamples() {
  const strip = $("sample-strip");
  strip.innerHTML = "";
  const name = studio.name;
  const count = samplesOf(name);
  for (let k = 0; k <= Math.min(count, 19); k++) {
    const button = document.createElement("button");
    button.dataset.sample = String(k);
    const isNew = k === count;
    button.className = (k === studio.sample ? "current" : "") + (isNew ? " new" : "");
    button.title = isNew ? "record a new sample" : `sample ${k + 1}: show it, add to it, re-record or delete it`;
    if (isNew) button.textContent = `+ ${k + 1}`;
    else {
      button.append(thumbnail(recorded(name, k)));
      const label = document.createElement("small");
      label.textContent = String(k + 1);
      button.appendChild(label);
    }
    button.addEventListener("click", () => pick(name, k));
    strip.appendChild(button);
  }
}

function thumbnail(strokes) {
  const svg = document.createElementNS(SVG, "svg");
  const shown = (strokes || []).filter((s) => s);
  const xs = shown.flatMap((s) => s.x);
  const ys = shown.flatMap((s) => s.y);
  if (!xs.length) return svg;
  const g = guides();
  const top = g.baseline_px - g.ascender;
  const height = g.ascender - g.descender;
  const x0 = Math.min(...xs) - 10;
  const width = Math.max(height * 0.6, Math.max(...xs) - x0 + 10);
  svg.setAttribute("viewBox", `${x0} ${top} ${width} ${height}`);
  for (const s of shown) {
    const line = document.createElementNS(SVG, "polyline");
    const step = Math.max(1, Math.floor(s.x.length / 60));
    const pts = [];
    for (let i = 0; i < s.x.length; i += step) pts.push(`${s.x[i].toFixed(1)},${s.y[i].toFixed(1)}`);
    pts.push(`${s.x[s.x.length - 1].toFixed(1)},${s.y[s.y.length - 1].toFixed(1)}`);
    line.setAttribute("points", pts.join(" "));
    svg.appendChild(line);
  }
  return svg;
}

// how far the set is, and "complete: go to Learn" once every glyph has its samples
function renderProgress() {
  const names = subset().map(fileName);
  const done = names.filter((n) => samplesOf(n) >= target()).length;
  const complete = names.length > 0 && done === names.length;
  $("record-info").textContent = `${done} of ${names.length} glyphs have ${target()} samples`;
  $("complete").classList.toggle("hidden", !complete);
  if (complete) $("complete-text").textContent = `The set is complete: all ${names.length} glyphs have ${target()} samples.`;
  studio.complete = complete;
}

// pick a glyph or sample once the saves made so far have reached the server
async function pick(name, sample) {
  if (studio.drawing) return;
  await saving;
  select(name, sample);
}

async function nextSample() {
  if (studio.drawing) return;
  if (!studio.strokes.length) {
    status(studio.replacing ? "write the sample again first (or pick another one)" : "write the glyph first", true);
    return;
  }
  await saving;
  const name = studio.name;
  if (samplesOf(name) < target()) {
    select(name, samplesOf(name));
    return;
  }
  const names = subset().map(fileName);
  const at = names.indexOf(name);
  const after = names.slice(at + 1).concat(names.slice(0, at + 1));
  const todo = after.find((n) => samplesOf(n) < target());
  if (todo) {
    select(todo);
  } else {
    select(name, studio.sample);
    status(`the set is complete: every glyph has ${target()} samples; go to Learn`);
  }
}

$("next").addEventListener("click", nextSample);
$("undo").addEventListener("click", undo);
$("redo").addEventListener("click", redo);
$("go-learn").addEventListener("click", () => {
  showTab("learn");
  learn();
});

// Undo takes back the last stroke of the current sample, never one of another sample;
// the sample's only stroke undone removes the sample (the later ones move down by one)
// and the page goes on with a new sample at the end.
function undo() {
  if (studio.drawing) return;
  if (!studio.strokes.length || studio.replacing) {
    status("nothing to undo in this sample", true);
    return;
  }
  studio.redo.push(studio.strokes.pop());
  studio.touched = true;
  drawPad();
  const emptied = !studio.strokes.length && studio.sample < samplesOf(studio.name);
  const done = saveCurrent();
  if (emptied) {
    done.then(() => {
      studio.sample = samplesOf(studio.name);
      updatePrompt();
    });
  }
}

function redo() {
  if (studio.drawing || !studio.redo.length) return;
  studio.strokes.push(studio.redo.pop());
  drawPad();
  saveCurrent();
}

$("rerecord").addEventListener("click", () => {
  if (studio.drawing || studio.sample >= samplesOf(studio.name)) return;
  studio.replacing = studio.strokes.length ? studio.strokes : [];
  studio.strokes = [];
  studio.redo = [];
  studio.foreign = false;
  updatePrompt();
  drawPad();
});

// open a sample on the Record page, ready to be written again
async function rerecordSample(name, k) {
  showTab("record");
  await pick(name, k);
  if (studio.sample < samplesOf(name)) $("rerecord").click();
}

$("delete-sample").addEventListener("click", async () => {
  const name = studio.name;
  const k = studio.sample;
  if (studio.drawing || k >= samplesOf(name)) return;
  await saving;
  try {
    await api("DELETE", `/api/glyphs/${name}/samples/${k}`);
    await refresh();
    select(name);
    status(`deleted ${charOf(name)} sample ${k + 1}` + (k < samplesOf(name) ? "; the later samples moved down by one" : ""));
  } catch (error) {
    status(error.message, true);
  }
});

$("clear").addEventListener("click", async () => {
  if (!studio.name || !confirm(`Remove every sample of this glyph?`)) return;
  await saving;
  try {
    await api("DELETE", `/api/glyphs/${studio.name}`);
    await refresh();
    select(studio.name, 0);
    status("cleared");
  } catch (error) {
    status(error.message, true);
  }
});

// the glyphs and the samples wanted are kept in the browser, per project
function remember() {
  if (!studio.project) return;
  try {
    localStorage.setItem(`dmpjoin-studio:${studio.project.name}`, JSON.stringify({ subset: $("subset").value, target: target() }));
  } catch (error) {
    /* private mode: not kept */
  }
}

function recall() {
  try {
    const kept = JSON.parse(localStorage.getItem(`dmpjoin-studio:${studio.project.name}`) || "null");
    if (kept && typeof kept.subset === "string" && kept.subset.trim()) $("subset").value = kept.subset;
    if (kept && Number.isInteger(kept.target)) $("target").value = String(kept.target);
  } catch (error) {
    /* nothing kept */
  }
}

// the first glyph of the list that still needs samples (else the first one)
function firstToDo() {
  const names = subset().map(fileName);
  return names.find((n) => samplesOf(n) < target()) || names[0] || "a";
}

document.querySelectorAll("button[data-subset]").forEach((button) => {
  button.addEventListener("click", () => {
    $("subset").value = button.dataset.subset;
    remember();
    pick(firstToDo());
  });
});
$("subset").addEventListener("change", () => {
  remember();
  pick(firstToDo());
});
$("target").addEventListener("change", () => {
  remember();
  updatePrompt();
});

document.addEventListener("keydown", (event) => {
  if (!$("panel-record").classList.contains("active") || event.target.tagName === "INPUT") return;
  if (event.key === "Enter") nextSample();
  else if ((event.ctrlKey || event.metaKey) && event.key === "z") undo();
  else if ((event.ctrlKey || event.metaKey) && event.key === "y") redo();
});

async function refresh() {
  studio.project = await api("GET", "/api/project");
  $("project-name").textContent = studio.project.name;
  updatePrompt();
}

// ------------------------------------------------------------------ learn
$("learn").addEventListener("click", learn);

async function learn() {
  status("learning…");
  const started = performance.now();
  try {
    studio.report = await api("POST", "/api/learn");
    const seconds = ((performance.now() - started) / 1000).toFixed(1);
    const n = Object.keys(studio.report.glyphs).length;
    const refused = studio.report.refused.length;
    $("learn-info").textContent =
      `${n} glyphs learned in ${seconds} s: ${studio.report.characters}` +
      (refused ? `; ${refused} refused (below)` : "");
    renderRefused();
    renderFlags();
    renderCards();
    status(refused ? `learned ${n} glyphs; ${refused} file(s) refused: see the list` : "learned");
    await refresh();
    checkLegibility();
  } catch (error) {
    status(`learning failed: ${error.message}`, true);
  }
}

// The samples Learn left out of a glyph's mean because they differ from their siblings
// (``checks.flags`` of the answer, where the server's Learn reports them), each with its
// reasons and a re-record.
function renderFlags() {
  const box = $("flagged");
  const flags = (studio.report.checks && studio.report.checks.flags) || [];
  box.innerHTML = "";
  box.classList.toggle("hidden", !flags.length);
  if (!flags.length) return;
  const title = document.createElement("h4");
  title.textContent = `Left out of the mean (${flags.length}): these samples differ from the others of their glyph`;
  const list = document.createElement("ul");
  for (const flag of flags) {
    const row = document.createElement("li");
    row.dataset.glyph = fileName(flag.glyph);
    row.dataset.sample = String(flag.sample);
    const what = document.createElement("b");
    what.textContent = flag.glyph;
    row.append(what, ` sample ${flag.sample + 1}: ${flag.reasons.join("; ")}`);
    const again = document.createElement("button");
    again.textContent = "re-record";
    again.addEventListener("click", () => rerecordSample(fileName(flag.glyph), flag.sample));
    row.appendChild(again);
    list.appendChild(row);
  }
  box.append(title, list);
}

// each form's check (``checks.forms``): its fit error, and why it failed
function formCheck(char, form) {
  const forms = (studio.report.checks && studio.report.checks.forms) || [];
  return forms.find((f) => f.glyph === char && f.form === form && f.kind === "modified") || null;
}

// The legibility report (``POST /api/check``: words written from the set's own letters,
// measured as ``dmpjoin letters check`` measures them): the figures against their
// targets, the worst letters and pairs. A server without that route answers 404 and
// the section stays hidden.
const LEGIBILITY = [
  ["shape_kept", "letters in words keeping their shape", (v) => `${(100 * v).toFixed(0)} %`, (v) => v >= 0.95, "≥ 95 %"],
  ["touching", "neighbouring letters touching", (v) => `${(100 * v).toFixed(0)} %`, (v) => v <= 0.02, "≤ 2 %"],
  ["seam_ratio", "seam acceleration / inside letters", (v) => v.toFixed(2), (v) => v <= 1.2, "≤ 1.2"],
  ["junction_ratio", "lowest junction speed / median", (v) => v.toFixed(2), (v) => v >= 0.5, "≥ 0.5"],
  ["tempo_ratio", "tempo written / recorded", (v) => v.toFixed(2), (v) => v >= 0.67 && v <= 1.5, "0.67–1.5"],
  ["word_gap", "space between words (x-heights)", (v) => v.toFixed(2), (v) => v >= 0.5, "≥ 0.5"],
  ["connector_stray", "connector ink outside its letters (x-heights)", (v) => v.toFixed(2), (v) => v <= 0.5, "≤ 0.5"],
];

async function checkLegibility() {
  const box = $("legibility");
  studio.legibility = null;
  try {
    studio.legibility = await api("POST", "/api/check");
  } catch (error) {
    box.classList.add("hidden");
    if (error.status !== 404) status(`legibility check failed: ${error.message}`, true);
    return;
  }
  renderLegibility();
}

function renderLegibility() {
  const box = $("legibility");
  const report = studio.legibility;
  box.innerHTML = "";
  box.classList.remove("hidden");
  const title = document.createElement("h4");
  const n = report.words.length;
  title.textContent = `Legibility of ${n} word${n === 1 ? "" : "s"} written from your letters`;
  const table = document.createElement("table");
  for (const [key, label, shown, good, target] of LEGIBILITY) {
    const value = report.summary[key];
    if (value === undefined || value === null || Number.isNaN(value)) continue;
    const row = table.insertRow();
    row.dataset.measure = key;
    row.className = good(value) ? "good" : "bad";
    row.insertCell().textContent = label;
    row.insertCell().textContent = shown(value);
    row.insertCell().textContent = target;
  }
  const worst = document.createElement("div");
  worst.className = "worst";
  worst.append("Worst letters: ");
  for (const item of report.worst_letters || []) {
    const button = document.createElement("button");
    button.className = "glyph-link";
    button.dataset.char = item.char;
    button.textContent = `${item.char} ${item.form} ${(100 * item.kept).toFixed(0)} %`;
    button.title = `record ${item.char} again`;
    button.addEventListener("click", () => {
      showTab("record");
      pick(fileName(item.char));
    });
    worst.append(button, " ");
  }
  const pairs = document.createElement("div");
  pairs.className = "worst";
  pairs.textContent =
    "Letters most on their neighbour: " +
    (report.worst_pairs || []).map((p) => `${p.pair} in "${p.word}" ${(100 * p.near).toFixed(0)} %`).join(", ");
  box.append(title, table, worst, pairs);
}

// the glyphs the loader refused: file and reason, with a re-record for a sample file
function renderRefused() {
  const box = $("refused");
  const refused = studio.report.refused;
  box.innerHTML = "";
  box.classList.toggle("hidden", !refused.length);
  if (!refused.length) return;
  const title = document.createElement("h4");
  title.textContent = `Not learned (${refused.length}): fix or re-record, then learn again`;
  const list = document.createElement("ul");
  for (const item of refused) {
    const row = document.createElement("li");
    row.dataset.glyph = item.glyph || "";
    row.dataset.file = item.file || "";
    const what = document.createElement("b");
    what.textContent = item.char !== null ? item.char : item.glyph || "?";
    const file = document.createElement("code");
    file.textContent = item.file || "(glyph)";
    row.append(what, " ", file, `: ${item.problem}`);
    if (item.char !== null) {
      const again = document.createElement("button");
      again.textContent = "re-record";
      again.addEventListener("click", () => rerecordSample(item.glyph, item.sample === null ? 0 : item.sample));
      row.appendChild(again);
    }
    list.appendChild(row);
  }
  box.append(title, list);
}

const SVG = "http://www.w3.org/2000/svg";

function renderCards() {
  const cards = $("cards");
  cards.innerHTML = "";
  const h = studio.report.x_height;
  for (const [name, glyph] of Object.entries(studio.report.glyphs)) {
    const card = document.createElement("div");
    const warned = glyph.warnings.some((w) => w.length);
    card.className = "card" + (warned ? " warn" : "");
    card.dataset.glyph = name;
    card.innerHTML = `<h4></h4><div>fit error <b class="fit">${glyph.fit_error.toFixed(2)} %</b> of the x-height, ${glyph.samples} sample(s)</div>`;
    card.querySelector("h4").textContent = glyph.char;
    const forms = Object.entries(glyph.forms || {});
    const points = [...glyph.learned, ...glyph.recorded.flat(), ...forms.flatMap(([, f]) => f)];
    const xs = points.map((p) => p[0]);
    const ys = points.map((p) => p[1]);
    const pad = 0.15 * h;
    const box = [Math.min(...xs) - pad, -Math.max(...ys) - pad, Math.max(...xs) - Math.min(...xs) + 2 * pad, Math.max(...ys) - Math.min(...ys) + 2 * pad];
    const svg = document.createElementNS(SVG, "svg");
    svg.setAttribute("viewBox", box.join(" "));
    const line = (pts, colour, width) => {
      const path = document.createElementNS(SVG, "polyline");
      path.setAttribute("points", pts.map((p) => `${p[0]},${-p[1]}`).join(" "));
      path.setAttribute("fill", "none");
      path.setAttribute("stroke", colour);
      path.setAttribute("stroke-width", width);
      svg.appendChild(path);
    };
    glyph.recorded.forEach((r) => line(r, "#bbb", h / 25));
    line(glyph.learned, "#1b3f6b", h / 40);
    if (glyph.points.entry) {
      for (const [key, colour] of [["entry", "#1a9b3c"], ["exit", "#c02b2b"]]) {
        const dot = document.createElementNS(SVG, "circle");
        dot.setAttribute("r", h / 12);
        dot.setAttribute("fill", colour);
        dot.setAttribute("cx", glyph.points[key][0]);
        dot.setAttribute("cy", -glyph.points[key][1]);
        dot.classList.add("point-" + key);
        draggable(dot, svg, name, key);
        svg.appendChild(dot);
      }
    }
    card.appendChild(svg);
    if (forms.length) card.appendChild(formsRow(glyph.char, forms, glyph.recorded, box, h));
    glyph.warnings.forEach((reasons, k) => {
      for (const reason of reasons) {
        const row = document.createElement("div");
        row.className = "warning";
        row.textContent = `sample ${k + 1}: ${reason} `;
        const again = document.createElement("button");
        again.textContent = "re-record";
        again.addEventListener("click", () => rerecordSample(name, k));
        row.appendChild(again);
        card.appendChild(row);
      }
    });
    cards.appendChild(card);
  }
}

// the joined forms (initial, medial, final) beside the isolated one, each over the
// recorded samples in grey: what a form leaves out of the letter shows as grey alone;
// with its fit error, and marked when its check failed (``checks.forms``)
function formsRow(char, forms, recorded, box, h) {
  const row = document.createElement("div");
  row.className = "forms";
  for (const [form, path] of forms) {
    const figure = document.createElement("figure");
    figure.dataset.form = form;
    const svg = document.createElementNS(SVG, "svg");
    svg.setAttribute("viewBox", box.join(" "));
    const line = (pts, colour, width) => {
      const poly = document.createElementNS(SVG, "polyline");
      poly.setAttribute("points", pts.map((p) => `${p[0]},${-p[1]}`).join(" "));
      poly.setAttribute("fill", "none");
      poly.setAttribute("stroke", colour);
      poly.setAttribute("stroke-width", width);
      svg.appendChild(poly);
    };
    recorded.forEach((r) => line(r, "#ccc", h / 12));
    line(path, "#1b3f6b", h / 20);
    const caption = document.createElement("figcaption");
    caption.textContent = form;
    const check = formCheck(char, form);
    if (check) {
      caption.textContent += ` ${check.fit_error.toFixed(1)} %`;
      if (!check.ok) {
        figure.classList.add("bad");
        figure.title = check.problem;
      }
    }
    figure.append(svg, caption);
    row.appendChild(figure);
  }
  return row;
}

function draggable(dot, svg, name, key) {
  dot.addEventListener("pointerdown", (event) => {
    event.preventDefault();
    dot.setPointerCapture(event.pointerId);
    const move = (e) => {
      const point = new DOMPoint(e.clientX, e.clientY).matrixTransform(svg.getScreenCTM().inverse());
      dot.setAttribute("cx", point.x);
      dot.setAttribute("cy", point.y);
    };
    const up = async () => {
      dot.removeEventListener("pointermove", move);
      dot.removeEventListener("pointerup", up);
      const value = [parseFloat(dot.getAttribute("cx")), -parseFloat(dot.getAttribute("cy"))];
      try {
        await api("PUT", `/api/glyphs/${name}/points`, { [key]: value });
        status(`${key} of ${name} set: learn again to apply it`);
      } catch (error) {
        status(error.message, true);
      }
    };
    dot.addEventListener("pointermove", move);
    dot.addEventListener("pointerup", up);
  });
}

// ------------------------------------------------------------------ write
$("variation").addEventListener("input", () => ($("variation-value").textContent = $("variation").value));
$("write").addEventListener("click", writeText);
$("text").addEventListener("keydown", (event) => event.key === "Enter" && writeText());

function writeOptions() {
  const seed = $("seed").value === "" ? null : parseInt($("seed").value, 10);
  return { text: $("text").value, variation: parseFloat($("variation").value), seed };
}

async function writeText() {
  const options = { ...writeOptions(), compare: $("compare").checked };
  status("writing…");
  try {
    if (!studio.project.learned) await learn();
    studio.written = await api("POST", "/api/write", options);
    renderMissing(studio.written.missing);
    $("view-simple").classList.toggle("hidden", !studio.written.simple);
    animate($("view-overlap"), studio.written.overlap);
    if (studio.written.simple) animate($("view-simple"), studio.written.simple);
    updateDownloads();
    const left = studio.written.missing.length;
    status(left ? `writing at the real speed; ${left} character(s) left out: not in the letter set` : "writing at the real speed of the primitives");
  } catch (error) {
    renderMissing([]);
    status(`cannot write: ${error.message}`, true);
  }
}

// characters the letter set has no glyph for: left out of the writing, listed here
function renderMissing(missing) {
  const box = $("missing");
  box.innerHTML = "";
  box.classList.toggle("hidden", !missing.length);
  if (!missing.length) return;
  box.append(`Left out (${missing.length}), not in your letter set: `);
  missing.forEach((char, k) => {
    const item = document.createElement("button");
    item.className = "glyph-link";
    item.dataset.char = char;
    item.textContent = char;
    item.title = `record ${char}`;
    item.addEventListener("click", () => {
      if (!subset().includes(char)) $("subset").value += char;
      showTab("record");
      pick(fileName(char));
    });
    box.append(k ? " " : "", item);
  });
  box.append(" (click one to record it, then learn again)");
}

function updateDownloads() {
  const o = writeOptions();
  const page = `&page=${encodeURIComponent($("page").value)}&size=${encodeURIComponent($("size").value)}`;
  const query = `text=${encodeURIComponent(o.text)}&variation=${o.variation}&seed=${o.seed ?? ""}${page}`;
  document.querySelectorAll("#downloads a").forEach((a) => {
    const fmt = a.dataset.fmt;
    a.href = withToken(`/api/download/${fmt}` + (fmt === "letters" ? "" : `?${query}`));
    a.setAttribute("download", fmt === "letters" ? "letterset.json" : `handwriting.${fmt === "gcode" ? "gcode" : fmt}`);
  });
}

// a download is fetched first, so that a refusal (a text that does not fit its page)
// shows its message here instead of being saved as the file
document.querySelectorAll("#downloads a").forEach((a) => {
  a.addEventListener("click", async (event) => {
    event.preventDefault();
    const response = await fetch(a.href);
    if (!response.ok) {
      const answer = await response.json().catch(() => ({ error: response.statusText }));
      status(`${a.textContent} not made: ${answer.error}`, true);
      return;
    }
    const url = URL.createObjectURL(await response.blob());
    const link = document.createElement("a");
    link.href = url;
    link.download = a.getAttribute("download");
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
    status(`${a.textContent} downloaded`);
  });
});

$("page").addEventListener("change", updateDownloads);
$("size").addEventListener("input", updateDownloads);

function animate(view, result) {
  const sheet = view.querySelector("canvas.sheet");
  const speed = view.querySelector("canvas.speed");
  const q = result.quality;
  view.querySelector(".figures").textContent =
    `${result.duration.toFixed(2)} s, ${q.n_strokes} strokes, ${q.n_junctions} junctions, ` +
    `lowest junction speed ${q.min_junction_ratio === null ? "–" : (100 * q.min_junction_ratio).toFixed(0) + " %"} of the stroke's median`;
  const all = [...result.strokes, ...result.travels];
  const xs = all.flatMap((s) => s.x);
  const ys = all.flatMap((s) => s.y);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const scale = Math.min((sheet.width - 20) / (x1 - x0 || 1), (sheet.height - 20) / (y1 - y0 || 1));
  const px = (x) => 10 + (x - x0) * scale;
  const py = (y) => sheet.height - 10 - (y - y0) * scale;
  const g = sheet.getContext("2d");
  const s = speed.getContext("2d");
  const vmax = Math.max(...result.strokes.flatMap((st) => st.speed), 1e-9);
  const T = result.duration;
  const sx = (t) => 30 + (t / T) * (speed.width - 40);
  const sy = (v) => speed.height - 15 - (v / vmax) * (speed.height - 25);
  const started = performance.now();
  view.dataset.done = "0";

  function frame() {
    const now = (performance.now() - started) / 1000;
    g.clearRect(0, 0, sheet.width, sheet.height);
    s.clearRect(0, 0, speed.width, speed.height);
    s.fillStyle = "#666";
    s.font = "11px sans-serif";
    s.fillText("pen speed", 32, 11);
    let pen = null;
    let penTime = -1;
    for (const st of result.strokes) {
      g.strokeStyle = "#111";
      g.lineWidth = 2;
      s.strokeStyle = "#2f6fb2";
      g.beginPath();
      s.beginPath();
      for (let i = 0; i < st.t.length && st.t[i] <= now; i++) {
        if (i === 0) {
          g.moveTo(px(st.x[i]), py(st.y[i]));
          s.moveTo(sx(st.t[i]), sy(st.speed[i]));
        } else {
          g.lineTo(px(st.x[i]), py(st.y[i]));
          s.lineTo(sx(st.t[i]), sy(st.speed[i]));
        }
        if (st.t[i] > penTime) [pen, penTime] = [[st.x[i], st.y[i]], st.t[i]];
      }
      g.stroke();
      s.stroke();
      s.strokeStyle = "#c02b2b";
      for (const tj of st.junctions) {
        if (tj > now) continue;
        s.beginPath();
        s.moveTo(sx(tj), speed.height - 15);
        s.lineTo(sx(tj), 14);
        s.stroke();
      }
    }
    for (const tr of result.travels) {
      for (let i = 0; i < tr.t.length && tr.t[i] <= now; i++) {
        if (tr.t[i] > penTime) [pen, penTime] = [[tr.x[i], tr.y[i]], tr.t[i]];
      }
    }
    if (pen) {
      g.fillStyle = "#c02b2b";
      g.beginPath();
      g.arc(px(pen[0]), py(pen[1]), 4, 0, 2 * Math.PI);
      g.fill();
    }
    if (now < T) requestAnimationFrame(frame);
    else view.dataset.done = "1";
  }
  requestAnimationFrame(frame);
}

// ------------------------------------------------------------------ import / export
$("export").href = withToken("/api/export");
$("import").addEventListener("change", async () => {
  const file = $("import").files[0];
  if (!file) return;
  const body = await file.arrayBuffer();
  try {
    await api("POST", "/api/import", body, true);
  } catch (error) {
    if (error.status === 409 && confirm(`${error.message}. Replace the project?`)) {
      await api("POST", "/api/import?replace=1", body, true).catch((e) => status(e.message, true));
    } else {
      status(error.message, true);
      return;
    }
  }
  await refresh();
  select(firstToDo());
  status(`imported ${file.name}`);
});

// ------------------------------------------------------------------ start
layoutPad();
refresh()
  .then(() => {
    recall();
    select(firstToDo());
    status(studio.complete ? "the set is complete: go to Learn, or pick a sample to redo it" : "ready: write the glyph between the guide lines");
  })
  .catch((error) => status(error.message, true));
