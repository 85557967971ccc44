// The key-frame timeline editor: a track list, a curve canvas for the selected track (click
// to add a key, drag to move, keyboard too) and a key table with every field editable, so the
// whole editor works without a mouse. The model and the curves are clip.js.

import {
  newClip, addTrack, removeTrack, addKey, moveKey, deleteKey, sampleTrack, trackLabel,
  trackRange, clipDuration, toClipJson, validateClipJson, fromClipJson, INTERPOLATIONS,
} from './clip.js';

export const kDefaultViewSeconds = 4;  // the canvas shows at least this much clip time
const kKeyRadius = 5;                   // pixels: a key's dot and its pick radius
const kNudgeSeconds = 0.05;             // arrow keys move a key this far in time...
const kNudgeFraction = 0.01;            // ...or this fraction of the track's range in value

// The default handle length of key i on the given side: a third of its segment.
function defaultHandle(track, i, which) {
  const keys = track.keys;
  const j = which === 'in' ? i - 1 : i + 1;
  return keys[j] ? Math.abs(keys[i].time - keys[j].time) / 3 : 0.1;
}

export class TimelineView {
  constructor(root, { onChange } = {}) {
    this.root = root;
    this.clip = newClip();
    this.track = null;
    this.selected = -1;
    this.onChange = onChange;
    this.canvas = root.querySelector('#tl-canvas');
    this.drag = null;
    this.playhead = null;  // clip time of a running playback, or null
    this.bind();
    this.refresh();
  }

  $(sel) { return this.root.querySelector(sel); }

  bind() {
    this.$('#tl-add-track').addEventListener('click', () => this.addTrackFromForm());
    this.$('#tl-remove-track').addEventListener('click', () => {
      if (!this.track) return;
      removeTrack(this.clip, this.track);
      this.track = this.clip.tracks[0] ?? null;
      this.selected = -1;
      this.changed();
    });
    this.$('#tl-track-type').addEventListener('change', () => this.updateTypeFields());
    this.$('#tl-tracks').addEventListener('change', (e) => {
      this.track = this.clip.tracks[Number(e.target.value)] ?? null;
      this.selected = -1;
      this.refresh();
    });
    this.$('#tl-track-interp').addEventListener('change', (e) => {
      if (!this.track) return;
      this.track.interpolation = e.target.value;
      this.changed();
    });
    this.$('#tl-name').addEventListener('change', (e) => {
      const name = e.target.value.trim();
      if (name) this.clip.name = name;
      this.changed();
    });
    const c = this.canvas;
    c.addEventListener('pointerdown', (e) => this.pointerDown(e));
    c.addEventListener('pointermove', (e) => this.pointerMove(e));
    c.addEventListener('pointerup', () => { this.drag = null; });
    c.addEventListener('keydown', (e) => this.keyDown(e));
    this.$('#tl-add-key').addEventListener('click', () => {
      if (!this.track) return;
      const t = Number(this.$('#tl-new-time').value), v = Number(this.$('#tl-new-value').value);
      if (!Number.isFinite(t) || !Number.isFinite(v)) return;
      this.selected = addKey(this.track, t, v);
      this.changed();
    });
    this.updateTypeFields();
  }

  updateTypeFields() {
    const type = this.$('#tl-track-type').value;
    for (const el of this.root.querySelectorAll('[data-track-type]'))
      el.hidden = el.dataset.trackType !== type;
  }

  addTrackFromForm() {
    const type = this.$('#tl-track-type').value;
    const spec = { type };
    if (type === 'au') { spec.au = Number(this.$('#tl-au').value); spec.side = this.$('#tl-side').value; }
    if (type === 'tone') spec.tone = this.$('#tl-tone').value;
    if (type === 'effector') spec.effector = this.$('#tl-effector').value;
    if (type === 'head') spec.axis = this.$('#tl-axis').value;
    try {
      this.track = addTrack(this.clip, spec);
      this.selected = -1;
      this.message('');
    } catch (e) {
      this.message(e.message);
    }
    this.changed();
  }

  message(text) { this.$('#tl-message').textContent = text; }

  changed() {
    this.refresh();
    this.onChange?.(this.clip);
  }

  // ---- geometry ----
  viewSeconds() { return Math.max(kDefaultViewSeconds, Math.ceil(clipDuration(this.clip) + 1)); }
  pad() { return { l: 34, r: 8, t: 8, b: 18 }; }
  toX(t) { const p = this.pad(); return p.l + t / this.viewSeconds() * (this.canvas.width - p.l - p.r); }
  toY(v) {
    const p = this.pad(), [lo, hi] = trackRange(this.track);
    return p.t + (1 - (v - lo) / (hi - lo)) * (this.canvas.height - p.t - p.b);
  }
  fromX(x) { const p = this.pad(); return (x - p.l) / (this.canvas.width - p.l - p.r) * this.viewSeconds(); }
  fromY(y) {
    const p = this.pad(), [lo, hi] = trackRange(this.track);
    return lo + (1 - (y - p.t) / (this.canvas.height - p.t - p.b)) * (hi - lo);
  }
  eventPoint(e) {
    const r = this.canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * this.canvas.width / r.width, (e.clientY - r.top) * this.canvas.height / r.height];
  }

  pointerDown(e) {
    if (!this.track) return;
    this.canvas.focus();
    const [x, y] = this.eventPoint(e);
    const hit = this.track.keys.findIndex((k) => Math.hypot(this.toX(k.time) - x, this.toY(k.value) - y) <= kKeyRadius + 2);
    if (hit >= 0) {
      this.selected = hit;
    } else {
      this.selected = addKey(this.track, Math.max(0, this.fromX(x)), this.fromY(y));
      this.onChange?.(this.clip);
    }
    this.drag = { index: this.selected };
    this.canvas.setPointerCapture?.(e.pointerId);
    this.refresh();
  }

  pointerMove(e) {
    if (!this.drag || !this.track) return;
    const [x, y] = this.eventPoint(e);
    moveKey(this.track, this.drag.index, Math.max(0, this.fromX(x)), this.fromY(y));
    this.changed();
  }

  keyDown(e) {
    if (!this.track) return;
    const keys = this.track.keys;
    const [lo, hi] = trackRange(this.track);
    const k = keys[this.selected];
    let handled = true;
    switch (e.key) {
      case 'ArrowLeft': if (k) moveKey(this.track, this.selected, k.time - kNudgeSeconds, NaN); break;
      case 'ArrowRight': if (k) moveKey(this.track, this.selected, k.time + kNudgeSeconds, NaN); break;
      case 'ArrowUp': if (k) moveKey(this.track, this.selected, NaN, k.value + kNudgeFraction * (hi - lo)); break;
      case 'ArrowDown': if (k) moveKey(this.track, this.selected, NaN, k.value - kNudgeFraction * (hi - lo)); break;
      case 'Delete': case 'Backspace': if (k) { deleteKey(this.track, this.selected); this.selected = Math.min(this.selected, keys.length - 1); } break;
      case 'PageDown': case ']': this.selected = Math.min(keys.length - 1, this.selected + 1); break;
      case 'PageUp': case '[': this.selected = Math.max(0, this.selected - 1); break;
      case 'Insert': case '+': {
        const t = k ? k.time + 0.5 : 0;
        this.selected = addKey(this.track, t, sampleTrack(this.track, t) ?? lo);
        break;
      }
      default: handled = false;
    }
    if (handled) { e.preventDefault(); this.changed(); }
  }

  // ---- drawing and the forms ----
  refresh() {
    const list = this.$('#tl-tracks');
    list.replaceChildren(...this.clip.tracks.map((t, i) => {
      const o = document.createElement('option');
      o.value = String(i);
      o.textContent = `${trackLabel(t)} (${t.keys.length} keys)`;
      o.selected = t === this.track;
      return o;
    }));
    this.$('#tl-track-interp').value = this.track?.interpolation ?? 'linear';
    this.$('#tl-track-interp').disabled = !this.track;
    this.$('#tl-remove-track').disabled = !this.track;
    this.$('#tl-add-key').disabled = !this.track;
    this.$('#tl-name').value = this.clip.name;
    this.$('#tl-duration').textContent = `${clipDuration(this.clip).toFixed(2)} s`;
    const gaze = this.clip.gaze?.length ?? 0;
    this.$('#tl-gaze').textContent = gaze ? `${gaze} gaze keys (kept from the imported clip, exported and played, not edited here)` : '';
    this.canvas.setAttribute('aria-label', this.track
      ? `Curve of ${trackLabel(this.track)}: ${this.track.keys.length} keys` +
        (this.selected >= 0 ? `, key ${this.selected + 1} selected at ${this.track.keys[this.selected].time.toFixed(2)} s, value ${this.track.keys[this.selected].value.toFixed(3)}` : '') +
        '. Click to add a key, drag to move; arrows move the selected key, Delete removes it, [ and ] select keys, + adds one.'
      : 'Curve editor: add a track first');
    this.drawCurve();
    this.drawKeyTable();
  }

  // Shows where a playing clip is (clip seconds), or hides the marker (null).
  setPlayhead(t) {
    if (t === this.playhead) return;
    this.playhead = t;
    this.drawCurve();
  }

  drawCurve() {
    const c = this.canvas, g = c.getContext('2d');
    g.fillStyle = '#fff';
    g.fillRect(0, 0, c.width, c.height);
    g.fillStyle = '#666';
    g.font = '10px sans-serif';
    g.strokeStyle = '#e4e4e4';
    const secs = this.viewSeconds();
    for (let s = 0; s <= secs; ++s) {
      const x = this.toX(s);
      g.beginPath(); g.moveTo(x, 0); g.lineTo(x, c.height - 14); g.stroke();
      g.fillText(`${s}s`, x - 4, c.height - 3);
    }
    if (!this.track) {
      g.fillText('Add a track to edit its curve', 40, c.height / 2);
      return;
    }
    const [lo, hi] = trackRange(this.track);
    g.fillText(String(hi), 2, this.toY(hi) + 8);
    g.fillText(String(lo), 2, this.toY(lo));
    if (this.track.keys.length) {
      g.strokeStyle = '#2b7bb9';
      g.lineWidth = 2;
      g.beginPath();
      let started = false;
      for (let i = 0; i <= c.width; ++i) {
        const t = this.fromX(i);
        if (t < 0) continue;
        const y = this.toY(sampleTrack(this.track, t));
        if (started) g.lineTo(i, y); else { g.moveTo(i, y); started = true; }
      }
      g.stroke();
    }
    if (this.playhead !== null) {
      g.strokeStyle = '#f0ad4e';
      g.lineWidth = 2;
      const x = this.toX(this.playhead);
      g.beginPath(); g.moveTo(x, 0); g.lineTo(x, c.height - 14); g.stroke();
    }
    this.track.keys.forEach((k, i) => {
      g.beginPath();
      g.arc(this.toX(k.time), this.toY(k.value), kKeyRadius, 0, 2 * Math.PI);
      g.fillStyle = i === this.selected ? '#d9534f' : '#222';
      g.fill();
    });
  }

  drawKeyTable() {
    const body = this.$('#tl-keys tbody');
    if (!this.track) { body.replaceChildren(); return; }
    const track = this.track;
    body.replaceChildren(...track.keys.map((k, i) => {
      const tr = document.createElement('tr');
      if (i === this.selected) tr.className = 'selected';
      const cell = (child) => { const td = document.createElement('td'); td.append(child); tr.append(td); return child; };
      const input = (label, value, step, apply) => {
        const el = document.createElement('input');
        el.type = 'number';
        el.step = String(step);
        el.value = String(Math.round(value * 1e4) / 1e4);
        el.setAttribute('aria-label', `${label} of key ${i + 1}`);
        el.addEventListener('change', () => { const v = Number(el.value); if (Number.isFinite(v)) { apply(v); this.selected = i; this.changed(); } });
        return cell(el);
      };
      input('Time', k.time, 0.05, (v) => moveKey(track, i, v, NaN));
      input('Value', k.value, track.type === 'au' || track.type === 'effector' ? 0.01 : 1, (v) => moveKey(track, i, NaN, v));
      const sel = document.createElement('select');
      sel.setAttribute('aria-label', `Interpolation leaving key ${i + 1}`);
      for (const name of ['(track)', ...INTERPOLATIONS]) {
        const o = document.createElement('option');
        o.value = name === '(track)' ? '' : name;
        o.textContent = name;
        sel.append(o);
      }
      sel.value = k.interpolation ?? '';
      sel.addEventListener('change', () => {
        if (sel.value) k.interpolation = sel.value; else delete k.interpolation;
        this.selected = i;
        this.changed();
      });
      cell(sel);
      // Bezier handles: empty means the default (flat, a third of the segment); clearing
      // both fields of a handle removes it.
      const handle = (which, field, step, sign) => {
        const el = document.createElement('input');
        el.type = 'number';
        el.step = String(step);
        el.placeholder = 'auto';
        const h = k[which];
        el.value = h ? String(Math.round(h[field] * 1e4) / 1e4) : '';
        el.setAttribute('aria-label', `${which} handle ${field} of key ${i + 1}`);
        el.addEventListener('change', () => {
          if (el.value === '') {
            if (k[which]) {
              const other = field === 'dt' ? 'dv' : 'dt';
              const otherInput = tr.querySelector(`[data-handle="${which}-${other}"]`);
              if (!otherInput || otherInput.value === '') delete k[which];
            }
          } else {
            const v = Number(el.value);
            if (!Number.isFinite(v)) return;
            const cur = k[which] ?? { dt: sign * defaultHandle(track, i, which), dv: 0 };
            cur[field] = field === 'dt' ? sign * Math.abs(v) : v;
            k[which] = cur;
          }
          this.selected = i;
          this.changed();
        });
        el.dataset.handle = `${which}-${field}`;
        cell(el);
      };
      handle('in', 'dt', 0.05, -1); handle('in', 'dv', 0.01, 1);
      handle('out', 'dt', 0.05, 1); handle('out', 'dv', 0.01, 1);
      const del = document.createElement('button');
      del.type = 'button';
      del.textContent = 'Delete';
      del.setAttribute('aria-label', `Delete key ${i + 1}`);
      del.addEventListener('click', () => { deleteKey(track, i); this.selected = -1; this.changed(); });
      cell(del);
      return tr;
    }));
  }

  exportJson() {
    const json = toClipJson(this.clip);
    const issues = validateClipJson(json);
    return { json, text: JSON.stringify(json, null, 2) + '\n', issues };
  }

  importJson(text) {
    const json = JSON.parse(text);
    this.clip = fromClipJson(json);
    this.track = this.clip.tracks[0] ?? null;
    this.selected = -1;
    this.changed();
    return '';
  }
}
