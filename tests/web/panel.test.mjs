// Browser test of the control panel: the real vagusd (virtual time, rendering at 320x240)
// serves clients/web, Debian's headless chromium drives it through playwright-core.
//
//   VAGUSD=build/server/vagusd node --test tests/web/panel.test.mjs
//
// Skips (exit 0, with the reason) only when chromium is absent; ctest skips it when node is.
// Environment: VAGUSD (the daemon; default build/server/vagusd), CHROMIUM (default
// /usr/bin/chromium), VAGUS_WEB_TEST_KEEP=1 keeps the temporary folder.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import net from 'node:net';
import { existsSync, mkdtempSync, mkdirSync, readFileSync, readdirSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { clipToBml, fromClipJson, clipDuration } from '../../clients/web/js/clip.js';
import { replay, splitSession } from '../../clients/web/tools/replay.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const vagusd = process.env.VAGUSD || path.join(root, 'build/server/vagusd');
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const kDaemonStartSeconds = 90;   // character load + renderer warm-up on a loaded machine
const kWaitSeconds = 30;          // longest wait for one thing the panel should show

const skip = !existsSync(chromiumPath) ? `chromium not found at ${chromiumPath} (apt-get install chromium)` : false;

let chromium;
if (!skip) {
  try {
    ({ chromium } = await import('playwright-core'));
  } catch (e) {
    throw new Error(`playwright-core is not installed: run "npm ci" in tests/web (${e.message})`);
  }
}

const tmp = mkdtempSync(path.join(os.tmpdir(), 'vagus-web-'));
let daemon, browser, page;
const pageErrors = [];

// Starts vagusd; resolves once it printed its ports.
function startDaemon(args, env = {}) {
  return new Promise((resolve, reject) => {
    if (!existsSync(vagusd)) return reject(new Error(`vagusd not found at ${vagusd} (set VAGUSD)`));
    const proc = spawn(vagusd, args, { cwd: root, env: { ...process.env, ...env }, stdio: ['ignore', 'pipe', 'pipe'] });
    const d = { proc, stderr: '', ports: {} };
    let out = '';
    const timer = setTimeout(() => { proc.kill('SIGKILL'); reject(new Error(`vagusd did not start in ${kDaemonStartSeconds} s:\n${d.stderr}`)); }, kDaemonStartSeconds * 1000);
    proc.stderr.on('data', (b) => { d.stderr += b; });
    proc.stdout.on('data', (b) => {
      out += b;
      for (const [, k, v] of out.matchAll(/^(bml-port|http-port)=(\d+)$/gm)) d.ports[k] = Number(v);
      if (d.ports['bml-port'] && (d.ports['http-port'] || args.includes('--no-http'))) { clearTimeout(timer); resolve(d); }
    });
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error(`vagusd exited (${code}):\n${d.stderr}`)); });
  });
}

function stopDaemon(d) {
  if (!d || d.proc.exitCode !== null) return Promise.resolve();
  return new Promise((resolve) => {
    const kill = setTimeout(() => d.proc.kill('SIGKILL'), 10000);
    d.proc.once('exit', () => { clearTimeout(kill); resolve(); });
    d.proc.kill('SIGTERM');
  });
}

// Sends documents and instructions to a BML port; resolves with the feedback lines before the
// final <?vagus time?> barrier's answer (the replay script's own function).
const sendBml = (port, text) => replay(splitSession(text), { port, timeoutSeconds: kWaitSeconds });

// Runs clients/web/tools/replay.mjs; resolves with its stdout lines (exit status 0).
function runReplay(args) {
  return new Promise((resolve, reject) => {
    const p = spawn(process.execPath, [path.join(root, 'clients/web/tools/replay.mjs'), ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    p.stdout.on('data', (b) => { out += b; });
    p.stderr.on('data', (b) => { err += b; });
    p.on('exit', (code) => (code === 0 ? resolve(out.split('\n').filter(Boolean)) : reject(new Error(`replay exited ${code}: ${err}`))));
  });
}

async function waitFor(what, fn, seconds = kWaitSeconds) {
  const until = Date.now() + seconds * 1000;
  let last;
  while (Date.now() < until) {
    last = await fn();
    if (last) return last;
    await new Promise((r) => setTimeout(r, 200));
  }
  throw new Error(`timed out after ${seconds} s waiting for ${what} (last: ${JSON.stringify(last)})`);
}

// The last BML document of the panel's log pane.
function lastBlock(log) {
  return log.slice(log.lastIndexOf('<bml '));
}
// A TCP client of the daemon that stays connected and keeps every feedback line it gets.
function openClient(port) {
  return new Promise((resolve, reject) => {
    const c = { lines: [], socket: net.connect(port, '127.0.0.1') };
    let buffer = '';
    c.socket.setEncoding('utf8');
    c.socket.on('data', (d) => {
      buffer += d;
      const parts = buffer.split('\n');
      buffer = parts.pop();
      c.lines.push(...parts.filter(Boolean));
    });
    c.socket.once('connect', () => resolve(c));
    c.socket.once('error', reject);
  });
}
// The latest /frame.png, decoded in the page and kept there under `name`.
async function grabFrame(name) {
  return page.evaluate(async (n) => {
    const r = await fetch('/frame.png', { cache: 'no-store' });
    if (!r.ok) return null;
    const bmp = await createImageBitmap(await r.blob());
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const g = c.getContext('2d');
    g.drawImage(bmp, 0, 0);
    (window.__frames ??= {})[n] = { w: bmp.width, h: bmp.height, data: g.getImageData(0, 0, bmp.width, bmp.height).data };
    return { sequence: Number(r.headers.get('X-Vagus-Sequence')), w: bmp.width, h: bmp.height };
  }, name);
}

// Mean absolute difference (0..255 per channel, RGB) of two kept frames over a region given
// as fractions of the frame.
function regionDiff(a, b, [x0, y0, x1, y1]) {
  return page.evaluate(({ a, b, r }) => {
    const A = window.__frames[a], B = window.__frames[b];
    let sum = 0, n = 0;
    for (let y = Math.floor(r[1] * A.h); y < Math.ceil(r[3] * A.h); ++y)
      for (let x = Math.floor(r[0] * A.w); x < Math.ceil(r[2] * A.w); ++x)
        for (let c = 0; c < 3; ++c) { const i = (y * A.w + x) * 4 + c; sum += Math.abs(A.data[i] - B.data[i]); ++n; }
    return sum / n;
  }, { a, b, r: [x0, y0, x1, y1] });
}

// Regions of the 320x240 frame of the default character (ICT-FaceKit, camera on the face):
// the mouth, and the forehead above the brows for comparison.
const kMouth = [125 / 320, 118 / 240, 195 / 320, 160 / 240];
const kForehead = [120 / 320, 8 / 240, 200 / 320, 32 / 240];

before(async () => {
  if (skip) return;
  daemon = await startDaemon(['--virtual-time', '--bml-port', '0', '--http-port', '0', '--web-root', 'clients/web',
    '--render-size', '320x240', '--output-dir', path.join(tmp, 'out'), '--seed', '7']);
  browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox', '--disable-gpu'] });
  page = await browser.newPage({ viewport: { width: 1400, height: 1100 } });
  page.on('pageerror', (e) => pageErrors.push(e.message));
});

after(async () => {
  await browser?.close();
  await stopDaemon(daemon);
  if (!process.env.VAGUS_WEB_TEST_KEEP) rmSync(tmp, { recursive: true, force: true });
});

test('the panel loads with the live image and connects', { skip }, async () => {
  await page.goto(`http://127.0.0.1:${daemon.ports['http-port']}/`);
  await waitFor('the WebSocket', async () => /connected/.test(await page.textContent('#connection')));
  await waitFor('the live image', () => page.$eval('#live', (img) => img.complete && img.naturalWidth === 320 && img.naturalHeight === 240));
  assert.equal(await page.textContent('#clock-mode'), 'virtual time');
  // The header names the character /status reports, with the kind of its source.
  const st = await (await fetch(`http://127.0.0.1:${daemon.ports['http-port']}/status`)).json();
  await waitFor('the character line', async () => (await page.textContent('#character')).includes(`${st.daemon.character} (${st.daemon.characterKind}`));
  assert.equal(st.daemon.characterKind, 'default');
  // The panel runs the virtual clock: the realizer's time moves.
  const t0 = await page.evaluate(() => window.vagusPanel.daemon.time);
  await waitFor('the clock to run', () => page.evaluate((t) => window.vagusPanel.daemon.time > t + 0.5, t0));
  // 30 or more AU sliders, each with a side control, and accessible names throughout.
  const aus = await page.$$eval('input[type=range][data-au]', (els) => els.map((e) => [e.id, document.querySelector(`label[for=${e.id}]`)?.textContent, !!document.getElementById(`${e.id}-side`)]));
  assert.ok(aus.length >= 30, `${aus.length} AU sliders`);
  for (const [id, label, side] of aus) assert.ok(label && side, `${id} has a label and a side`);
  for (const id of ['tone-sympathetic', 'tone-parasympathetic', 'effector-skinTone', 'effector-pupil', 'effector-scleraRedness', 'effector-sweat', 'effector-tearLine', 'luminance', 'tears'])
    assert.ok(await page.$(`#${id}`), `control ${id}`);
  const unnamed = await page.$$eval('button, input, select, canvas[tabindex]', (els) => els.filter((e) => !e.hidden && !(e.getAttribute('aria-label') || e.getAttribute('aria-labelledby') || e.labels?.length || e.textContent.trim())).map((e) => e.id || e.outerHTML.slice(0, 60)));
  assert.deepEqual(unnamed, [], 'every control has an accessible name');
  // The state channel feeds the plot: samples of every tone and effector on the daemon's clock.
  await waitFor('state samples in the plot', () => page.evaluate(() => {
    const s = window.vagusPanel.plot.samples;
    return s.length >= 10 && s.every((x) => x.values.every(Number.isFinite)) && s[s.length - 1].time > s[0].time;
  }));
});

test('moving the AU12 slider changes the mouth in the rendered frame', { skip }, async (t) => {
  await waitFor('a first frame', () => grabFrame('before'));
  // Noise between two frames of the idle face (eyes move; the mouth should not).
  await page.waitForTimeout(800);
  await grabFrame('idle');
  const noise = await regionDiff('before', 'idle', kMouth);
  await page.focus('#au12');
  await page.keyboard.press('End');  // keyboard: the slider to 100
  assert.equal(await page.inputValue('#au12'), '100');
  await waitFor('the pose in the log', async () => /au="12" side="BOTH" amount="1"/.test(await page.textContent('#log')));
  const threshold = Math.max(2, 4 * noise);
  const mouth = await waitFor(`a mouth change above ${threshold.toFixed(2)}`, async () => {
    if (!await grabFrame('after')) return false;
    const d = await regionDiff('before', 'after', kMouth);
    return d > threshold ? d : false;
  });
  const forehead = await regionDiff('before', 'after', kForehead);
  t.diagnostic(`mean abs RGB difference: idle mouth ${noise.toFixed(2)}, mouth after AU12 ${mouth.toFixed(2)}, forehead ${forehead.toFixed(2)}`);
  assert.ok(mouth > 3 * forehead, `the change is at the mouth (mouth ${mouth.toFixed(2)}, forehead ${forehead.toFixed(2)})`);
});

test('sides, tones and effectors: the pose reaches the realizer\'s state', { skip }, async () => {
  // A one-sided AU: only the left side is asked for.
  await page.selectOption('#au2-side', 'LEFT');
  await page.focus('#au2');
  await page.keyboard.press('End');
  await waitFor('AU2 left in the pose', async () => {
    const last = lastBlock(await page.textContent('#log'));
    return /<vg:faceFacsShift id="au2_left" au="2" side="LEFT" amount="1"/.test(last) && !/au2_right/.test(last);
  });
  const latest = () => page.evaluate(() => {
    const s = window.vagusPanel.plot.samples;
    return s[s.length - 1]?.values;  // in PLOT_SERIES order: S/100, P/100, skin, pupil, sclera, sweat, tear
  });
  // A tone: ten PageUp steps of the sympathetic slider; the state follows the shift.
  await page.focus('#tone-sympathetic');
  for (let i = 0; i < 10; ++i) await page.keyboard.press('PageUp');
  const s = Number(await page.inputValue('#tone-sympathetic'));
  assert.ok(s > 0);
  await waitFor(`sympathetic ${s} in the state`, async () => Math.abs((await latest())[0] * 100 - s) < 0.5);
  // An effector set directly: the slider ticks its "set" box and the override is immediate.
  await page.focus('#effector-sweat');
  await page.keyboard.press('End');
  assert.equal(await page.isChecked('#effector-sweat-set'), true);
  await waitFor('sweat 1 in the state', async () => (await latest())[5] > 0.99);
  assert.match(lastBlock(await page.textContent('#log')), /<vg:effectorShift id="effector_sweat" name="sweat" value="1"/);
  // Released, the panel stops sending it: later poses leave it out (an effector shift holds
  // its value; no BML releases it to the tones).
  await page.uncheck('#effector-sweat-set');
  await page.focus('#tone-parasympathetic');
  await page.keyboard.press('PageUp');
  await waitFor('a pose with the parasympathetic tone and without sweat', async () => {
    const last = lastBlock(await page.textContent('#log'));
    return /<vg:ansShift id="tones" parasympathetic=/.test(last) && !/effector_sweat/.test(last) && last;
  });
  // Reset: every AU moved so far is shifted back to 0, in one MERGE block.
  await page.click('#pose-reset');
  await waitFor('the reset pose', async () => {
    const last = lastBlock(await page.textContent('#log'));
    return /<vg:faceFacsShift id="au12" au="12" side="BOTH" amount="0"/.test(last) &&
      /<vg:faceFacsShift id="au2_left" au="2" side="LEFT" amount="0"/.test(last) && !/REPLACE/.test(last);
  });
});

test('a preset plays: its block starts and ends in the feedback', { skip }, async () => {
  await page.fill('#preset-duration', '1');
  await page.click('button[data-emotion="happiness"][data-ans="inconsistent"]');
  const id = await waitFor('the preset in the log', () => page.evaluate(() => {
    const m = /id="(panel\w+_preset_happiness_\d+)"/.exec(document.querySelector('#log').textContent);
    return m && m[1];
  }));
  const lines = await waitFor('the preset block end', () => page.$$eval('#feedback li', (els, b) => {
    const texts = els.map((e) => e.textContent);
    const start = texts.findIndex((t) => t.includes(`id="${b}:start"`));
    const end = texts.findIndex((t) => t.includes(`id="${b}:end"`));
    return start >= 0 && end > start ? texts : false;
  }, id));
  assert.ok(!lines.some((t) => t.startsWith('<warningFeedback') && t.includes(id)), 'no warning for the preset');
  assert.match(await page.textContent('#log'), new RegExp(`<vg:emotion id="emotion" name="happiness" amount="0.8" ans="inconsistent" start="0" attackPeak="0.25" relax="0.75" end="1"/>`));
  // The button showed the block running and shows it ended.
  assert.equal(await page.$eval('button[data-emotion="happiness"][data-ans="inconsistent"]', (b) => b.classList.contains('playing')), false);
});

test('moving sliders, light and tears included, ends no block: another client\'s and a preset play on', { skip }, async () => {
  // Another client's long block, on a connection that stays open for its feedback.
  const other = await openClient(daemon.ports['bml-port']);
  try {
    other.socket.write('<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" ' +
      'id="other_long"><vg:emotion id="e" name="surprise" amount="0.6" start="0" end="30"/></bml>\n');
    await waitFor('the other client\'s block start', () => other.lines.some((l) => l.includes('id="other_long:start"')));
    // And a long preset of the panel's own.
    await page.fill('#preset-duration', '30');
    await page.click('button[data-emotion="sadness"][data-ans="consistent"]');
    const preset = await waitFor('the long preset start', () => page.$$eval('#feedback li', (els) => {
      const m = els.map((e) => /id="(panel\w+_preset_sadness_\d+):start"/.exec(e.textContent)).find(Boolean);
      return m && m[1];
    }));
    const sentBefore = (await page.textContent('#log')).length;
    // Sliders up and down: an AU raised, then lowered; a tone; an effector set directly.
    await page.focus('#au4');
    await page.keyboard.press('End');
    // The raise must have gone out before the slider comes back (changes are coalesced).
    await waitFor('AU4 raised by a shift', async () =>
      /<vg:faceFacsShift id="au4" au="4" side="BOTH" amount="1"/.test((await page.textContent('#log')).slice(sentBefore)));
    await page.keyboard.press('Home');
    await page.focus('#tone-sympathetic');
    await page.keyboard.press('PageUp');
    await page.focus('#effector-pupil');
    await page.keyboard.press('End');
    // The light and the tears: shifts in MERGE blocks like the rest of the pose.
    await page.focus('#luminance');
    await page.keyboard.press('PageUp');
    await page.focus('#tears');
    await page.keyboard.press('PageUp');
    const pose = await waitFor('the last pose block ended', async () => {
      const sent = (await page.textContent('#log')).slice(sentBefore);
      const ids = [...sent.matchAll(/<bml [^>]*id="(panel\w+_pose_\d+)"/g)].map((m) => m[1]);
      if (!/effector_pupil/.test(sent) || !/vg:lightShift/.test(sent) || !/vg:tearsShift/.test(sent) || !ids.length) return false;
      const last = ids[ids.length - 1];
      const ended = await page.$$eval('#feedback li', (els, id) => els.some((e) => e.textContent.includes(`id="${id}:end"`)), last);
      return ended && { sent, ids };
    });
    // At least the raise and the lowering; the tone and effector may share a block with it.
    assert.ok(pose.ids.length >= 2, `several pose blocks were sent (${pose.ids.length})`);
    // Neither long block got an end, nor a warning: the sliders interrupted nothing.
    assert.ok(!other.lines.some((l) => l.includes('id="other_long:end"')), other.lines.join('\n'));
    assert.ok(!other.lines.some((l) => l.startsWith('<warningFeedback')), other.lines.join('\n'));
    const panelLines = await page.$$eval('#feedback li', (els) => els.map((e) => e.textContent));
    assert.ok(!panelLines.some((l) => l.includes(`id="${preset}:end"`)), `${preset} still runs`);
    assert.ok(!panelLines.some((l) => l.startsWith('<warningFeedback') && /_pose_/.test(l)), 'no warning for a pose');
    assert.equal(await page.$eval('button[data-emotion="sadness"][data-ans="consistent"]', (b) => b.classList.contains('playing')), true);
    assert.doesNotMatch(pose.sent, /REPLACE|ext:faceFacs|<vg:light |<vg:tears /, 'the poses are shifts only');
    assert.match(pose.sent, /<vg:lightShift id="light" luminance="[\d.]+" start="0" end="0.1"\/>/, 'the light as a shift');
    assert.match(pose.sent, /<vg:tearsShift id="tears" frequency="[\d.]+" side="BOTH" start="0" end="0.1"\/>/, 'the tears as a shift');
    assert.match(pose.sent, /<vg:faceFacsShift id="au4" au="4" side="BOTH" amount="0"/, 'AU4 lowered back by a shift');
  } finally {
    other.socket.destroy();
    await page.fill('#preset-duration', '3');
  }
});

test('the gaze pad and the still button go through BML and show the answer', { skip }, async () => {
  const pad = await page.$('#gaze-pad');
  const box = await pad.boundingBox();
  await page.mouse.click(box.x + box.width * 0.75, box.y + box.height * 0.25);
  // A quarter from the top right: the character's left (+X) and up, on the gaze plane.
  const position = await waitFor('the gaze block', async () => {
    const m = /<vg:target id="point" position="([-\d.]+) ([-\d.]+) ([-\d.]+)"\/>/.exec(await page.textContent('#log'));
    return m && m.slice(1).map(Number);
  });
  for (const [got, want] of position.map((v, i) => [v, [0.2, 0.15, 0.6][i]]))
    assert.ok(Math.abs(got - want) < 0.01, `gaze point ${position}`);
  await page.fill('#still-path', 'panel/test_still.png');
  await page.click('#still');
  const answer = await waitFor('the still answer', async () => {
    const t = await page.textContent('#instruction-answer');
    return /^<\?vagus still .*test_still\.png\?>$/.test(t) && t;
  });
  const written = /^<\?vagus still (.*)\?>$/.exec(answer)[1];
  assert.ok(existsSync(written), `${written} exists`);
  // A bad path is answered with a warning, shown too.
  await page.fill('#still-path', 'panel/not_a_png.txt');
  await page.click('#still');
  await waitFor('the refusal', async () => /^PARSING_FAILURE|^CANNOT_CREATE_BEHAVIOR/.test(await page.textContent('#instruction-answer')));
});

test('record start and stop go through BML; the buttons follow the answers', { skip }, async (t) => {
  await page.fill('#record-path', 'panel/test_recording.mp4');
  await page.$eval('#instruction-answer', (e) => { e.textContent = ''; });
  await page.click('#record-start');
  const answer = await waitFor('the record answer', async () => {
    const a = await page.textContent('#instruction-answer');
    return /record/.test(a) && a;
  });
  assert.match(await page.textContent('#log'), /<\?vagus record start panel\/test_recording\.mp4\?>/);
  if (/unknown instruction/i.test(answer)) {
    t.skip(`this vagusd does not serve <?vagus record?> (${answer})`);
    return;
  }
  assert.match(answer, /^<\?vagus record start .*test_recording\.mp4\?>$/);
  assert.equal(await page.isDisabled('#record-stop'), false);
  assert.equal(await page.isDisabled('#record-start'), true);
  await page.waitForTimeout(1000);
  await page.$eval('#instruction-answer', (e) => { e.textContent = ''; });
  await page.click('#record-stop');
  const stopped = await waitFor('the stop answer', async () => {
    const a = await page.textContent('#instruction-answer');
    return /^<\?vagus record stop /.test(a) && a;
  });
  assert.match(stopped, /test_recording\.mp4\?>$/);
  assert.equal(await page.isDisabled('#record-start'), false);
  assert.ok(existsSync(path.join(tmp, 'out', 'panel', 'test_recording.mp4')), stopped);
});

test('a take is recorded as a clip and becomes the stored clip to play', { skip }, async () => {
  await page.fill('#take-path', 'panel/test_take.json');
  await page.$eval('#instruction-answer', (e) => { e.textContent = ''; });
  await page.click('#take-start');
  await waitFor('the clip start answer', async () => /^<\?vagus clip start .*test_take\.json\?>$/.test(await page.textContent('#instruction-answer')));
  assert.equal(await page.isDisabled('#take-stop'), false);
  await page.waitForTimeout(500);
  await page.$eval('#instruction-answer', (e) => { e.textContent = ''; });
  await page.click('#take-stop');
  const stopped = await waitFor('the clip stop answer', async () => {
    const a = await page.textContent('#instruction-answer');
    return /^<\?vagus clip stop /.test(a) && a;
  });
  assert.match(stopped, /name=test_take /);
  assert.equal(await page.inputValue('#clip-name'), 'test_take');
  assert.equal(await page.isDisabled('#take-start'), false);
  const file = path.join(tmp, 'out', 'panel', 'test_take.json');
  assert.ok(existsSync(file), stopped);
  assert.equal(JSON.parse(readFileSync(file, 'utf8')).version, 2);
});

test('without a WebSocket the panel sends through POST /bml', { skip }, async () => {
  // A second Connection that never opens its WebSocket takes the fallback path.
  const lines = await page.evaluate(async () => {
    const { Connection } = await import('/js/connection.js');
    const got = [];
    const c = new Connection('', { onLine: (l) => got.push(l) });
    const viaSocket = await c.send('<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="post_check"/>');
    return { viaSocket, got };
  });
  assert.equal(lines.viaSocket, false);
  assert.ok(lines.got.some((l) => l.includes('id="post_check:start"')), lines.got.join('\n'));
  assert.ok(lines.got.some((l) => l.includes('id="post_check:end"')), lines.got.join('\n'));
});

let exportedClip;
test('the timeline edits keys and exports a valid clip JSON', { skip }, async () => {
  await page.fill('#tl-name', 'panel_test_clip');
  await page.dispatchEvent('#tl-name', 'change');
  await page.selectOption('#tl-track-type', 'au');
  await page.fill('#tl-au', '12');
  await page.click('#tl-add-track');
  for (const [t, v] of [[0, 0], [0.5, 0.9], [1.5, 0.2]]) {
    await page.fill('#tl-new-time', String(t));
    await page.fill('#tl-new-value', String(v));
    await page.click('#tl-add-key');
  }
  // A key added on the canvas (at about 2.5 s, 0.5), then moved with the keyboard (0.51).
  const canvas = await page.$('#tl-canvas');
  const box = await canvas.boundingBox();
  const x = 34 + (2.5 / 4) * (560 - 34 - 8), y = 8 + (1 - 0.5) * (200 - 8 - 18);
  const at = (cx, cy) => [box.x + cx * box.width / 560, box.y + cy * box.height / 200];
  await page.mouse.click(...at(x, y));
  await page.keyboard.press('ArrowUp');
  // Dragged to 3 s, 0.7; then a key added with "+" and removed with Delete.
  const y51 = 8 + (1 - 0.51) * (200 - 8 - 18);
  await page.mouse.move(...at(x, y51));
  await page.mouse.down();
  await page.mouse.move(...at(34 + (3 / 4) * (560 - 34 - 8), 8 + (1 - 0.7) * (200 - 8 - 18)), { steps: 5 });
  await page.mouse.up();
  await page.keyboard.press('+');
  assert.equal(await page.$$eval('#tl-keys tbody tr', (r) => r.length), 5);
  await page.keyboard.press('Delete');
  assert.equal(await page.$$eval('#tl-keys tbody tr', (r) => r.length), 4);
  // The second key eases out with a Bezier segment.
  await page.selectOption('#tl-keys tbody tr:nth-child(2) select', 'bezier');
  await page.fill('#tl-keys tbody tr:nth-child(2) [data-handle="out-dv"]', '0.2');
  await page.dispatchEvent('#tl-keys tbody tr:nth-child(2) [data-handle="out-dv"]', 'change');
  // A tone track too, in steps.
  await page.selectOption('#tl-track-type', 'tone');
  await page.selectOption('#tl-tone', 'parasympathetic');
  await page.click('#tl-add-track');
  await page.selectOption('#tl-track-interp', 'step');
  await page.fill('#tl-new-time', '0'); await page.fill('#tl-new-value', '0'); await page.click('#tl-add-key');
  await page.fill('#tl-new-time', '1'); await page.fill('#tl-new-value', '60'); await page.click('#tl-add-key');
  await page.click('#tl-export');
  assert.equal(await page.textContent('#tl-issues'), 'valid vagus-clip');
  const json = JSON.parse(await page.inputValue('#tl-json'));
  assert.equal(json.format, 'vagus-clip');
  assert.equal(json.version, 1);
  assert.equal(json.name, 'panel_test_clip');
  assert.equal(json.tracks.length, 2);
  const [au, tone] = json.tracks;
  assert.deepEqual([au.type, au.au, au.side, au.interpolation], ['au', 12, 'BOTH', 'linear']);
  assert.deepEqual(au.keys.slice(0, 3).map((k) => [k.time, k.value]), [[0, 0], [0.5, 0.9], [1.5, 0.2]]);
  assert.equal(au.keys.length, 4);
  assert.ok(Math.abs(au.keys[3].time - 3) < 0.05, `dragged key at ${au.keys[3].time} s`);
  assert.ok(Math.abs(au.keys[3].value - 0.7) < 0.03, `dragged key value ${au.keys[3].value}`);
  assert.equal(au.keys[1].interpolation, 'bezier');
  // Its out handle: the dv given, the default length (a third of the 1 s segment).
  assert.deepEqual(au.keys[1].out, { dt: 0.333333, dv: 0.2 });
  assert.deepEqual([tone.type, tone.tone, tone.interpolation, tone.keys.length], ['tone', 'parasympathetic', 'step', 2]);
  exportedClip = json;

  // Played as BML: the blocks run to their end without warnings.
  await page.click('#tl-play');
  const id = await waitFor('the clip blocks in the log', () => page.evaluate(() => {
    const m = /id="(panel\w+_clip_\d+)"/.exec(document.querySelector('#log').textContent);
    return m && m[1];
  }));
  // The playhead follows the daemon's clock while the clip plays, and goes at its end.
  await waitFor('the playhead', () => page.evaluate(() => window.vagusPanel.timeline.playhead > 0));
  const lines = await waitFor('the clip block end', () => page.$$eval('#feedback li', (els, b) => {
    const t = els.map((e) => e.textContent);
    return t.some((l) => l.includes(`id="${b}:end"`)) ? t : false;
  }, id));
  assert.deepEqual(lines.filter((l) => l.startsWith('<warningFeedback') && l.includes(id)), []);
  assert.equal(await page.evaluate(() => window.vagusPanel.timeline.playhead), null);
});

test('the BML log replays the session on another daemon; the exported clip loads there', { skip }, async () => {
  assert.deepEqual(pageErrors, [], 'no script errors in the page');
  const log = await page.textContent('#log');
  // The log holds what the panel sent: the pose, the preset, the gaze, the still.
  assert.match(log, /composition="MERGE">\n {2}<vg:faceFacsShift id="au12" au="12" side="BOTH" amount="1" start="0" end="0.1"\/>/);
  assert.match(log, /<vg:emotion id="emotion" name="happiness"/);
  assert.match(log, /<\?vagus still panel\/test_still\.png\?>/);
  assert.match(log, /<\?vagus advance [\d.]+\?>/);
  const panelLines = await page.$$eval('#feedback li', (els) => els.map((e) => e.textContent));
  const preset = /id="(panel\w+_preset_happiness_\d+)"/.exec(log)[1];
  const timeOf = (lines, id) => {
    const l = lines.find((x) => x.includes(`id="${id}"`));
    return l ? Number(/globalTime="([\d.]+)"/.exec(l)[1]) : NaN;
  };

  // A second daemon without pictures, whose clip library holds the exported clip.
  const data = path.join(tmp, 'data');
  mkdirSync(path.join(data, 'clips'), { recursive: true });
  for (const d of readdirSync(path.join(root, 'data'))) if (d !== 'clips') symlinkSync(path.join(root, 'data', d), path.join(data, d));
  writeFileSync(path.join(data, 'clips', 'panel_test_clip.json'), JSON.stringify(exportedClip, null, 2));
  const replay = await startDaemon(['--virtual-time', '--bml-port', '0', '--no-http', '--no-render', '--seed', '7',
    '--output-dir', path.join(tmp, 'replay')], { VAGUS_DATA: data });
  try {
    // The log as the panel's Download gives it (with the wall-clock gaps, which a virtual-time
    // replay skips), without stills and recordings (no renderer here), through the replay script.
    await page.check('#log-gaps');
    const text = (await page.textContent('#log')).split('\n').filter((l) => !/^<\?vagus (still|record)\b/.test(l)).join('\n');
    assert.match(text, /<!-- \+[\d.]+ s -->/);
    const session = path.join(tmp, 'session.bml');
    writeFileSync(session, text);
    const lines = await runReplay(['--port', String(replay.ports['bml-port']), session]);
    const warnings = lines.filter((l) => l.startsWith('<warningFeedback'));
    assert.deepEqual(warnings, [], 'the replay is accepted as it stands');
    for (const phase of ['start', 'end'])
      assert.equal(timeOf(lines, `${preset}:${phase}`), timeOf(panelLines, `${preset}:${phase}`), `replayed ${preset}:${phase} at the panel's time`);
    // The realizer's own clip reader takes the exported file.
    const play = '<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="check_clip">' +
      '<vg:animation id="a" name="panel_test_clip"/></bml>\n<?vagus advance 3?>';
    const played = await sendBml(replay.ports['bml-port'], play);
    assert.deepEqual(played.filter((l) => l.startsWith('<warningFeedback')), [], 'the exported clip plays with vg:animation');
    assert.ok(played.some((l) => l.includes('id="check_clip:end"')), played.join('\n'));
    const prediction = played.find((l) => l.startsWith('<predictionFeedback'));
    assert.match(prediction, /globalEnd="([\d.]+)"/);
    const [, s, e] = /globalStart="([\d.]+)" globalEnd="([\d.]+)"/.exec(prediction).map(Number);
    assert.ok(Math.abs(e - s - 3) < 0.06, `the clip lasts its last key (${(e - s).toFixed(3)} s)`);
    // Every shipped clip played as the panel's BML (Bezier curves, head, effectors, gaze):
    // accepted without a warning, ending when the clip ends.
    for (const name of ['surprised_look', 'nod_smile', 'embarrassed']) {
      const model = fromClipJson(JSON.parse(readFileSync(path.join(root, 'data/clips', `${name}.json`), 'utf8')));
      const { documents, blockIds } = clipToBml(model, `shipped_${name}`);
      const got = await sendBml(replay.ports['bml-port'], documents.join('\n') + `\n<?vagus advance ${clipDuration(model) + 2}?>`);
      assert.deepEqual(got.filter((l) => l.startsWith('<warningFeedback')), [], name);
      for (const b of blockIds) assert.ok(got.some((l) => l.includes(`id="${b}:end"`)), `${b} ended`);
    }
  } finally {
    await stopDaemon(replay);
  }
});

// A daemon with a token (docs/HTTP.md, "Who may ask"): the panel opened with ?token= passes it
// on, and a request without it is refused. Skipped by a vagusd that takes no --token.
const help = existsSync(vagusd) ? spawnSync(vagusd, ['--help'], { encoding: 'utf8' }) : null;
const tokenSkip = skip || (!help || !`${help.stdout}${help.stderr}`.includes('--token') ? 'this vagusd takes no --token' : false);
test('opened with ?token= the panel works against a daemon with a token', { skip: tokenSkip }, async () => {
  const token = 'panel-test-token';
  const d = await startDaemon(['--virtual-time', '--bml-port', '0', '--http-port', '0', '--web-root', 'clients/web',
    '--render-size', '320x240', '--output-dir', path.join(tmp, 'out-token'), '--token', token]);
  const tokenPage = await browser.newPage({ viewport: { width: 1400, height: 1100 } });
  try {
    const base = `http://127.0.0.1:${d.ports['http-port']}`;
    assert.equal((await fetch(`${base}/status`)).status, 401, 'no token: refused');
    await tokenPage.goto(`${base}/?token=${token}`);
    await waitFor('the WebSocket', async () => /connected/.test(await tokenPage.textContent('#connection')));
    await waitFor('the live image', () => tokenPage.$eval('#live', (img) => img.complete && img.naturalWidth === 320));
    const got = await tokenPage.evaluate(async () => {
      const { Connection } = await import('/js/connection.js');
      const lines = [];
      const c = new Connection('', { onLine: (l) => lines.push(l) });
      await c.send('<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="token_check"/>');
      return lines;
    });
    assert.ok(got.some((l) => l.includes('id="token_check:end"')), got.join('\n'));
  } finally {
    await tokenPage.close();
    await stopDaemon(d);
  }
});
