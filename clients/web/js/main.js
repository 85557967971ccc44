// The Vagus control panel: wires the page to the daemon. Every control builds BML or a
// <?vagus ...?> instruction (bml.js, clip.js), which goes through send(): logged, then sent.
// Nothing else changes the face, so the log replays the session.

import * as bml from './bml.js';
import { clipToBml } from './clip.js';
import { AU_GROUPS, EFFECTOR_LABELS, PLOT_SERIES } from './catalog.js';
import { Connection, withToken } from './connection.js';
import { SessionLog } from './session_log.js';
import { StatePlot } from './plot.js';
import { TimelineView } from './timeline_view.js';

export const kPoseIntervalMs = 100;     // a dragged slider sends at most this often
export const kClockIntervalMs = 50;     // virtual clock: an advance at most this often...
export const kMaxClockStep = 0.25;      // ...of at most this many seconds (a stalled tab)
export const kAdvanceTimeoutMs = 5000;  // an unanswered advance is given up after this
export const kMaxFeedbackLines = 2000;  // the feedback pane keeps the latest lines
export const kFramePollMs = 200;        // /frame.jpg polling when the MJPEG stream fails

const $ = (sel) => document.querySelector(sel);
const session = 'panel' + Math.random().toString(36).slice(2, 6);
let counter = 0;
const nextId = (what) => `${session}_${what}_${++counter}`;

const log = new SessionLog();
const pose = bml.emptyPose();
let lastSentPose = null;  // the pose as last sent (bml.copyPose), null: nothing sent yet
const daemon = { virtualTime: null, time: 0, rendering: true };
const blocks = new Map();  // block id -> {started, ended, onEnd}
let advanceInFlight = null;

// ---- sending -------------------------------------------------------------------------------

const connection = new Connection('', {
  onLine: (line) => receiveLine(line),
  onStatus: (json) => receiveStatus(json),
  onState: (state) => receiveState(state),
  onOpen: () => {
    setConnection('connected (WebSocket)');
    // After a reconnect (a restarted daemon) the panel's whole pose is sent again; a fresh
    // page sends nothing until a control is used.
    lastSentPose = null;
    if (poseTouched) sendPose();
  },
  onClose: (was) => setConnection(was ? 'disconnected: reconnecting…' : 'cannot open the WebSocket: documents go through POST /bml'),
});

async function send(text) {
  log.add(text);  // the log pane follows (below)
  try {
    await connection.send(text);
  } catch (e) {
    showAnswer(`not sent: ${e.message}`);
  }
}

function setConnection(text) { $('#connection').textContent = text; }

// ---- feedback --------------------------------------------------------------------------------

function receiveLine(line) {
  const fb = bml.parseFeedback(line);
  if (fb.kind === 'instruction') {
    if (fb.name === 'time') {
      daemon.time = Number(fb.value);
      showTime();
      if (advanceInFlight) { clearTimeout(advanceInFlight.timer); advanceInFlight = null; }
      // Answers to the panel's own clock are not worth a line each.
      if (fb.value && clockRunning()) return;
    } else {
      showAnswer(line);
      if (fb.name === 'record') updateRecordButtons(fb.value);
      if (fb.name === 'clip') updateTakeButtons(fb.value);
    }
  } else if (fb.kind === 'warningFeedback' && bml.feedbackBlock(fb) === '') {
    showAnswer(`${fb.type}: ${fb.text}`);
  }
  if (fb.kind === 'blockProgress') {
    const b = blocks.get(fb.block);
    if (b) {
      if (fb.phase === 'start') { b.started = true; b.onStart?.(fb.globalTime); }
      if (fb.phase === 'end') { b.ended = true; b.onEnd?.(); blocks.delete(fb.block); }
    }
  }
  appendFeedback(fb);
}

function appendFeedback(fb) {
  const list = $('#feedback');
  const li = document.createElement('li');
  li.className = fb.kind;
  li.textContent = fb.line;
  list.append(li);
  while (list.children.length > kMaxFeedbackLines) list.firstElementChild.remove();
  list.scrollTop = list.scrollHeight;
}

// The filter only hides lines (CSS), so switching back shows everything received.
$('#feedback-filter').addEventListener('change', (e) => { $('#feedback').className = e.target.value === 'all' ? '' : e.target.value; });
$('#feedback-clear').addEventListener('click', () => $('#feedback').replaceChildren());

function showAnswer(text) { $('#instruction-answer').textContent = text; }

function receiveStatus(json) {
  const d = json.daemon ?? json;
  if (typeof d.virtualTime === 'boolean' && daemon.virtualTime !== d.virtualTime) {
    daemon.virtualTime = d.virtualTime;
    $('#clock-mode').textContent = d.virtualTime ? 'virtual time' : 'real time';
    $('#clock-run').disabled = !d.virtualTime;
    $('#advance').disabled = !d.virtualTime;
  }
  if (typeof d.time === 'number') { daemon.time = d.time; showTime(); }
  // Which character is loaded, and from what: default, ict, builtin, glb or pack.
  if (typeof d.character === 'string') {
    const kind = typeof d.characterKind === 'string' ? d.characterKind : '?';
    $('#character').textContent = `character: ${d.character} (${kind}${d.characterSource ? `: ${d.characterSource}` : ''})`;
  }
  const r = d.render;
  daemon.rendering = !!r;
  if (!r) $('#live').alt = 'No picture: the daemon runs without rendering';
  $('#live-info').textContent = r ? `${d.character ?? ''} ${r.width}x${r.height}, ${Number(r.fps ?? 0).toFixed(1)} fps` : 'rendering off';
}

let playback = null;  // {start (realizer time), speed} of the clip the timeline plays
function receiveState(state) {
  plot.add(state);
  if (playback && playback.start !== null) timeline.setPlayhead(Math.max(0, (state.time - playback.start) * playback.speed));
  if (typeof state.time === 'number') { daemon.time = state.time; showTime(); }
}

function showTime() { $('#clock-time').textContent = `${daemon.time.toFixed(3)} s`; }

// ---- the virtual clock -------------------------------------------------------------------

function clockRunning() { return daemon.virtualTime === true && $('#clock-run').checked; }

let lastClockWall = performance.now();
function clockTick() {
  const now = performance.now();
  const elapsed = Math.min(kMaxClockStep, (now - lastClockWall) / 1000);
  if (!clockRunning() || !connection.open) { lastClockWall = now; return; }
  if (advanceInFlight) return;  // one at a time: the daemon answers in order
  lastClockWall = now;
  if (elapsed <= 0) return;
  advanceInFlight = { timer: setTimeout(() => { advanceInFlight = null; }, kAdvanceTimeoutMs) };
  send(bml.advance(elapsed));
}
setInterval(clockTick, kClockIntervalMs);

$('#advance').addEventListener('click', () => {
  const s = Number($('#advance-seconds').value);
  if (Number.isFinite(s) && s > 0) send(bml.advance(s));
});

// ---- live view -------------------------------------------------------------------------------

function startLiveView() {
  const img = $('#live');
  let polling = null;
  img.addEventListener('error', () => {
    if (polling) return;
    // No MJPEG (or it broke): poll stills instead, while the daemon renders at all.
    polling = setInterval(() => { if (daemon.rendering) img.src = withToken(`/frame.jpg?t=${Date.now()}`); }, kFramePollMs);
  });
  img.src = withToken('/stream.mjpg');
}

// ---- the pose: sliders ------------------------------------------------------------------------

let poseTimer = null, poseDirty = false, lastPoseSent = 0, poseTouched = false;
function poseChanged() {
  poseDirty = true;
  poseTouched = true;
  if (poseTimer) return;
  const wait = Math.max(0, kPoseIntervalMs - (performance.now() - lastPoseSent));
  poseTimer = setTimeout(() => { poseTimer = null; if (poseDirty) sendPose(); }, wait);
}
function sendPose() {
  poseDirty = false;
  lastPoseSent = performance.now();
  // The changes as one block of shifts, light and tears included (MERGE: ends nothing).
  const shifts = bml.poseBlock(nextId('pose'), pose, { previous: lastSentPose });
  if (shifts) send(shifts);
  lastSentPose = bml.copyPose(pose);
}

function slider({ id, label, min, max, step, value, format = (v) => String(v), onInput }) {
  const row = document.createElement('div');
  row.className = 'slider';
  const l = document.createElement('label');
  l.htmlFor = id;
  l.textContent = label;
  const input = document.createElement('input');
  Object.assign(input, { type: 'range', id, min, max, step, value });
  const out = document.createElement('output');
  out.htmlFor = id;
  out.textContent = format(Number(value));
  input.addEventListener('input', () => {
    out.textContent = format(Number(input.value));
    input.setAttribute('aria-valuetext', out.textContent);
    onInput(Number(input.value));
  });
  row.append(l, input, out);
  return { row, input, out };
}

const auControls = new Map();
function buildAuSliders() {
  const root = $('#aus');
  for (const group of AU_GROUPS) {
    const fs = document.createElement('fieldset');
    const legend = document.createElement('legend');
    legend.textContent = `Action Units: ${group.name}`;
    fs.append(legend);
    for (const [au, name] of group.aus) {
      const side = document.createElement('select');
      side.id = `au${au}-side`;
      side.setAttribute('aria-label', `Side of AU${au}`);
      for (const [v, t] of [['BOTH', 'L+R'], ['LEFT', 'L'], ['RIGHT', 'R']]) {
        const o = document.createElement('option');
        o.value = v; o.textContent = t;
        side.append(o);
      }
      const s = slider({
        id: `au${au}`, label: `AU${au} ${name}`, min: 0, max: 100, step: 1, value: 0,
        onInput: (v) => setAu(au, side.value, v / 100),
      });
      s.input.dataset.au = String(au);
      side.addEventListener('change', () => {
        const cur = pose.aus.get(au) ?? { left: 0, right: 0 };
        const v = side.value === 'RIGHT' ? cur.right : cur.left;
        s.input.value = String(Math.round(v * 100));
        s.out.textContent = s.input.value;
      });
      s.row.insertBefore(side, s.input);
      fs.append(s.row);
      auControls.set(au, { ...s, side });
    }
    root.append(fs);
  }
}

function setAu(au, side, value) {
  const cur = pose.aus.get(au) ?? { left: 0, right: 0 };
  if (side !== 'RIGHT') cur.left = value;
  if (side !== 'LEFT') cur.right = value;
  if (cur.left === 0 && cur.right === 0) pose.aus.delete(au); else pose.aus.set(au, cur);
  poseChanged();
}

const toneControls = {}, effectorControls = {};
let luminanceControl, tearControl, tearSide;
function buildOtherSliders() {
  for (const tone of ['sympathetic', 'parasympathetic']) {
    const s = slider({
      id: `tone-${tone}`, label: `${tone[0].toUpperCase()}${tone.slice(1)} tone`, min: 0, max: 100, step: 1, value: 0,
      onInput: (v) => { pose[tone] = v; poseChanged(); },
    });
    $('#tones').append(s.row);
    toneControls[tone] = s;
  }
  for (const name of bml.EFFECTORS) {
    const set = document.createElement('input');
    set.type = 'checkbox';
    set.id = `effector-${name}-set`;
    set.setAttribute('aria-label', `Set ${name} directly`);
    const s = slider({
      id: `effector-${name}`, label: EFFECTOR_LABELS[name], min: 0, max: 1, step: 0.01,
      value: bml.EFFECTOR_NEUTRAL[name], format: (v) => v.toFixed(2),
      onInput: (v) => { set.checked = true; pose.effectors[name] = v; poseChanged(); },
    });
    set.addEventListener('change', () => {
      pose.effectors[name] = set.checked ? Number(s.input.value) : null;
      poseChanged();
    });
    s.row.insertBefore(set, s.row.firstChild);
    $('#effectors').append(s.row);
    effectorControls[name] = { ...s, set };
  }
  luminanceControl = slider({
    id: 'luminance', label: 'Light (cd/m², log scale)', min: -2, max: 5, step: 0.05, value: 2,
    format: (v) => formatLuminance(10 ** v),
    onInput: (v) => { pose.luminance = Math.abs(v - 2) < 1e-9 ? bml.kDefaultLuminance : Number((10 ** v).toPrecision(4)); poseChanged(); },
  });
  $('#environment').append(luminanceControl.row);
  tearSide = document.createElement('select');
  tearSide.setAttribute('aria-label', 'Side of the tears');
  for (const v of ['BOTH', 'LEFT', 'RIGHT']) { const o = document.createElement('option'); o.textContent = v; tearSide.append(o); }
  tearSide.addEventListener('change', () => { pose.tears.side = tearSide.value; if (pose.tears.frequency > 0) poseChanged(); });
  tearControl = slider({
    id: 'tears', label: 'Tears (per second)', min: 0, max: bml.kMaxTearFrequency, step: 0.1, value: 0,
    format: (v) => v.toFixed(1),
    onInput: (v) => { pose.tears.frequency = v; poseChanged(); },
  });
  tearControl.row.insertBefore(tearSide, tearControl.input);
  $('#environment').append(tearControl.row);
}

function formatLuminance(l) { return l >= 100 ? l.toFixed(0) : l.toPrecision(2); }

$('#pose-reset').addEventListener('click', () => {
  Object.assign(pose, bml.emptyPose());
  for (const c of auControls.values()) { c.input.value = '0'; c.out.textContent = '0'; c.side.value = 'BOTH'; }
  for (const c of Object.values(toneControls)) { c.input.value = '0'; c.out.textContent = '0'; }
  for (const [name, c] of Object.entries(effectorControls)) {
    c.set.checked = false;
    c.input.value = String(bml.EFFECTOR_NEUTRAL[name]);
    c.out.textContent = bml.EFFECTOR_NEUTRAL[name].toFixed(2);
  }
  luminanceControl.input.value = '2'; luminanceControl.out.textContent = '100';
  tearControl.input.value = '0'; tearControl.out.textContent = '0.0';
  sendPose();
});

// ---- gaze pad --------------------------------------------------------------------------------

const gaze = { x: 0, y: 0 };
function drawGazePad() {
  const c = $('#gaze-pad'), g = c.getContext('2d');
  g.fillStyle = '#f5f5f5'; g.fillRect(0, 0, c.width, c.height);
  g.strokeStyle = '#bbb';
  g.beginPath(); g.moveTo(c.width / 2, 0); g.lineTo(c.width / 2, c.height);
  g.moveTo(0, c.height / 2); g.lineTo(c.width, c.height / 2); g.stroke();
  const px = (gaze.x + 1) / 2 * c.width, py = (1 - gaze.y) / 2 * c.height;
  g.fillStyle = '#d9534f';
  g.beginPath(); g.arc(px, py, 6, 0, 2 * Math.PI); g.fill();
  const [x, y, z] = bml.gazePoint(gaze.x, gaze.y);
  $('#gaze-value').textContent = `looking at (${x.toFixed(2)}, ${y.toFixed(2)}, ${z.toFixed(2)}) m`;
}
function lookAt(x, y) {
  gaze.x = bml.clamp(x, -1, 1); gaze.y = bml.clamp(y, -1, 1);
  drawGazePad();
  send(bml.gazeBlock(nextId('gaze'), bml.gazePoint(gaze.x, gaze.y), { influence: $('#gaze-influence').value }));
}
function buildGazePad() {
  const c = $('#gaze-pad');
  c.addEventListener('click', (e) => {
    const r = c.getBoundingClientRect();
    lookAt(((e.clientX - r.left) / r.width) * 2 - 1, 1 - ((e.clientY - r.top) / r.height) * 2);
  });
  c.addEventListener('keydown', (e) => {
    const d = 0.1;
    const moves = { ArrowLeft: [-d, 0], ArrowRight: [d, 0], ArrowUp: [0, d], ArrowDown: [0, -d] };
    if (moves[e.key]) { e.preventDefault(); lookAt(gaze.x + moves[e.key][0], gaze.y + moves[e.key][1]); }
    if (e.key === 'Enter') { e.preventDefault(); lookAt(0, 0); }
  });
  $('#gaze-camera').addEventListener('click', () => {
    gaze.x = 0; gaze.y = 0; drawGazePad();
    send(bml.block(nextId('gaze'), [bml.element('gazeShift', { id: 'look', target: 'camera', influence: $('#gaze-influence').value, start: 0 })]));
  });
  drawGazePad();
}

// ---- presets, clips, stills, recording -------------------------------------------------------

function buildPresets() {
  const root = $('#presets');
  for (const name of bml.EMOTIONS) {
    const row = document.createElement('div');
    row.className = 'preset';
    const title = document.createElement('span');
    title.textContent = name;
    row.append(title);
    for (const [ans, label] of [['consistent', 'consistent'], ['inconsistent', 'inconsistent'], ['none', 'AUs only']]) {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = label;
      b.dataset.emotion = name;
      b.dataset.ans = ans;
      b.setAttribute('aria-label', `Play ${name} with ${ans === 'none' ? 'no' : ans} autonomic signs`);
      b.addEventListener('click', () => playPreset(name, ans, b));
      row.append(b);
    }
    root.append(row);
  }
}

function track(id, button, { onStart, onEnd } = {}) {
  button?.classList.add('playing');
  button?.setAttribute('aria-busy', 'true');
  blocks.set(id, {
    onStart,
    onEnd: () => { button?.classList.remove('playing'); button?.removeAttribute('aria-busy'); onEnd?.(); },
  });
}

function playPreset(name, ans, button) {
  const id = nextId(`preset_${name}`);
  const duration = Number($('#preset-duration').value) || 3;
  const attack = Math.min(0.5, duration / 4);
  track(id, button);
  send(bml.presetBlock(id, { name, ans, amount: Number($('#preset-amount').value), duration, attack, release: attack }));
}

$('#clip-play').addEventListener('click', () => {
  const name = $('#clip-name').value.trim();
  if (!name) return;
  const id = nextId('animation');
  track(id, $('#clip-play'));
  send(bml.animationBlock(id, { name }));
});

$('#still').addEventListener('click', () => {
  try { send(bml.still($('#still-path').value.trim())); } catch (e) { showAnswer(e.message); }
});
$('#record-start').addEventListener('click', () => {
  try { send(bml.recordStart($('#record-path').value)); } catch (e) { showAnswer(e.message); }
});
$('#record-stop').addEventListener('click', () => send(bml.recordStop()));
// The buttons follow the daemon's answers (<?vagus record start FILE?>, <?vagus record stop
// ...?>), not the clicks: a refused start leaves the panel not recording.
function updateRecordButtons(answer) {
  const recording = /^start\b/.test(answer);
  $('#record-start').disabled = recording;
  $('#record-stop').disabled = !recording;
}

// A take: the daemon records what it performs as a clip. Once stopped, the clip is playable
// by name at once, so the stored-clip field takes its name.
$('#take-start').addEventListener('click', () => {
  try { send(bml.clipStart($('#take-path').value)); } catch (e) { showAnswer(e.message); }
});
$('#take-stop').addEventListener('click', () => send(bml.clipStop()));
function updateTakeButtons(answer) {
  const recording = /^start\b/.test(answer);
  $('#take-start').disabled = recording;
  $('#take-stop').disabled = !recording;
  const name = /\bname=(\S+)/.exec(answer);
  if (!recording && name) $('#clip-name').value = name[1];
}

// ---- log pane --------------------------------------------------------------------------------

// The pane follows the log entry by entry (a long session would make re-rendering all of it
// on every clock advance costly); toggling the gaps or clearing rebuilds it.
const logPre = $('#log');
const logHeader = document.createTextNode('');
function rebuildLog() {
  const gaps = $('#log-gaps').checked;
  logPre.replaceChildren(logHeader);
  logHeader.data = log.header();
  log.entries.forEach((e, i) => logPre.append(document.createTextNode(log.entryText(i, { wallGaps: gaps }))));
  logPre.scrollTop = logPre.scrollHeight;
}
log.on((type) => {
  const gaps = $('#log-gaps').checked;
  const last = log.entries.length - 1;
  if (type === 'add') logPre.append(document.createTextNode(log.entryText(last, { wallGaps: gaps })));
  else if (type === 'update') logPre.lastChild.data = log.entryText(last, { wallGaps: gaps });
  else if (type === 'drop') {
    logHeader.nextSibling?.remove();
    logHeader.data = log.header();
    // The new first entry has no predecessor in the pane: its gap comment goes.
    if (logHeader.nextSibling) logHeader.nextSibling.data = log.entryText(0, { wallGaps: gaps });
  } else rebuildLog();
  if (type !== 'drop') logPre.scrollTop = logPre.scrollHeight;
});
rebuildLog();
$('#log-gaps').addEventListener('change', rebuildLog);
$('#log-clear').addEventListener('click', () => log.clear());
$('#log-copy').addEventListener('click', async () => {
  const text = log.text({ wallGaps: $('#log-gaps').checked });
  try {
    await navigator.clipboard.writeText(text);
    showAnswer('log copied');
  } catch {
    // Clipboard API refused (insecure origin): select the text for the user's own copy.
    const range = document.createRange();
    range.selectNodeContents($('#log'));
    getSelection().removeAllRanges();
    getSelection().addRange(range);
    showAnswer('log selected: press Ctrl+C to copy');
  }
});
$('#log-download').addEventListener('click', (e) => {
  const a = e.currentTarget;
  URL.revokeObjectURL(a.href);
  a.href = URL.createObjectURL(new Blob([log.text({ wallGaps: $('#log-gaps').checked })], { type: 'application/xml' }));
});

// ---- plot ----------------------------------------------------------------------------------

const plot = new StatePlot($('#plot'));
function buildLegend() {
  PLOT_SERIES.forEach(([, label, , colour], i) => {
    const l = document.createElement('label');
    const cb = document.createElement('input');
    cb.type = 'checkbox';
    cb.checked = true;
    cb.addEventListener('change', () => { plot.visible[i] = cb.checked; plot.draw(); });
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = colour;
    l.append(cb, sw, label);
    $('#plot-legend').append(l);
  });
}

// ---- timeline --------------------------------------------------------------------------------

const timeline = new TimelineView($('#timeline'));
$('#tl-play').addEventListener('click', () => {
  try {
    const id = nextId('clip');
    const speed = Number($('#tl-speed').value) || 1;
    const { documents, blockIds } = clipToBml(timeline.clip, id, { speed, amount: Number($('#tl-amount').value) });
    const mine = { start: null, speed };
    playback = mine;
    blockIds.forEach((b, i) => track(b, i === 0 ? $('#tl-play') : null, i === 0 ? {
      onStart: (t) => { mine.start = t; },
      onEnd: () => { if (playback === mine) { playback = null; timeline.setPlayhead(null); } },
    } : {}));
    for (const d of documents) send(d);
    timeline.message(`playing ${blockIds.length} block${blockIds.length > 1 ? 's' : ''}`);
  } catch (e) {
    timeline.message(e.message);
  }
});
$('#tl-export').addEventListener('click', () => {
  const { text, issues } = timeline.exportJson();
  $('#tl-json').value = text;
  const a = $('#tl-download');
  URL.revokeObjectURL(a.href);
  a.href = URL.createObjectURL(new Blob([text], { type: 'application/json' }));
  a.download = `${timeline.clip.name}.json`;
  a.hidden = false;
  $('#tl-issues').textContent = issues.length
    ? issues.map((i) => `${i.warning ? 'warning' : 'error'} ${i.field}: ${i.message}`).join('; ')
    : 'valid vagus-clip';
});
$('#tl-import').addEventListener('click', () => {
  try {
    const note = timeline.importJson($('#tl-json').value);
    $('#tl-issues').textContent = note ? `imported; ${note}` : 'imported';
  } catch (e) {
    $('#tl-issues').textContent = `cannot import: ${e.message}`;
  }
});

// ---- start -------------------------------------------------------------------------------------

buildAuSliders();
buildOtherSliders();
buildGazePad();
buildPresets();
buildLegend();
plot.draw();
// The stream starts after the page's load event (an MJPEG <img> that waits for its first
// frame would hold the event back) and only when the daemon renders.
const loaded = document.readyState === 'complete' ? Promise.resolve() : new Promise((r) => addEventListener('load', r, { once: true }));
connection.status().then(receiveStatus).catch(() => {}).finally(async () => {
  await loaded;
  if (daemon.rendering) startLiveView();
});
connection.connect();

// For scripts and tests: the panel's state, read-only.
window.vagusPanel = { log, pose, timeline, daemon, session, plot };
