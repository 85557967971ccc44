// The key-frame timeline: tracks of keys, the curves between them, the clip JSON of
// docs/EXPRESSIONS.md ("format": "vagus-clip", version 1) and the BML that plays a clip
// without the daemon knowing it. Pure functions and plain objects: no DOM.
//
// Curves are those of the realizer's Clip::sample: before the first key the first value,
// after the last the last; `step` holds, `linear` interpolates, `bezier` is the cubic through
// the key, its `out` handle, the next key's `in` handle and the next key, with time as x
// (absent handles: flat, a third of the segment; a handle longer than its segment is shortened
// along its own slope).

import { block, element, num, isIdentifier } from './bml.js';

export const kClipFormat = 'vagus-clip';
export const kClipVersion = 1;
export const INTERPOLATIONS = ['step', 'linear', 'bezier'];
export const kMaxClipTracks = 512;         // as the realizer's ClipLibrary
export const kMaxKeysPerTrack = 100000;
export const kMinKeySpacing = 0.001;       // seconds between two keys of a track in the editor
// Per-key playback samples non-step segments this often (seconds); each sample is exact.
export const kPlaybackStep = 0.1;
export const kMaxBehavioursPerBlock = 250;  // under the daemon's default of 256
export const kMaxPlaybackBlocks = 16;
// A playback block other than the first must start at least this long after the first
// (real time: the documents arrive a few milliseconds apart).
export const kPlaybackChunkLead = 0.5;
// Longest tail of a falling transient past its piece, seconds (see intensityBehaviours).
export const kMaxReleaseTail = 1.0;
// Head tracks end with a return to straight ahead over this long (headDirectionShift persists).
export const kHeadReturnSeconds = 0.3;

export const TRACK_RANGES = {
  au: [0, 1], tone: [0, 100], effector: [0, 1], head: [-180, 180],
};
export const TONES = ['sympathetic', 'parasympathetic'];
export const HEAD_AXES = ['yaw', 'pitch', 'roll'];
export const SIDES = ['BOTH', 'LEFT', 'RIGHT'];
const EFFECTOR_NAMES = ['skinTone', 'pupil', 'scleraRedness', 'sweat', 'tearLine'];

// ---- model -------------------------------------------------------------------------------

// gaze: the clip's gaze keys ({time, target | position, interpolation}), kept from an
// imported clip and played, but not edited by the panel.
export function newClip(name = 'panel_clip') {
  return { name, description: '', tracks: [], gaze: [] };
}

// A track descriptor: {type: 'au', au, side} | {type: 'tone', tone} | {type: 'effector',
// effector} | {type: 'head', axis}. Returns the track (new or existing with that channel).
export function addTrack(clip, spec) {
  const t = normaliseTrackSpec(spec);
  const existing = clip.tracks.find((x) => trackKey(x) === trackKey(t));
  if (existing) return existing;
  if (clip.tracks.length >= kMaxClipTracks) throw new RangeError(`at most ${kMaxClipTracks} tracks`);
  const track = { ...t, interpolation: spec.interpolation ?? 'linear', keys: [] };
  clip.tracks.push(track);
  return track;
}

export function removeTrack(clip, track) {
  const i = clip.tracks.indexOf(track);
  if (i >= 0) clip.tracks.splice(i, 1);
}

function normaliseTrackSpec(spec) {
  switch (spec.type) {
    case 'au': {
      const au = Number(spec.au);
      if (!Number.isInteger(au) || au < 1 || au > 99) throw new RangeError(`AU ${spec.au} is not 1..99`);
      const side = spec.side ?? 'BOTH';
      if (!SIDES.includes(side)) throw new RangeError(`bad side ${side}`);
      return { type: 'au', au, side };
    }
    case 'tone':
      if (!TONES.includes(spec.tone)) throw new RangeError(`bad tone ${spec.tone}`);
      return { type: 'tone', tone: spec.tone };
    case 'effector':
      if (!EFFECTOR_NAMES.includes(spec.effector)) throw new RangeError(`bad effector ${spec.effector}`);
      return { type: 'effector', effector: spec.effector };
    case 'head':
      if (!HEAD_AXES.includes(spec.axis)) throw new RangeError(`bad head axis ${spec.axis}`);
      return { type: 'head', axis: spec.axis };
    default:
      throw new RangeError(`bad track type ${spec.type}`);
  }
}

// The channel a track drives, e.g. "au:12:BOTH", "tone:sympathetic".
export function trackKey(t) {
  switch (t.type) {
    case 'au': return `au:${t.au}:${t.side}`;
    case 'tone': return `tone:${t.tone}`;
    case 'effector': return `effector:${t.effector}`;
    default: return `head:${t.axis}`;
  }
}

export function trackLabel(t) {
  switch (t.type) {
    case 'au': return `AU${t.au}${t.side === 'BOTH' ? '' : ' ' + t.side.toLowerCase()}`;
    case 'tone': return t.tone;
    case 'effector': return t.effector;
    default: return `head ${t.axis} (deg)`;
  }
}

export function trackRange(t) { return TRACK_RANGES[t.type]; }

function clampValue(t, v) {
  const [lo, hi] = trackRange(t);
  return Math.min(hi, Math.max(lo, v));
}

// Adds a key (a key at the same time, within kMinKeySpacing, takes the new value). Returns
// the key's index.
export function addKey(track, time, value, options = {}) {
  if (!Number.isFinite(time) || !Number.isFinite(value)) throw new RangeError('key needs a finite time and value');
  if (track.keys.length >= kMaxKeysPerTrack) throw new RangeError(`at most ${kMaxKeysPerTrack} keys`);
  const t = Math.max(0, time);
  const same = track.keys.findIndex((k) => Math.abs(k.time - t) < kMinKeySpacing);
  if (same >= 0) {
    track.keys[same].value = clampValue(track, value);
    return same;
  }
  const key = { time: t, value: clampValue(track, value) };
  if (options.interpolation) key.interpolation = options.interpolation;
  let i = track.keys.findIndex((k) => k.time > t);
  if (i < 0) i = track.keys.length;
  track.keys.splice(i, 0, key);
  return i;
}

// Moves key i; its time stays strictly between its neighbours (kMinKeySpacing apart), so the
// order of keys never changes under a drag. Returns the key.
export function moveKey(track, i, time, value) {
  const k = track.keys[i];
  if (!k) throw new RangeError(`no key ${i}`);
  const lo = i > 0 ? track.keys[i - 1].time + kMinKeySpacing : 0;
  const hi = i + 1 < track.keys.length ? track.keys[i + 1].time - kMinKeySpacing : Infinity;
  if (Number.isFinite(time)) k.time = Math.min(hi, Math.max(lo, time));
  if (Number.isFinite(value)) k.value = clampValue(track, value);
  return k;
}

export function deleteKey(track, i) {
  if (i >= 0 && i < track.keys.length) track.keys.splice(i, 1);
}

export function clipDuration(clip) {
  let d = 0;
  for (const t of clip.tracks) for (const k of t.keys) d = Math.max(d, k.time);
  for (const g of clip.gaze ?? []) d = Math.max(d, g.time);
  return d;
}

// ---- curves ------------------------------------------------------------------------------

function segmentInterpolation(track, k) {
  return k.interpolation ?? track.interpolation ?? 'linear';
}

// The Bezier control points of segment k -> k+1, handles shortened to the segment.
function bezierControls(k0, k1) {
  const dt = k1.time - k0.time;
  let out = k0.out ? { ...k0.out } : { dt: dt / 3, dv: 0 };
  let inn = k1.in ? { ...k1.in } : { dt: -dt / 3, dv: 0 };
  if (out.dt > dt) { out = { dt, dv: out.dv * dt / out.dt }; }
  if (-inn.dt > dt) { inn = { dt: -dt, dv: inn.dv * dt / -inn.dt }; }
  return [
    [k0.time, k0.value], [k0.time + out.dt, k0.value + out.dv],
    [k1.time + inn.dt, k1.value + inn.dv], [k1.time, k1.value],
  ];
}

function cubic(a, b, c, d, s) {
  const u = 1 - s;
  return u * u * u * a + 3 * u * u * s * b + 3 * u * s * s * c + s * s * s * d;
}
function cubicDerivative(a, b, c, d, s) {
  const u = 1 - s;
  return 3 * u * u * (b - a) + 6 * u * s * (c - b) + 3 * s * s * (d - c);
}

// The curve parameter s whose x is t: Newton from the linear guess, bisection as fallback
// (x is monotonic because the handles stay inside the segment).
function solveBezierX(p, t) {
  const [x0, x1, x2, x3] = [p[0][0], p[1][0], p[2][0], p[3][0]];
  let s = (t - x0) / (x3 - x0);
  for (let i = 0; i < 8; ++i) {
    const x = cubic(x0, x1, x2, x3, s) - t;
    const dx = cubicDerivative(x0, x1, x2, x3, s);
    if (Math.abs(x) < 1e-9) return s;
    if (Math.abs(dx) < 1e-12) break;
    const next = s - x / dx;
    if (next < 0 || next > 1) break;
    s = next;
  }
  let lo = 0, hi = 1;
  for (let i = 0; i < 60; ++i) {
    s = 0.5 * (lo + hi);
    if (cubic(x0, x1, x2, x3, s) < t) lo = s; else hi = s;
  }
  return s;
}

// The track's value at clip time t.
export function sampleTrack(track, t) {
  const keys = track.keys;
  if (keys.length === 0) return undefined;
  if (t <= keys[0].time) return keys[0].value;
  const last = keys[keys.length - 1];
  if (t >= last.time) return last.value;
  let i = 0;
  while (keys[i + 1].time <= t) ++i;
  const k0 = keys[i], k1 = keys[i + 1];
  switch (segmentInterpolation(track, k0)) {
    case 'step': return k0.value;
    case 'bezier': {
      const p = bezierControls(k0, k1);
      const s = solveBezierX(p, t);
      return cubic(p[0][1], p[1][1], p[2][1], p[3][1], s);
    }
    default: {
      const x = (t - k0.time) / (k1.time - k0.time);
      return k0.value + (k1.value - k0.value) * x;
    }
  }
}

// ---- clip JSON ---------------------------------------------------------------------------

// The clip in the file format: keys with their interpolation where it differs from the
// track's, handles where given (only Bezier segments use them).
export function toClipJson(clip) {
  const out = { format: kClipFormat, version: kClipVersion, name: clip.name };
  if (clip.description) out.description = clip.description;
  out.tracks = clip.tracks.filter((t) => t.keys.length > 0).map((t) => {
    const head = { type: t.type };
    if (t.type === 'au') Object.assign(head, { au: t.au, side: t.side });
    if (t.type === 'tone') head.tone = t.tone;
    if (t.type === 'effector') head.effector = t.effector;
    if (t.type === 'head') head.axis = t.axis;
    head.interpolation = t.interpolation;
    head.keys = t.keys.map((k, i) => {
      const key = { time: round(k.time), value: round(k.value) };
      const interp = k.interpolation ?? t.interpolation;
      if (k.interpolation && k.interpolation !== t.interpolation) key.interpolation = k.interpolation;
      // A handle is written only where a Bezier segment uses it (else the reader warns).
      const prevBezier = i > 0 && (t.keys[i - 1].interpolation ?? t.interpolation) === 'bezier';
      if (k.in && prevBezier) key.in = { dt: round(Math.min(0, k.in.dt)), dv: round(k.in.dv) };
      if (k.out && interp === 'bezier' && i + 1 < t.keys.length) key.out = { dt: round(Math.max(0, k.out.dt)), dv: round(k.out.dv) };
      return key;
    });
    return head;
  });
  if (clip.gaze?.length) out.gaze = clip.gaze.map((g) => ({ ...g }));
  return out;
}

function round(v) { return Math.round(v * 1e6) / 1e6; }

// Reads a clip JSON object (as toClipJson writes, or a shipped clip) into the editor's model.
// Gaze keys are not edited by the panel: they are reported and left out.
export function fromClipJson(json) {
  const issues = validateClipJson(json).filter((i) => !i.warning);
  if (issues.length) throw new RangeError(issues.map((i) => `${i.field}: ${i.message}`).join('; '));
  const clip = newClip(json.name ?? 'clip');
  clip.description = json.description ?? '';
  clip.gaze = (json.gaze ?? []).map((g) => ({ ...g, ...(g.position ? { position: [...g.position] } : {}) }));
  for (const t of json.tracks) {
    const track = addTrack(clip, { ...t, interpolation: t.interpolation ?? 'linear' });
    track.keys = t.keys.map((k) => {
      const key = { time: k.time, value: k.value };
      if (k.interpolation) key.interpolation = k.interpolation;
      if (k.in) key.in = { ...k.in };
      if (k.out) key.out = { ...k.out };
      return key;
    });
  }
  return clip;
}

// The checks of the realizer's clip reader (docs/EXPRESSIONS.md): each issue is
// {field (JSON pointer), message, warning}.
export function validateClipJson(json) {
  const issues = [];
  const err = (field, message) => issues.push({ field, message, warning: false });
  const warn = (field, message) => issues.push({ field, message, warning: true });
  if (typeof json !== 'object' || json === null || Array.isArray(json)) {
    err('', 'a clip is a JSON object');
    return issues;
  }
  if (json.format !== kClipFormat) err('/format', `must be "${kClipFormat}"`);
  if (json.version !== kClipVersion) err('/version', `must be ${kClipVersion}`);
  if (json.name !== undefined && (typeof json.name !== 'string' || json.name === '')) err('/name', 'must be a non-empty string');
  if (!Array.isArray(json.tracks)) {
    err('/tracks', 'must be an array');
    return issues;
  }
  if (json.tracks.length > kMaxClipTracks) err('/tracks', `more than ${kMaxClipTracks} tracks`);
  const known = new Set(['format', 'version', 'name', 'description', 'tracks', 'gaze']);
  for (const k of Object.keys(json)) if (!known.has(k)) warn(`/${k}`, 'unknown field');
  if (json.gaze !== undefined) {
    if (!Array.isArray(json.gaze)) err('/gaze', 'must be an array');
    else {
      if (json.gaze.length > kMaxKeysPerTrack) err('/gaze', `more than ${kMaxKeysPerTrack} keys`);
      let prev = -Infinity;
      json.gaze.forEach((g, gi) => {
        const at = `/gaze/${gi}`;
        if (typeof g?.time !== 'number' || !Number.isFinite(g.time) || g.time < 0) err(`${at}/time`, 'must be a number >= 0');
        else if (g.time <= prev) err(`${at}/time`, 'must be later than the previous key');
        else prev = g.time;
        const hasTarget = typeof g?.target === 'string' && g.target !== '';
        const hasPosition = Array.isArray(g?.position) && g.position.length === 3 && g.position.every(Number.isFinite);
        if (hasTarget === hasPosition) err(at, 'needs exactly one of target (a name) or position ([x, y, z])');
        if (g?.interpolation !== undefined && !['step', 'linear'].includes(g.interpolation)) err(`${at}/interpolation`, 'must be step or linear');
        if (g?.interpolation === 'linear' && hasTarget) err(`${at}/interpolation`, 'linear needs a position (point to point only)');
      });
    }
  }
  const seen = new Set();
  json.tracks.forEach((t, ti) => {
    const at = `/tracks/${ti}`;
    let spec;
    try {
      spec = normaliseTrackSpec(t);
    } catch (e) {
      err(at, e.message);
      return;
    }
    if (seen.has(trackKey(spec))) err(at, `a second track for ${trackKey(spec)}`);
    seen.add(trackKey(spec));
    if (t.interpolation !== undefined && !INTERPOLATIONS.includes(t.interpolation)) err(`${at}/interpolation`, 'must be step, linear or bezier');
    if (!Array.isArray(t.keys) || t.keys.length === 0) {
      err(`${at}/keys`, 'must be a non-empty array');
      return;
    }
    if (t.keys.length > kMaxKeysPerTrack) err(`${at}/keys`, `more than ${kMaxKeysPerTrack} keys`);
    const [lo, hi] = TRACK_RANGES[spec.type];
    let prev = -Infinity;
    t.keys.forEach((k, ki) => {
      const kat = `${at}/keys/${ki}`;
      if (typeof k.time !== 'number' || !Number.isFinite(k.time) || k.time < 0) err(`${kat}/time`, 'must be a number >= 0');
      else if (k.time <= prev) err(`${kat}/time`, 'must be later than the previous key');
      else prev = k.time;
      if (typeof k.value !== 'number' || !Number.isFinite(k.value)) err(`${kat}/value`, 'must be a number');
      else if (k.value < lo || k.value > hi) err(`${kat}/value`, `value ${k.value} outside ${lo} .. ${hi}`);
      if (k.interpolation !== undefined && !INTERPOLATIONS.includes(k.interpolation)) err(`${kat}/interpolation`, 'must be step, linear or bezier');
      if (k.out !== undefined && !(k.out.dt >= 0 && Number.isFinite(k.out.dv))) err(`${kat}/out`, 'needs dt >= 0 and a number dv');
      if (k.in !== undefined && !(k.in.dt <= 0 && Number.isFinite(k.in.dv))) err(`${kat}/in`, 'needs dt <= 0 and a number dv');
    });
  });
  return issues;
}

// ---- playing a clip as BML -----------------------------------------------------------------

// The track as pieces between exact samples: [{t0, t1, a, b, hold}] covering 0 .. duration.
// Step segments are one held piece; other segments are cut every kPlaybackStep.
export function trackPieces(track, duration, step = kPlaybackStep) {
  const keys = track.keys;
  if (keys.length === 0) return [];
  const pieces = [];
  const push = (t0, t1, a, b, hold) => { if (t1 - t0 > 1e-9) pieces.push({ t0, t1, a, b, hold }); };
  push(0, keys[0].time, keys[0].value, keys[0].value, true);
  for (let i = 0; i + 1 < keys.length; ++i) {
    const k0 = keys[i], k1 = keys[i + 1];
    if (segmentInterpolation(track, k0) === 'step') {
      push(k0.time, k1.time, k0.value, k0.value, true);
      continue;
    }
    const n = Math.max(1, Math.ceil((k1.time - k0.time) / step - 1e-9));
    let ta = k0.time, va = k0.value;
    for (let j = 1; j <= n; ++j) {
      const tb = j === n ? k1.time : k0.time + (k1.time - k0.time) * j / n;
      const vb = j === n ? k1.value : sampleTrack(track, tb);
      push(ta, tb, va, vb, Math.abs(vb - va) < 1e-6);
      ta = tb; va = vb;
    }
  }
  const last = keys[keys.length - 1];
  push(last.time, duration, last.value, last.value, true);
  return mergeHolds(pieces);
}

function mergeHolds(pieces) {
  const out = [];
  for (const p of pieces) {
    const q = out[out.length - 1];
    if (q && q.hold && p.hold && Math.abs(q.a - p.a) < 1e-6) q.t1 = p.t1;
    else out.push({ ...p });
  }
  return out;
}

// x in 0..1 with smoothstep(x) = y (bisection: smoothstep is monotonic).
export function smoothstepInverse(y) {
  if (y <= 0) return 0;
  if (y >= 1) return 1;
  let lo = 0, hi = 1;
  for (let i = 0; i < 50; ++i) {
    const x = 0.5 * (lo + hi);
    if (x * x * (3 - 2 * x) < y) lo = x; else hi = x;
  }
  return 0.5 * (lo + hi);
}

// Behaviours for one intensity track (AU or tone). Channels take the largest request, so a
// piece from a to b is a hold at min(a, b) plus a transient: rising, an attack to b timed to
// pass a exactly at the piece's start (it starts earlier, below a); falling, a release from a
// timed to pass b exactly at the piece's end (it ends later, below b). Continuous, exact at
// every sample, monotonic in between. A release's tail (below the curve) lasts at most
// kMaxReleaseTail past its piece, so after the clip's last key the channel fades within it.
function intensityBehaviours(track, pieces, idBase, tm) {
  const out = [];
  const make = (suffix, amount, t0, peak, relax, t1) => {
    const id = `${idBase}_${suffix}`;
    const times = { start: tm(t0), attackPeak: tm(peak), relax: tm(relax), end: tm(t1) };
    if (track.type === 'au')
      return { t0, el: element('ext:faceFacs', { id, au: track.au, side: track.side, amount, ...times }) };
    return { t0, el: element('vg:ans', { id, [track.tone]: amount, ...times }) };
  };
  pieces.forEach((p, i) => {
    // An AU at 0 needs no behaviour (nothing else raises it); a tone at 0 does (it holds the
    // tone down against the pose's shift, as the clip would).
    const lo = Math.min(p.a, p.b);
    if (lo > 0 || (p.hold && track.type !== 'au')) out.push(make(`${i}h`, lo, p.t0, p.t0, p.t1, p.t1));
    if (p.hold) return;
    const span = p.t1 - p.t0;
    if (p.b > p.a) {
      const x0 = smoothstepInverse(p.a / p.b);
      const start = Math.max(0, p.t1 - span / Math.max(1e-6, 1 - x0));
      out.push(make(`${i}r`, p.b, start, p.t1, p.t1, p.t1));
    } else {
      const x1 = smoothstepInverse(1 - p.b / p.a);
      const stop = Math.min(p.t1 + kMaxReleaseTail, p.t0 + span / Math.max(1e-6, x1));
      out.push(make(`${i}f`, p.a, p.t0, p.t0, p.t0, stop));
    }
  });
  return out;
}

// Effectors are value channels (the behaviour started last wins, from the value the effector
// had at its start): one vg:effector per piece, reaching b at the piece's end.
function effectorBehaviours(track, pieces, idBase, tm) {
  return pieces.map((p, i) => ({
    t0: p.t0,
    el: element('vg:effector', {
      id: `${idBase}_${i}`, name: track.effector, value: p.b,
      start: tm(p.t0), attackPeak: tm(p.hold ? p.t0 : p.t1), relax: tm(p.t1), end: tm(p.t1),
    }),
  }));
}

// Head tracks: one headDirectionShift per sample time carrying all three axes (a shift
// persists, so the last one turns the head back to straight ahead).
function headBehaviours(tracks, duration, step, idBase, tm) {
  const times = new Set([0]);
  for (const t of tracks) for (const p of trackPieces(t, duration, step)) { times.add(p.t0); times.add(p.t1); }
  const sorted = [...times].sort((a, b) => a - b);
  const value = (axis, t) => {
    const track = tracks.find((x) => x.axis === axis);
    return track ? sampleTrack(track, t) : 0;
  };
  const out = [];
  for (let i = 0; i + 1 < sorted.length; ++i) {
    const t0 = sorted[i], t1 = sorted[i + 1];
    out.push({
      t0,
      el: element('headDirectionShift', {
        id: `${idBase}_${i}`, yaw: value('yaw', t1), pitch: value('pitch', t1), roll: value('roll', t1),
        start: tm(t0), end: tm(t1),
      }),
    });
  }
  out.push({
    t0: duration,
    el: element('headDirectionShift', {
      id: `${idBase}_return`, yaw: 0, pitch: 0, roll: 0, start: tm(duration), end: tm(duration + kHeadReturnSeconds),
    }),
  });
  return out;
}

// Gaze keys: a gazeShift at each key's time, to the named target or to a point registered
// with vg:target (a linear segment plays as a shift at each key: the eyes saccade between
// fixations in any case).
function gazeBehaviours(keys, tm) {
  const out = [];
  keys.forEach((g, i) => {
    let target = g.target;
    if (!target) {
      target = `gaze${i}`;
      out.push({ t0: g.time, el: element('vg:target', { id: target, position: g.position.map((v) => num(v)).join(' ') }) });
    }
    out.push({ t0: g.time, el: element('gazeShift', { id: `gaze${i}_look`, target, start: tm(g.time) }) });
  });
  return out;
}

// The clip as BML documents: {documents: [xml...], blockIds, duration}. The first block holds
// `<wait id="clip">` over the clip's span (its start and end are the clip's); the rest, needed
// only when one block would pass the behaviour limit, place their behaviours relative to that
// wait (`ID:clip:start+T`), so every block keeps the clip's timing exactly.
export function clipToBml(clip, blockId, { speed = 1, amount = 1, step = kPlaybackStep, characterId } = {}) {
  if (!isIdentifier(blockId)) throw new RangeError(`bad block id ${blockId}`);
  const duration = clipDuration(clip);
  const tracks = clip.tracks.filter((t) => t.keys.length > 0);
  const gaze = clip.gaze ?? [];
  if (tracks.length === 0 && gaze.length === 0) throw new RangeError('the clip has no keys');
  const s = Math.min(100, Math.max(0.01, speed));
  const a = Math.min(1, Math.max(0, amount));
  const behaviours = [];
  // Times are clip times; each block maps them to its own references below.
  const collect = (tm) => {
    const all = [];
    tracks.forEach((t, ti) => {
      if (t.type === 'head') return;
      const scaled = { ...t, keys: t.keys.map((k) => ({ ...k, value: scaleValue(t, k.value, a) })) };
      const pieces = trackPieces(scaled, duration, step);
      const idBase = `t${ti}`;
      if (t.type === 'effector') all.push(...effectorBehaviours(scaled, pieces, idBase, tm));
      else all.push(...intensityBehaviours(scaled, pieces, idBase, tm));
    });
    const head = tracks.filter((t) => t.type === 'head')
      .map((t) => ({ ...t, keys: t.keys.map((k) => ({ ...k, value: k.value * a })) }));
    if (head.length) all.push(...headBehaviours(head, duration, step, 'head', tm));
    all.push(...gazeBehaviours(gaze, tm));
    return all;
  };
  // First pass only to count and order; the real text depends on the block.
  behaviours.push(...collect((t) => t / s));
  behaviours.sort((x, y) => x.t0 - y.t0);
  const ids = [];
  const chunks = [];
  let current = [];
  for (const b of behaviours) {
    const limit = chunks.length === 0 ? kMaxBehavioursPerBlock - 1 : kMaxBehavioursPerBlock;
    if (current.length >= limit) { chunks.push(current); current = []; }
    current.push(b);
  }
  if (current.length) chunks.push(current);
  if (chunks.length > kMaxPlaybackBlocks)
    throw new RangeError(`the clip needs ${chunks.length} blocks (limit ${kMaxPlaybackBlocks}): export it and play it with vg:animation`);
  const documents = [];
  chunks.forEach((chunk, ci) => {
    const id = ci === 0 ? blockId : `${blockId}_${ci}`;
    ids.push(id);
    if (ci > 0 && chunk[0].t0 / s < kPlaybackChunkLead)
      throw new RangeError(`more than ${kMaxBehavioursPerBlock} behaviours in the first ${kPlaybackChunkLead} s: use fewer tracks or a larger step`);
    // Re-emit this chunk's behaviours with the block's own time mapping.
    const tm = ci === 0 ? (t) => t / s : (t) => `${blockId}:clip:start+${num(t / s)}`;
    const wanted = new Set(chunk.map((b) => b.el.match(/ id="([^"]*)"/)[1]));
    const els = collect(tm).filter((b) => wanted.has(b.el.match(/ id="([^"]*)"/)[1])).map((b) => b.el);
    if (ci === 0) els.unshift(element('wait', { id: 'clip', start: 0, end: duration / s }));
    documents.push(block(id, els, { characterId }));
  });
  return { documents, blockIds: ids, duration: duration / s };
}

// The clip's `amount` as the realizer applies it: AUs, tones and head angles scale, effectors
// scale about their neutral value.
function scaleValue(track, v, a) {
  if (track.type !== 'effector') return v * a;
  const neutral = ['skinTone', 'pupil', 'scleraRedness'].includes(track.effector) ? 0.5 : 0;
  return neutral + (v - neutral) * a;
}
