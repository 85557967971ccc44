// The judge in the tests (label `perception`): renders the expression bundles through
// vagus-render and asks an independent classifier what it sees (judge.mjs).
//
//   VAGUS_RENDER=build/tools/vagus_render/vagus-render node --test perception.test.mjs
//   ... --test-name-pattern=bundles   the bundles only; =grid: the 208-image grid (identities x
//   melanin x views x amounts, about 4 minutes)
//
// The verdicts are printed as a confusion matrix (the figures in docs/EXPRESSIONS.md come from
// it). What must hold, and what is still open, is in kRecognized and kOpen below.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const render = process.env.VAGUS_RENDER;
const installed = existsSync(path.join(here, 'node_modules', '@vladmandic', 'face-api', 'model'));

// The judge's class for each bundle.
const kClass = {
  neutral: 'neutral', happiness: 'happy', sadness: 'sad', surprise: 'surprised',
  fear: 'fearful', anger: 'angry', disgust: 'disgusted',
};
// Recognized top-1 today, on the ICT-FaceKit head: a regression fails the test.
const kRecognized = ['neutral', 'happiness', 'sadness', 'surprise', 'fear', 'anger', 'disgust'];
// Not yet recognized: reported, not asserted (none since AU4's antagonist and anger's AU4 at
// its apex, docs/EXPRESSIONS.md).
const kOpen = [];
// Close to changing with inconsistent autonomic signs: reported, not asserted. None since
// fear's variant with the eyes wide and the lips parted (fearful 0.98 against sad 0.02 with
// the pupils constricted and the skin flushed; it read sad before, docs/EXPRESSIONS.md).
const kAutonomicOpen = [];
// Share of the recognized bundles' grid images judged right, at least: the issue's 90 %
// (measured: 192 of 208 on the full ICT-FaceKit head, 189 on the compact default head;
// docs/EXPRESSIONS.md).
const kGridFloor = 0.9;

function renderGrid(grid, out) {
  execFileSync(render, ['--grid', path.join(here, grid), '--out', out, '-q'], { stdio: 'inherit' });
  const items = [];
  for (const f of readdirSync(out)) {
    if (!f.endsWith('.item.json')) continue;
    const item = JSON.parse(readFileSync(path.join(out, f), 'utf8'));
    items.push({ ...item, png: path.join(out, f.replace(/\.item\.json$/, '.png')) });
  }
  return items;
}

function emotionOf(item) { return item.parameters.emotion; }

function confusion(rows) {
  const classes = Object.values(kClass);
  const table = {};
  for (const { emotion, verdict } of rows) {
    table[emotion] ??= Object.fromEntries([...classes, 'none'].map((c) => [c, 0]));
    table[emotion][verdict ?? 'none'] += 1;
  }
  const header = ['bundle', ...classes, 'none'];
  const lines = [header.join(' | ')];
  for (const [emotion, counts] of Object.entries(table))
    lines.push([emotion, ...header.slice(1).map((c) => counts[c])].join(' | '));
  return lines.join('\n');
}

const judgeReady = installed && render ? (await import('./judge.mjs')).startJudge() : null;

test('the judge recognizes the bundles, whatever the autonomic signs', {
  skip: !installed ? 'npm ci in tests/perception first (scripts/setup.sh does it)'
    : !render ? 'VAGUS_RENDER is not set' : false,
}, async () => {
  const judge = await judgeReady;
  const out = mkdtempSync(path.join(os.tmpdir(), 'vagus-perception-'));
  try {
    const items = renderGrid('bundles.json', out);
    // Neutral has no tones to swap: one image; each emotion two.
    assert.equal(items.length, 13, 'the neutral face and six bundles, two autonomic patterns each');
    const verdicts = {};
    const rows = [];
    for (const item of items) {
      const v = await judge(item.png);
      const emotion = emotionOf(item);
      const ans = item.parameters.autonomic.name;
      console.log(`${emotion} (${ans}): ${v.faces ? `${v.top} ${v.p}, then ${v.second} ${v.p2}, face ${v.score}` : 'no face'}`);
      assert.ok(v.faces >= 1 && v.score >= 0.9, `${emotion} (${ans}): the face is found`);
      (verdicts[emotion] ??= {})[ans === 'none' ? 'consistent' : ans] = v.top;
      if (ans !== 'inconsistent') rows.push({ emotion, verdict: v.top });  // neutral: 'none'
    }
    console.log(confusion(rows));
    for (const emotion of kRecognized)
      assert.equal(verdicts[emotion].consistent, kClass[emotion], `${emotion} is recognized`);
    // The autonomic channels add colour, pupils and sweat; they must not change the verdict.
    for (const emotion of kRecognized.filter((e) => e !== 'neutral' && !kAutonomicOpen.includes(e)))
      assert.equal(verdicts[emotion].inconsistent, verdicts[emotion].consistent,
        `${emotion}: the same verdict with inconsistent autonomic signs`);
    for (const emotion of kOpen)
      console.log(`open: ${emotion} judged ${verdicts[emotion].consistent}, wanted ${kClass[emotion]}`);
    for (const emotion of kAutonomicOpen)
      console.log(`open: ${emotion} judged ${verdicts[emotion].inconsistent} with inconsistent ` +
                  `autonomic signs, ${verdicts[emotion].consistent} with consistent ones`);
  } finally {
    rmSync(out, { recursive: true, force: true });
  }
});

test('the judge recognizes the grid over identities, melanin, views and amounts', {
  skip: !installed ? 'npm ci in tests/perception first'
    : !render ? 'VAGUS_RENDER is not set'
    : false,
}, async () => {
  const judge = await judgeReady;
  const out = mkdtempSync(path.join(os.tmpdir(), 'vagus-perception-grid-'));
  try {
    const items = renderGrid('grid.json', out);
    const rows = [];
    let found = 0, right = 0, rightKnown = 0, known = 0;
    for (const item of items) {
      const v = await judge(item.png);
      const emotion = emotionOf(item);
      if (v.faces >= 1) found += 1;
      rows.push({ emotion, verdict: v.faces ? v.top : null });
      if (v.top === kClass[emotion]) right += 1;
      if (kRecognized.includes(emotion)) {
        known += 1;
        if (v.top === kClass[emotion]) rightKnown += 1;
      }
    }
    console.log(confusion(rows));
    console.log(`faces found ${found}/${items.length}; recognized ${right}/${items.length} ` +
                `(${(100 * right / items.length).toFixed(1)} %); of the recognized bundles ` +
                `${rightKnown}/${known} (${(100 * rightKnown / known).toFixed(1)} %)`);
    assert.equal(found, items.length, 'a face in every image');
    assert.ok(rightKnown / known >= kGridFloor, `the recognized bundles stay at ${kGridFloor} or more`);
  } finally {
    rmSync(out, { recursive: true, force: true });
  }
});
