// BML documents and <?vagus ...?> instructions the panel sends, and the feedback it reads.
// Pure functions (no DOM, no network), so node's test runner checks them directly.
//
// Every control of the panel ends up here: the panel never changes the face any other way,
// so the log of what these functions produced replays a session (docs/PANEL.md).

export const NS_CORE = 'http://www.bml-initiative.org/bml/bml-1.0';
export const NS_EXT = 'http://www.bml-initiative.org/bml/coreextensions-1.0';
export const NS_VG = 'urn:vagus:bml:1.0';

// Transition of the tones to a new slider value (vg:ansShift), seconds.
export const kToneShiftSeconds = 0.3;
// Transition of an AU, a directly set effector, the light or the tears to a new slider value
// (vg:faceFacsShift, vg:effectorShift, vg:lightShift, vg:tearsShift), seconds: the pose interval of a dragged slider (main.js kPoseIntervalMs),
// so that the shifts sent while dragging follow on from one another.
export const kPoseShiftSeconds = 0.1;
// A gaze pad click turns the eyes with a gazeShift to a point this far in front of the face
// (metres, +Z toward the viewer; the built-in `camera` target sits at 0.6 m).
export const kGazePlaneZ = 0.6;
// Half extent of the gaze pad in metres at kGazePlaneZ (x: the character's left is +X).
export const kGazePadHalfWidth = 0.4;
export const kGazePadHalfHeight = 0.3;

export const EFFECTORS = ['skinTone', 'pupil', 'scleraRedness', 'sweat', 'tearLine'];
export const EFFECTOR_NEUTRAL = { skinTone: 0.5, pupil: 0.5, scleraRedness: 0.5, sweat: 0, tearLine: 0 };
export const EMOTIONS = ['happiness', 'sadness', 'surprise', 'fear', 'anger', 'disgust', 'contempt'];
export const kDefaultLuminance = 100;  // cd/m2, the realizer's default scene
export const kMaxLuminance = 1e5;      // cd/m2, the parser's limit
export const kMaxTearFrequency = 10;   // tears per second, the parser's limit

// XML attribute value escaping (text content uses the same set).
export function escapeXml(text) {
  return String(text).replace(/[<>&"']/g, (c) => ({
    '<': '&lt;', '>': '&gt;', '&': '&amp;', '"': '&quot;', "'": '&apos;',
  })[c]);
}

// Numbers as the parser reads them: no exponent, no trailing zeros, at most 6 decimals.
export function num(value, decimals = 6) {
  if (!Number.isFinite(value)) throw new RangeError(`not a finite number: ${value}`);
  let s = value.toFixed(decimals);
  if (s.includes('.')) s = s.replace(/0+$/, '').replace(/\.$/, '');
  return s === '-0' ? '0' : s;
}

// A block id: letters, digits and underscores (sync references split on ':').
export function isIdentifier(id) {
  return typeof id === 'string' && /^[A-Za-z_][A-Za-z0-9_]*$/.test(id);
}

function attrs(map) {
  return Object.entries(map)
    .filter(([, v]) => v !== undefined && v !== null)
    .map(([k, v]) => ` ${k}="${escapeXml(typeof v === 'number' ? num(v) : v)}"`)
    .join('');
}

// One behaviour element: `name` may carry a prefix (ext:, vg:).
export function element(name, attributes) {
  return `<${name}${attrs(attributes)}/>`;
}

// A whole document: the three namespaces the panel uses, one behaviour per line.
export function block(id, behaviours, { composition = 'MERGE', characterId } = {}) {
  if (!isIdentifier(id)) throw new RangeError(`bad block id: ${id}`);
  const head = `<bml xmlns="${NS_CORE}" xmlns:ext="${NS_EXT}" xmlns:vg="${NS_VG}"` +
    attrs({ id, characterId, composition }) + '>';
  return [head, ...behaviours.map((b) => '  ' + b), '</bml>'].join('\n');
}

export function instruction(text) {
  if (/\?>/.test(text)) throw new RangeError('an instruction cannot contain "?>"');
  return `<?vagus ${text}?>`;
}
export const advance = (seconds) => instruction(`advance ${num(Math.max(0, seconds))}`);
export const timeQuery = () => instruction('time');
export const statusQuery = () => instruction('status');
// The daemon checks the paths (a still ends in .png, a recording in .mp4) and answers a bad
// one with a warning, which the panel shows.
export function still(path) {
  if (!path.trim()) throw new RangeError('a still needs a path');
  return instruction(`still ${path.trim()}`);
}
export function recordStart(path) {
  if (!path.trim()) throw new RangeError('a recording needs a path');
  return instruction(`record start ${path.trim()}`);
}
export const recordStop = () => instruction('record stop');
// The performance as a key-frame clip (docs/EXPRESSIONS.md): playable at once by its name.
export function clipStart(path) {
  const p = path.trim();
  if (!p) throw new RangeError('a clip recording needs a path');
  if (!/\.json$/i.test(p)) throw new RangeError('a clip recording is a .json file');
  return instruction(`clip start ${p}`);
}
export const clipStop = () => instruction('clip stop');

// ---- the manual pose -------------------------------------------------------------------

// A pose: what the sliders say. aus: Map au -> {left, right} (0..1); tones 0..100;
// effectors: {name: value or null (null: follow the tones)}; luminance cd/m2; tears.
export function emptyPose() {
  return {
    aus: new Map(),
    sympathetic: 0,
    parasympathetic: 0,
    effectors: Object.fromEntries(EFFECTORS.map((e) => [e, null])),
    luminance: kDefaultLuminance,
    tears: { frequency: 0, side: 'BOTH' },
  };
}

// A copy of a pose, to compare the next one with (poseBlock's `previous`).
export function copyPose(pose) {
  return {
    ...pose,
    aus: new Map([...pose.aus].map(([au, v]) => [au, { ...v }])),
    effectors: { ...pose.effectors },
    tears: { ...pose.tears },
  };
}

const kNoAu = { left: 0, right: 0 };

// The sliders as one MERGE block of shifts: vg:faceFacsShift per AU side, vg:ansShift for the
// tones, vg:effectorShift for effectors set directly, vg:lightShift for the light and
// vg:tearsShift for the tears. Shifts hold their value after their block ends and a later
// shift moves it again, up or down, so no control of the pose ends a block: presets, clips
// and other clients' blocks play on and combine with the pose (the larger request wins, a
// transient light blends over the shifted one, docs/TIMING.md). Only what changed since
// `previous` (the pose last sent) is in the block: a shift of an unchanged value would pull it
// back from wherever another client has shifted it since, and the log stays small.
// previous = null (first pose, reconnect) or whole = true (a resend of the whole pose): every
// AU of both poses, both tones, every effector set; the light and the tears when they differ
// from the defaults (an untouched control leaves another client's light and tears alone).
// Returns null when nothing is to be sent.
//
// Not sent: releasing an effector to the tones; unticking "set" leaves the effector where it
// was last set.
export function poseBlock(id, pose, { previous = null, whole = false, characterId } = {}) {
  const b = [];
  const shift = { start: 0, end: kPoseShiftSeconds };
  const aus = new Set([...pose.aus.keys(), ...(previous ? previous.aus.keys() : [])]);
  for (const au of [...aus].sort((x, y) => x - y)) {
    const now = pose.aus.get(au) ?? kNoAu;
    const was = previous && !whole ? previous.aus.get(au) ?? kNoAu : null;
    const left = clamp01(now.left), right = clamp01(now.right);
    const leftChanged = !was || clamp01(was.left) !== left;
    const rightChanged = !was || clamp01(was.right) !== right;
    if (leftChanged && rightChanged && left === right) {
      b.push(element('vg:faceFacsShift', { id: `au${au}`, au, side: 'BOTH', amount: left, ...shift }));
      continue;
    }
    if (leftChanged) b.push(element('vg:faceFacsShift', { id: `au${au}_left`, au, side: 'LEFT', amount: left, ...shift }));
    if (rightChanged) b.push(element('vg:faceFacsShift', { id: `au${au}_right`, au, side: 'RIGHT', amount: right, ...shift }));
  }
  const s = clamp(pose.sympathetic, 0, 100), p = clamp(pose.parasympathetic, 0, 100);
  const sChanged = whole || !previous || clamp(previous.sympathetic, 0, 100) !== s;
  const pChanged = whole || !previous || clamp(previous.parasympathetic, 0, 100) !== p;
  if (sChanged || pChanged)
    b.push(element('vg:ansShift', {
      id: 'tones', sympathetic: sChanged ? s : undefined, parasympathetic: pChanged ? p : undefined,
      start: 0, end: kToneShiftSeconds,
    }));
  for (const name of EFFECTORS) {
    const v = pose.effectors[name];
    if (v === null || v === undefined) continue;
    if (previous && !whole && previous.effectors[name] === v) continue;
    b.push(element('vg:effectorShift', { id: `effector_${name}`, name, value: clamp01(v), ...shift }));
  }
  const base = previous && !whole ? previous : { luminance: kDefaultLuminance, tears: { frequency: 0, side: 'BOTH' } };
  const luminance = clamp(pose.luminance, 0, kMaxLuminance);
  if (luminance !== clamp(base.luminance, 0, kMaxLuminance))
    b.push(element('vg:lightShift', { id: 'light', luminance, ...shift }));
  // The side matters only while there are tears; frequency 0 stops them.
  const frequency = clamp(pose.tears.frequency, 0, kMaxTearFrequency);
  if (frequency !== clamp(base.tears.frequency, 0, kMaxTearFrequency) ||
      (frequency > 0 && pose.tears.side !== base.tears.side))
    b.push(element('vg:tearsShift', {
      id: 'tears', frequency, side: frequency > 0 ? pose.tears.side : undefined, ...shift,
    }));
  return b.length ? block(id, b, { characterId }) : null;
}

// An emotion preset: the EMFACS bundle with consistent, inconsistent (S and P swapped) or
// no autonomic signs, as a MERGE block over the pose.
export function presetBlock(id, { name, amount = 1, ans = 'consistent', duration = 3, attack = 0.5, release = 0.5 }, { characterId } = {}) {
  if (!EMOTIONS.includes(name)) throw new RangeError(`unknown emotion: ${name}`);
  if (!['consistent', 'inconsistent', 'none'].includes(ans)) throw new RangeError(`bad ans: ${ans}`);
  const d = Math.max(duration, attack + release);
  return block(id, [element('vg:emotion', {
    id: 'emotion', name, amount: clamp01(amount), ans, start: 0, attackPeak: attack, relax: d - release, end: d,
  })], { characterId });
}

// Gaze pad: pad coordinates in -1..1 (x to the viewer's right = the character's left, y up)
// to a point in character space, registered as a target and looked at with a gazeShift.
export function gazePoint(px, py) {
  return [clamp(px, -1, 1) * kGazePadHalfWidth, clamp(py, -1, 1) * kGazePadHalfHeight, kGazePlaneZ];
}
export function gazeBlock(id, [x, y, z], { influence = 'EYES', characterId } = {}) {
  return block(id, [
    element('vg:target', { id: 'point', position: `${num(x)} ${num(y)} ${num(z)}` }),
    element('gazeShift', { id: 'look', target: 'point', influence, start: 0 }),
  ], { characterId });
}

// Plays a clip the daemon's library holds.
export function animationBlock(id, { name, speed = 1, amount = 1, repeat = 1 }, { characterId } = {}) {
  return block(id, [element('vg:animation', { id: 'clip', name, speed, amount, repeat, start: 0 })], { characterId });
}

// ---- feedback ----------------------------------------------------------------------------

// One feedback line as a plain object: {kind, id, ...}. kind: blockProgress,
// syncPointProgress, warningFeedback, predictionFeedback, instruction, or unknown.
export function parseFeedback(line) {
  const text = line.trim();
  const pi = /^<\?vagus\s+(\S+)\s*([\s\S]*?)\s*\?>$/.exec(text);
  if (pi) return { kind: 'instruction', name: pi[1], value: pi[2], line: text };
  const m = /^<\s*([A-Za-z_][\w.-]*:)?([A-Za-z_][\w.-]*)\b/.exec(text);
  if (!m) return { kind: 'unknown', line: text };
  const kind = m[2];
  const first = /<[^>]*>/.exec(text)[0];
  const a = {};
  for (const [, k, v] of first.matchAll(/([A-Za-z_][\w:.-]*)\s*=\s*"([^"]*)"/g)) a[k] = unescapeXml(v);
  const out = { kind, line: text, attributes: a, id: a.id ?? '' };
  if (kind === 'warningFeedback') {
    out.type = a.type ?? '';
    const body = /^<[^>]*>([\s\S]*)<\/[^>]*>$/.exec(text);
    out.text = body ? unescapeXml(body[1]) : '';
  }
  if (kind === 'blockProgress' || kind === 'syncPointProgress') {
    out.globalTime = Number(a.globalTime);
    const parts = out.id.split(':');
    out.block = parts[0];
    out.phase = kind === 'blockProgress' ? parts[1] : parts.slice(1).join(':');
  }
  if (kind === 'predictionFeedback') {
    const b = /<bml\b[^>]*\bid="([^"]*)"/.exec(text);
    out.block = b ? unescapeXml(b[1]) : '';
  }
  return out;
}

export function unescapeXml(text) {
  return text.replace(/&(lt|gt|amp|quot|apos|#\d+|#x[0-9a-fA-F]+);/g, (_, e) => {
    if (e[0] === '#') return String.fromCodePoint(e[1] === 'x' ? parseInt(e.slice(2), 16) : parseInt(e.slice(1), 10));
    return { lt: '<', gt: '>', amp: '&', quot: '"', apos: "'" }[e];
  });
}

// The block a feedback line belongs to ('' for the daemon's own warnings).
export function feedbackBlock(fb) {
  if (fb.block !== undefined) return fb.block;
  return (fb.id ?? '').split(':')[0];
}

export function clamp(v, lo, hi) { return Math.min(hi, Math.max(lo, Number(v) || 0)); }
export function clamp01(v) { return clamp(v, 0, 1); }
