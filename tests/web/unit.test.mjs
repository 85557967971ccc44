// Unit tests of the panel's pure modules (BML builders, feedback parsing, the key-frame
// model and its clip JSON, the session log). They need node only, no browser or daemon.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import * as bml from '../../clients/web/js/bml.js';
import * as clip from '../../clients/web/js/clip.js';
import { SessionLog } from '../../clients/web/js/session_log.js';
import { splitSession, splitAdvances, kMaxAdvancePiece } from '../../clients/web/tools/replay.mjs';

// A tiny well-formedness check: every element opened is closed, in order, and attributes
// are quoted (the daemon's own parser is checked against the real vagusd in panel.test.mjs).
function assertWellFormed(xml) {
  const stack = [];
  const re = /<(\/?)([A-Za-z_][\w:.-]*)((?:\s+[\w:.-]+="[^"<]*")*)\s*(\/?)>/g;
  let consumed = 0, m;
  while ((m = re.exec(xml))) {
    assert.equal(xml.slice(consumed, m.index).includes('<'), false, `stray markup before ${m[0]}`);
    consumed = m.index + m[0].length;
    if (m[1]) assert.equal(stack.pop(), m[2], `closing ${m[2]}`);
    else if (!m[4]) stack.push(m[2]);
  }
  assert.deepEqual(stack, []);
}

test('numbers are written as the parser reads them', () => {
  assert.equal(bml.num(0.5), '0.5');
  assert.equal(bml.num(2), '2');
  assert.equal(bml.num(1e-7), '0');
  assert.equal(bml.num(-0), '0');
  assert.equal(bml.num(86400), '86400');
  assert.throws(() => bml.num(NaN));
});

test('escaping and identifiers', () => {
  assert.equal(bml.escapeXml('a<b>&"\''), 'a&lt;b&gt;&amp;&quot;&apos;');
  assert.ok(bml.isIdentifier('panelab12_pose_3'));
  assert.ok(!bml.isIdentifier('3pose'));
  assert.ok(!bml.isIdentifier('a:b'));
  assert.throws(() => bml.block('a:b', []));
});

test('the pose block is a MERGE of shifts: AUs per side, tones, effectors set', () => {
  const pose = bml.emptyPose();
  pose.aus.set(12, { left: 0.8, right: 0.8 });
  pose.aus.set(2, { left: 0.3, right: 0 });
  pose.sympathetic = 70;
  pose.effectors.sweat = 0.4;
  pose.luminance = 5;
  pose.tears = { frequency: 0.5, side: 'LEFT' };
  const xml = bml.poseBlock('p_pose_1', pose);
  assertWellFormed(xml);
  assert.match(xml, /<bml [^>]*id="p_pose_1"[^>]*composition="MERGE"/);
  assert.match(xml, /<vg:faceFacsShift id="au12" au="12" side="BOTH" amount="0.8" start="0" end="0.1"\/>/);
  assert.match(xml, /<vg:faceFacsShift id="au2_left" au="2" side="LEFT" amount="0.3"/);
  // No previous pose: both sides are said, the zero one too (it may have been shifted).
  assert.match(xml, /<vg:faceFacsShift id="au2_right" au="2" side="RIGHT" amount="0"/);
  assert.match(xml, /<vg:ansShift id="tones" sympathetic="70" parasympathetic="0" start="0" end="0.3"\/>/);
  assert.match(xml, /<vg:effectorShift id="effector_sweat" name="sweat" value="0.4" start="0" end="0.1"\/>/);
  assert.doesNotMatch(xml, /effector_pupil/);
  assert.match(xml, /<vg:lightShift id="light" luminance="5" start="0" end="0.1"\/>/);
  assert.match(xml, /<vg:tearsShift id="tears" frequency="0.5" side="LEFT" start="0" end="0.1"\/>/);
  // Nothing timed, nothing that replaces.
  assert.doesNotMatch(xml, /REPLACE|ext:faceFacs|vg:effector |vg:light |vg:tears |attackPeak|relax/);
  // An untouched pose carries only the tones.
  const plain = bml.poseBlock('p_pose_2', bml.emptyPose());
  assert.doesNotMatch(plain, /faceFacsShift|vg:light|vg:effector|vg:tears/);
  assert.match(plain, /<vg:ansShift id="tones"/);
});

test('a later pose block sends only what changed, lowering and releasing included', () => {
  const pose = bml.emptyPose();
  pose.aus.set(12, { left: 0.8, right: 0.8 });
  pose.aus.set(4, { left: 0.5, right: 0.5 });
  pose.sympathetic = 40;
  pose.effectors.pupil = 0.7;
  const previous = bml.copyPose(pose);
  assert.equal(bml.poseBlock('p_pose_2', pose, { previous }), null, 'nothing changed, nothing to send');

  pose.aus.set(12, { left: 0.8, right: 0.2 });   // one side lowered
  pose.aus.delete(4);                            // a slider taken out of the pose: released
  pose.parasympathetic = 10;                     // one tone
  pose.effectors.pupil = null;                   // released: not sent (an effector shift holds)
  const xml = bml.poseBlock('p_pose_3', pose, { previous });
  assertWellFormed(xml);
  assert.match(xml, /composition="MERGE"/);
  assert.match(xml, /<vg:faceFacsShift id="au12_right" au="12" side="RIGHT" amount="0.2"/);
  assert.doesNotMatch(xml, /au12_left|id="au12"/);
  assert.match(xml, /<vg:faceFacsShift id="au4" au="4" side="BOTH" amount="0"/);
  assert.match(xml, /<vg:ansShift id="tones" parasympathetic="10" start="0" end="0.3"\/>/);
  assert.doesNotMatch(xml, /sympathetic="40"|effector/);
  // whole: everything of both poses again (after an environment block's REPLACE).
  const all = bml.poseBlock('p_pose_4', pose, { previous, whole: true });
  assert.match(all, /id="au12_left" au="12" side="LEFT" amount="0.8"/);
  assert.match(all, /id="au12_right" au="12" side="RIGHT" amount="0.2"/);
  assert.match(all, /id="au4" au="4" side="BOTH" amount="0"/);
  assert.match(all, /<vg:ansShift id="tones" sympathetic="40" parasympathetic="10"/);
  // copyPose is deep: changing the pose later leaves the copy as it was.
  pose.aus.get(12).left = 0.1;
  assert.equal(previous.aus.get(12).left, 0.8);
});

test('light and tears are MERGE shifts, sent only when they change', () => {
  const pose = bml.emptyPose();
  const untouched = bml.poseBlock('p_env_1', pose);
  assert.doesNotMatch(untouched, /vg:lightShift|vg:tearsShift/, 'defaults: another client\'s light stays');
  pose.luminance = 2000;
  pose.tears = { frequency: 0.5, side: 'LEFT' };
  const previous = bml.copyPose(pose);
  pose.aus.set(12, { left: 1, right: 1 });
  assert.doesNotMatch(bml.poseBlock('p_env_2', pose, { previous }), /lightShift|tearsShift/,
    'an AU is no light or tears change');
  // Brighter, and the tears move to the other eye.
  pose.luminance = 1e6;  // beyond the parser's limit: clamped here
  pose.tears = { frequency: 0.5, side: 'RIGHT' };
  const xml = bml.poseBlock('p_env_3', pose, { previous });
  assertWellFormed(xml);
  assert.match(xml, /<bml [^>]*id="p_env_3"[^>]*composition="MERGE"/);
  assert.match(xml, /<vg:lightShift id="light" luminance="100000" start="0" end="0.1"\/>/);
  assert.match(xml, /<vg:tearsShift id="tears" frequency="0.5" side="RIGHT" start="0" end="0.1"\/>/);
  assert.doesNotMatch(xml, /REPLACE|vg:light |vg:tears |attackPeak/);
  // Back to the defaults: shifts to 100 cd/m2 and to no tears (frequency 0 stops them, on
  // the side they had); a side change without tears is nothing to send.
  const before = bml.copyPose(pose);
  pose.luminance = bml.kDefaultLuminance;
  pose.tears = { frequency: 0, side: 'RIGHT' };
  const back = bml.poseBlock('p_env_4', pose, { previous: before });
  assertWellFormed(back);
  assert.match(back, /<vg:lightShift id="light" luminance="100" start="0" end="0.1"\/>/);
  assert.match(back, /<vg:tearsShift id="tears" frequency="0" start="0" end="0.1"\/>/);
  const off = bml.copyPose(pose);
  pose.tears.side = 'LEFT';
  assert.equal(bml.poseBlock('p_env_5', pose, { previous: off }), null);
});

test('presets: consistent, inconsistent, AUs only; unknown names refused', () => {
  const xml = bml.presetBlock('p_preset_1', { name: 'fear', ans: 'inconsistent', amount: 0.8, duration: 2, attack: 0.4, release: 0.4 });
  assertWellFormed(xml);
  assert.match(xml, /<vg:emotion id="emotion" name="fear" amount="0.8" ans="inconsistent" start="0" attackPeak="0.4" relax="1.6" end="2"\/>/);
  assert.doesNotMatch(xml, /REPLACE/);
  assert.throws(() => bml.presetBlock('x', { name: 'joyful' }));
  assert.throws(() => bml.presetBlock('x', { name: 'fear', ans: 'maybe' }));
});

test('gaze pad points: the pad is the camera view, +X is the character\'s left', () => {
  assert.deepEqual(bml.gazePoint(0, 0), [0, 0, bml.kGazePlaneZ]);
  assert.deepEqual(bml.gazePoint(1, -1), [bml.kGazePadHalfWidth, -bml.kGazePadHalfHeight, bml.kGazePlaneZ]);
  assert.deepEqual(bml.gazePoint(5, 5), bml.gazePoint(1, 1));
  const xml = bml.gazeBlock('g_1', [0.1, -0.05, 0.6]);
  assertWellFormed(xml);
  assert.match(xml, /<vg:target id="point" position="0.1 -0.05 0.6"\/>/);
  assert.match(xml, /<gazeShift id="look" target="point" influence="EYES" start="0"\/>/);
});

test('instructions', () => {
  assert.equal(bml.still('panel/a.png'), '<?vagus still panel/a.png?>');
  assert.throws(() => bml.still('  '));
  assert.equal(bml.recordStart(' rec/one.mp4 '), '<?vagus record start rec/one.mp4?>');
  assert.throws(() => bml.recordStart(''));
  assert.equal(bml.recordStop(), '<?vagus record stop?>');
  assert.equal(bml.clipStart(' takes/one.json '), '<?vagus clip start takes/one.json?>');
  assert.throws(() => bml.clipStart(''));
  assert.throws(() => bml.clipStart('take.mp4'));
  assert.equal(bml.clipStop(), '<?vagus clip stop?>');
  assert.equal(bml.advance(0.05), '<?vagus advance 0.05?>');
  assert.throws(() => bml.instruction('x ?> y'));
});

test('feedback lines are parsed into their parts', () => {
  const start = bml.parseFeedback('<blockProgress xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="p_preset_1:start" globalTime="1.250000" characterId="ict"/>');
  assert.equal(start.kind, 'blockProgress');
  assert.equal(start.block, 'p_preset_1');
  assert.equal(start.phase, 'start');
  assert.equal(start.globalTime, 1.25);
  const sync = bml.parseFeedback('<syncPointProgress id="b1:e:attackPeak" time="0.5" globalTime="2.000000"/>');
  assert.equal(sync.block, 'b1');
  assert.equal(sync.phase, 'e:attackPeak');
  const warn = bml.parseFeedback('<warningFeedback id="" type="PARSING_FAILURE">unknown instruction &quot;record&quot;</warningFeedback>');
  assert.equal(warn.type, 'PARSING_FAILURE');
  assert.equal(warn.text, 'unknown instruction "record"');
  assert.equal(bml.feedbackBlock(warn), '');
  const pred = bml.parseFeedback('<predictionFeedback xmlns="x"><bml id="b7" globalStart="0" globalEnd="1"/></predictionFeedback>');
  assert.equal(pred.block, 'b7');
  const time = bml.parseFeedback('<?vagus time 3.500000?>');
  assert.deepEqual([time.kind, time.name, time.value], ['instruction', 'time', '3.500000']);
  assert.equal(bml.parseFeedback('garbage').kind, 'unknown');
});

function sampleClip() {
  const c = clip.newClip('test_clip');
  const au = clip.addTrack(c, { type: 'au', au: 12, side: 'BOTH' });
  clip.addKey(au, 0, 0);
  clip.addKey(au, 1, 0.8);
  clip.addKey(au, 2, 0.2);
  const tone = clip.addTrack(c, { type: 'tone', tone: 'parasympathetic', interpolation: 'step' });
  clip.addKey(tone, 0, 10);
  clip.addKey(tone, 1.5, 60);
  return { c, au, tone };
}

test('keys stay sorted and in range; moves never reorder', () => {
  const { c, au } = sampleClip();
  assert.deepEqual(au.keys.map((k) => k.time), [0, 1, 2]);
  assert.equal(clip.addKey(au, 0.5, 2), 1);  // value clamped to the AU range
  assert.equal(au.keys[1].value, 1);
  clip.moveKey(au, 1, 5, 0.4);  // cannot pass the next key
  assert.ok(au.keys[1].time < au.keys[2].time);
  clip.deleteKey(au, 1);
  assert.equal(au.keys.length, 3);
  assert.equal(clip.addTrack(c, { type: 'au', au: 12, side: 'BOTH' }), au, 'one track per channel');
  assert.throws(() => clip.addTrack(c, { type: 'au', au: 100 }));
  assert.throws(() => clip.addTrack(c, { type: 'tone', tone: 'vagal' }));
  assert.equal(clip.clipDuration(c), 2);
});

test('curves: step, linear and bezier as the realizer samples them', () => {
  const { au, tone } = sampleClip();
  assert.equal(clip.sampleTrack(au, -1), 0);
  assert.equal(clip.sampleTrack(au, 0.5), 0.4);
  assert.equal(clip.sampleTrack(au, 9), 0.2);
  assert.equal(clip.sampleTrack(tone, 1.49), 10);
  assert.equal(clip.sampleTrack(tone, 1.5), 60);
  // Default Bezier handles (flat, a third of the segment) are exactly a smoothstep.
  au.interpolation = 'bezier';
  for (const x of [0.1, 0.25, 0.5, 0.9]) {
    const s = x * x * (3 - 2 * x);
    assert.ok(Math.abs(clip.sampleTrack(au, x) - 0.8 * s) < 1e-6, `bezier at ${x}`);
  }
  // A handle longer than the segment is shortened along its slope; time stays monotonic.
  au.keys[0].out = { dt: 5, dv: 5 };
  let prev = -1;
  for (let i = 0; i <= 100; ++i) {
    const v = clip.sampleTrack(au, i / 100);
    assert.ok(Number.isFinite(v));
    prev = v;
  }
  assert.ok(Math.abs(prev - 0.8) < 1e-6);
});

test('export gives a valid vagus-clip that reads back the same', () => {
  const { c, au } = sampleClip();
  au.keys[1].interpolation = 'bezier';
  au.keys[1].out = { dt: 0.2, dv: 0 };
  au.keys[2].in = { dt: -0.3, dv: 0.1 };
  au.keys[0].out = { dt: 0.1, dv: 0 };  // unused by a linear segment: not written
  const json = clip.toClipJson(c);
  assert.equal(json.format, 'vagus-clip');
  assert.equal(json.version, 1);
  assert.equal(json.name, 'test_clip');
  assert.deepEqual(clip.validateClipJson(json), []);
  assert.equal(json.tracks[0].keys[0].out, undefined);
  assert.deepEqual(json.tracks[0].keys[1], { time: 1, value: 0.8, interpolation: 'bezier', out: { dt: 0.2, dv: 0 } });
  assert.deepEqual(json.tracks[0].keys[2], { time: 2, value: 0.2, in: { dt: -0.3, dv: 0.1 } });
  assert.equal(json.tracks[1].interpolation, 'step');
  const back = clip.toClipJson(clip.fromClipJson(JSON.parse(JSON.stringify(json))));
  assert.deepEqual(back, json);
});

test('validation finds what the realizer refuses', () => {
  const issues = clip.validateClipJson({
    format: 'vagus-clip', version: 2, tracks: [
      { type: 'au', au: 12, keys: [{ time: 1, value: 0.5 }, { time: 0.5, value: 2 }] },
      { type: 'tone', tone: 'sympathetic', keys: [] },
      { type: 'effector', effector: 'sweat', keys: [{ time: 0, value: 0.1, out: { dt: -1, dv: 0 } }] },
    ],
  });
  const fields = issues.map((i) => i.field);
  assert.ok(fields.includes('/version'));
  assert.ok(fields.includes('/tracks/0/keys/1/time'));
  assert.ok(fields.includes('/tracks/0/keys/1/value'));
  assert.ok(fields.includes('/tracks/1/keys'));
  assert.ok(fields.includes('/tracks/2/keys/0/out'));
  assert.equal(clip.validateClipJson([]).length, 1);
});

test('playback pieces are exact at every sample and at every key', () => {
  const { au, tone } = sampleClip();
  const pieces = clip.trackPieces(au, 3, 0.25);
  assert.equal(pieces[0].t0, 0);
  assert.equal(pieces[pieces.length - 1].t1, 3);
  for (let i = 1; i < pieces.length; ++i) {
    assert.ok(Math.abs(pieces[i].t0 - pieces[i - 1].t1) < 1e-9, 'contiguous');
    assert.ok(Math.abs(pieces[i].a - pieces[i - 1].b) < 1e-9, 'continuous');
  }
  for (const p of pieces) {
    assert.ok(Math.abs(p.a - clip.sampleTrack(au, p.t0)) < 1e-9);
    assert.ok(Math.abs(p.b - clip.sampleTrack(au, p.t1)) < 1e-9);
  }
  // A step track is held pieces only, cut at its keys.
  const steps = clip.trackPieces(tone, 3);
  assert.deepEqual(steps.map((p) => [p.t0, p.t1, p.a, p.hold]), [[0, 1.5, 10, true], [1.5, 3, 60, true]]);
});

// The value the realizer's channel rules give at clip time t for the behaviours of one AU
// track (max over lerp(0, amount, w)), with w the smoothstep envelope of docs/TIMING.md.
function realizedIntensity(xml, t) {
  const sm = (x) => { x = Math.min(1, Math.max(0, x)); return x * x * (3 - 2 * x); };
  let best = 0;
  for (const m of xml.matchAll(/<ext:faceFacs [^>]*amount="([^"]+)" start="([^"]+)" attackPeak="([^"]+)" relax="([^"]+)" end="([^"]+)"/g)) {
    const [a, s, p, r, e] = m.slice(1).map(Number);
    if (t < s || t > e) continue;
    const w = t < p ? sm((t - s) / (p - s)) : t <= r ? 1 : 1 - sm((t - r) / (e - r));
    best = Math.max(best, a * w);
  }
  return best;
}

test('a clip plays as BML whose channels follow the curve', () => {
  const { c, au } = sampleClip();
  const { documents, blockIds, duration } = clip.clipToBml(c, 'pc_1', { step: 0.1 });
  assert.equal(documents.length, 1);
  assert.deepEqual(blockIds, ['pc_1']);
  assert.equal(duration, 2);
  assertWellFormed(documents[0]);
  assert.match(documents[0], /<wait id="clip" start="0" end="2"\/>/);
  assert.match(documents[0], /<vg:ans id="t1_0h" parasympathetic="10" start="0" attackPeak="0" relax="1.5" end="1.5"\/>/);
  for (let i = 0; i <= 200; ++i) {
    const t = i / 100;
    const want = clip.sampleTrack(au, t), got = realizedIntensity(documents[0], t);
    // Exact at samples; between them the transients' smoothsteps depart from the straight
    // line by under a quarter of one step's change (0.08 per 0.1 s here).
    assert.ok(Math.abs(want - got) < 0.02, `t=${t.toFixed(2)}: curve ${want}, realized ${got}`);
  }
  const ids = [...documents[0].matchAll(/ id="([^"]+)"/g)].map((m) => m[1]);
  assert.equal(new Set(ids).size, ids.length, 'behaviour ids are unique');
  // Speed scales time; amount scales values.
  const fast = clip.clipToBml(c, 'pc_2', { speed: 2, amount: 0.5 });
  assert.equal(fast.duration, 1);
  assert.match(fast.documents[0], /parasympathetic="5" start="0" attackPeak="0" relax="0.75" end="0.75"/);
});

test('a long clip is split into blocks timed from the first', () => {
  const c = clip.newClip('long');
  for (const au of [1, 2, 4, 12, 15]) {
    const t = clip.addTrack(c, { type: 'au', au, side: 'BOTH' });
    for (let i = 0; i <= 20; ++i) clip.addKey(t, i, i % 2 ? 0.9 : 0.1);
  }
  const { documents, blockIds } = clip.clipToBml(c, 'pl_1', { step: 0.1 });
  assert.ok(documents.length > 1);
  assert.equal(blockIds[1], 'pl_1_1');
  for (const d of documents) {
    assertWellFormed(d);
    assert.ok((d.match(/<(ext:faceFacs|vg:ans|wait)/g) ?? []).length <= clip.kMaxBehavioursPerBlock);
  }
  assert.match(documents[1], /start="pl_1:clip:start\+\d/);
  const heavy = clip.newClip('heavy');
  for (let au = 1; au <= 60; ++au) {
    const t = clip.addTrack(heavy, { type: 'au', au, side: 'BOTH' });
    clip.addKey(t, 0, 0); clip.addKey(t, 0.4, 1);
  }
  assert.throws(() => clip.clipToBml(heavy, 'ph_1'), /behaviours in the first/);
});

test('head tracks become headDirectionShifts and return to straight ahead', () => {
  const c = clip.newClip('nod');
  const pitch = clip.addTrack(c, { type: 'head', axis: 'pitch' });
  clip.addKey(pitch, 0, 0); clip.addKey(pitch, 0.2, -10); clip.addKey(pitch, 0.4, 0);
  const { documents } = clip.clipToBml(c, 'ph_2');
  assert.match(documents[0], /<headDirectionShift id="head_1" yaw="0" pitch="-10" roll="0" start="0.1" end="0.2"\/>/);
  assert.match(documents[0], /<headDirectionShift id="head_return" yaw="0" pitch="0" roll="0" start="0.4" end="0.7"\/>/);
});

test('the session log keeps documents and merges clock advances', () => {
  let wall = 1000;
  const log = new SessionLog({ now: () => wall, maxEntries: 3 });
  log.add('<bml id="a"/>');
  log.add('<?vagus advance 0.05?>');
  wall += 50;
  log.add('<?vagus advance 0.05?>');
  log.add('<?vagus advance 0.1?>');
  assert.equal(log.entries.length, 2);
  assert.equal(log.text(), '<bml id="a"/>\n<?vagus advance 0.2?>\n');
  wall += 1500;
  log.add('<?vagus still x.png?>');
  assert.match(log.text({ wallGaps: true }), /<!-- \+1\.500 s -->\n<\?vagus still x\.png\?>/);
  log.add('<bml id="b"/>');
  assert.equal(log.dropped, 1);
  assert.match(log.text(), /^<!-- 1 earlier entries dropped/);
});

test('the replay script splits a session as the panel writes it', () => {
  const log = new SessionLog();
  log.add(bml.poseBlock('r_pose_1', bml.emptyPose()));
  log.add(bml.advance(0.5));
  log.add('<bml xmlns="x" id="empty"/>');
  log.add(bml.still('a.png'));
  const items = splitSession('<?xml version="1.0"?>\n<!-- a note -->\n' + log.text({ wallGaps: true }));
  assert.deepEqual(items.map((i) => i.kind), ['document', 'gap', 'instruction', 'gap', 'document', 'gap', 'instruction']);
  assert.equal(items[0].text, bml.poseBlock('r_pose_1', bml.emptyPose()));
  assert.equal(items[4].text, '<bml xmlns="x" id="empty"/>');
  assert.throws(() => splitSession('<bml id="a">'), /does not end/);
  assert.throws(() => splitSession('hello'), /unexpected text/);
  const long = splitAdvances([{ kind: 'instruction', text: '<?vagus advance 130.5?>' }]);
  assert.deepEqual(long.map((i) => i.text), [`<?vagus advance ${kMaxAdvancePiece}?>`, `<?vagus advance ${kMaxAdvancePiece}?>`, '<?vagus advance 10.5?>']);
});

test('the shipped clips read, round-trip and play as BML', async () => {
  const { readdirSync, readFileSync } = await import('node:fs');
  const dir = new URL('../../data/clips/', import.meta.url);
  const files = readdirSync(dir).filter((f) => f.endsWith('.json'));
  assert.ok(files.length >= 3);
  for (const f of files) {
    const json = JSON.parse(readFileSync(new URL(f, dir), 'utf8'));
    assert.deepEqual(clip.validateClipJson(json).filter((i) => !i.warning), [], f);
    const model = clip.fromClipJson(json);
    const again = clip.toClipJson(model);
    // Same channels, keys and gaze as the file (the writer may drop handles no segment uses).
    assert.equal(again.tracks.length, json.tracks.length, f);
    json.tracks.forEach((t, i) => assert.deepEqual(again.tracks[i].keys.map((k) => [k.time, k.value]), t.keys.map((k) => [k.time, k.value]), `${f} track ${i}`));
    assert.deepEqual(again.gaze, json.gaze, `${f} gaze`);
    const { documents } = clip.clipToBml(model, 'shipped_1');
    for (const d of documents) assertWellFormed(d);
    if (json.gaze) {
      assert.equal((documents.join('').match(/<gazeShift /g) ?? []).length, json.gaze.length, `${f}: one gazeShift per gaze key`);
      assert.match(documents[0], /<vg:target id="gaze0" position="0 0 1"\/>/);
    }
  }
});

test('gaze keys are validated as the realizer reads them', () => {
  const base = { format: 'vagus-clip', version: 1, tracks: [] };
  assert.deepEqual(clip.validateClipJson({ ...base, gaze: [{ time: 0, target: 'camera' }, { time: 1, position: [0, 0, 1], interpolation: 'linear' }] }), []);
  const bad = clip.validateClipJson({ ...base, gaze: [{ time: 1, target: 'a', position: [0, 0, 1] }, { time: 0.5, position: [0, 1] }, { time: 2, target: 'b', interpolation: 'linear' }] });
  assert.deepEqual(bad.map((i) => i.field), ['/gaze/0', '/gaze/1/time', '/gaze/1', '/gaze/2/interpolation']);
});
