// Live plot of the autonomic tones and effectors from the WebSocket state channel, over the
// last kPlotSeconds of the realizer's clock (virtual time included: the x axis is the
// daemon's time, not the browser's).

import { PLOT_SERIES } from './catalog.js';

export const kPlotSeconds = 10;
export const kMaxPlotSamples = 2000;  // a ring of state samples (20/s x 10 s needs 200)

export function readPath(obj, path) {
  let v = obj;
  for (const p of path.split('.')) v = v?.[p];
  return typeof v === 'number' ? v : NaN;
}

export class StatePlot {
  constructor(canvas, { seconds = kPlotSeconds } = {}) {
    this.canvas = canvas;
    this.seconds = seconds;
    this.samples = [];  // {time, values: [..PLOT_SERIES]}
    this.visible = PLOT_SERIES.map(() => true);
    this.pending = false;
  }

  add(state) {
    if (typeof state.time !== 'number') return;
    // A clock that went back (a restarted daemon) starts the plot again.
    const last = this.samples[this.samples.length - 1];
    if (last && state.time < last.time) this.samples = [];
    this.samples.push({ time: state.time, values: PLOT_SERIES.map(([k, , scale]) => readPath(state, k) * scale) });
    if (this.samples.length > kMaxPlotSamples) this.samples.splice(0, this.samples.length - kMaxPlotSamples);
    this.schedule();
  }

  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  draw() {
    const c = this.canvas, g = c.getContext('2d');
    const w = c.width, h = c.height, padL = 28, padB = 16, padT = 6;
    g.clearRect(0, 0, w, h);
    g.fillStyle = '#fff';
    g.fillRect(0, 0, w, h);
    g.strokeStyle = '#ddd';
    g.fillStyle = '#666';
    g.font = '10px sans-serif';
    for (const v of [0, 0.5, 1]) {
      const y = padT + (1 - v) * (h - padT - padB);
      g.beginPath(); g.moveTo(padL, y); g.lineTo(w, y); g.stroke();
      g.fillText(v.toFixed(1), 2, y + 3);
    }
    if (this.samples.length === 0) return;
    const tEnd = this.samples[this.samples.length - 1].time;
    const tStart = tEnd - this.seconds;
    g.fillText(`${tStart.toFixed(1)} s`, padL, h - 3);
    g.fillText(`${tEnd.toFixed(1)} s`, w - 40, h - 3);
    const x = (t) => padL + (t - tStart) / this.seconds * (w - padL);
    const y = (v) => padT + (1 - Math.min(1, Math.max(0, v))) * (h - padT - padB);
    PLOT_SERIES.forEach(([, , , colour], si) => {
      if (!this.visible[si]) return;
      g.strokeStyle = colour;
      g.lineWidth = 1.5;
      g.beginPath();
      let started = false;
      for (const s of this.samples) {
        if (s.time < tStart) continue;
        const v = s.values[si];
        if (!Number.isFinite(v)) { started = false; continue; }
        if (!started) { g.moveTo(x(s.time), y(v)); started = true; } else g.lineTo(x(s.time), y(v));
      }
      g.stroke();
    });
  }
}
