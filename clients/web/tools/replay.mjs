#!/usr/bin/env node
// Replays a control panel session (the BML log's Copy or Download) on a vagusd BML port and
// prints the feedback. Node's standard library only.
//
//   node clients/web/tools/replay.mjs [--host H] [--port P] [--wall] [--strict] [--quiet] FILE|-
//
// The log is BML documents and <?vagus ...?> instructions back to back. In virtual time its
// <?vagus advance S?> entries move the clock as the panel did, so the replay gives the same
// feedback times. --wall honours the `<!-- +S s -->` gaps (the panel's "wall-clock gaps"),
// for a real-time daemon. The script ends once the daemon has answered a final
// <?vagus time?> barrier (blocks still running, such as the panel's held pose, keep running).
// Exit status: 0 done; 1 --strict and a warning arrived; 2 timeout; 3 usage or connection error.
import net from 'node:net';
import { readFileSync } from 'node:fs';

export const kDefaultTimeoutSeconds = 120;
// Advances longer than this are sent in pieces (the daemon's --max-advance defaults to 3600 s,
// and feedback does not depend on how an advance is split).
export const kMaxAdvancePiece = 60;

// Splits a session into items: {kind: 'document'|'instruction'|'gap', text, seconds}.
// Documents are found as the panel writes them: from `<bml` to the first `</bml>` (or a
// self-closing root); comments other than gaps are dropped.
export function splitSession(text) {
  const items = [];
  let i = 0;
  while (i < text.length) {
    while (i < text.length && /\s/.test(text[i])) ++i;
    if (i >= text.length) break;
    const rest = text.slice(i);
    let end;
    if (rest.startsWith('<!--')) {
      end = rest.indexOf('-->');
      if (end < 0) throw new SyntaxError(`unclosed comment at offset ${i}`);
      const gap = /^<!--\s*\+([\d.]+)\s*s\s*-->$/.exec(rest.slice(0, end + 3));
      if (gap) items.push({ kind: 'gap', seconds: Number(gap[1]) });
      i += end + 3;
    } else if (rest.startsWith('<?xml')) {
      end = rest.indexOf('?>');
      i += end + 2;
    } else if (rest.startsWith('<?')) {
      end = rest.indexOf('?>');
      if (end < 0) throw new SyntaxError(`unclosed instruction at offset ${i}`);
      items.push({ kind: 'instruction', text: rest.slice(0, end + 2) });
      i += end + 2;
    } else if (/^<bml[\s/>]/.test(rest)) {
      const open = rest.indexOf('>');
      if (open > 0 && rest[open - 1] === '/') end = open + 1;
      else {
        const close = rest.indexOf('</bml>');
        if (close < 0) throw new SyntaxError(`document at offset ${i} does not end`);
        end = close + '</bml>'.length;
      }
      items.push({ kind: 'document', text: rest.slice(0, end) });
      i += end;
    } else {
      throw new SyntaxError(`unexpected text at offset ${i}: ${rest.slice(0, 40)}`);
    }
  }
  return items;
}

// Long advances cut into pieces of at most kMaxAdvancePiece seconds.
export function splitAdvances(items) {
  const out = [];
  for (const it of items) {
    const m = it.kind === 'instruction' && /^<\?vagus\s+advance\s+([\d.]+)\s*\?>$/.exec(it.text);
    if (!m || Number(m[1]) <= kMaxAdvancePiece) { out.push(it); continue; }
    let left = Number(m[1]);
    while (left > 1e-9) {
      const piece = Math.min(kMaxAdvancePiece, left);
      out.push({ kind: 'instruction', text: `<?vagus advance ${Number(piece.toFixed(6))}?>` });
      left = Number((left - piece).toFixed(6));
    }
  }
  return out;
}

// Sends the items; resolves with every feedback line before the final barrier's answer.
export function replay(items, { host = '127.0.0.1', port, wall = false, onLine = () => {}, timeoutSeconds = kDefaultTimeoutSeconds } = {}) {
  return new Promise((resolve, reject) => {
    const socket = net.connect(port, host);
    const lines = [];
    let buffer = '', owed = 1, done = false;
    const timer = setTimeout(() => finish(new Error(`no final answer after ${timeoutSeconds} s`)), timeoutSeconds * 1000);
    function finish(error) {
      if (done) return;
      done = true;
      clearTimeout(timer);
      socket.destroy();
      if (error) { error.lines = lines; reject(error); } else resolve(lines);
    }
    for (const it of items) if (it.kind === 'instruction' && /^<\?vagus\s+(advance|time)\b/.test(it.text)) ++owed;
    socket.on('error', (e) => finish(e));
    socket.on('data', (chunk) => {
      buffer += chunk;
      let n;
      while ((n = buffer.indexOf('\n')) >= 0) {
        const line = buffer.slice(0, n).trim();
        buffer = buffer.slice(n + 1);
        if (!line) continue;
        if (/^<\?vagus time /.test(line) && --owed === 0) return finish();
        // A refused advance (a real-time daemon) is answered by a warning instead of a time.
        if (/^<warningFeedback\b[^>]*\bid=""/.test(line) && line.includes('vagus advance') && --owed === 0) {
          lines.push(line);
          onLine(line);
          return finish();
        }
        lines.push(line);
        onLine(line);
      }
    });
    socket.on('connect', async () => {
      for (const it of items) {
        if (it.kind === 'gap') {
          if (wall) await new Promise((r) => setTimeout(r, it.seconds * 1000));
          continue;
        }
        socket.write(it.text + '\n');
      }
      socket.write('<?vagus time?>\n');
    });
  });
}

async function main(argv) {
  const opts = { host: '127.0.0.1', port: 7500, wall: false, strict: false, quiet: false, file: null };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--host') opts.host = argv[++i];
    else if (a === '--port') opts.port = Number(argv[++i]);
    else if (a === '--wall') opts.wall = true;
    else if (a === '--strict') opts.strict = true;
    else if (a === '--quiet') opts.quiet = true;
    else if (a === '--help' || a === '-h') {
      process.stdout.write('usage: replay.mjs [--host H] [--port P] [--wall] [--strict] [--quiet] FILE|-\n');
      return 0;
    } else if (!opts.file) opts.file = a;
    else { process.stderr.write(`replay: unexpected argument ${a}\n`); return 3; }
  }
  if (!opts.file || !Number.isInteger(opts.port)) { process.stderr.write('replay: a session file (or -) is needed\n'); return 3; }
  let items;
  try {
    items = splitAdvances(splitSession(readFileSync(opts.file === '-' ? 0 : opts.file, 'utf8')));
  } catch (e) {
    process.stderr.write(`replay: ${e.message}\n`);
    return 3;
  }
  let warned = false;
  try {
    await replay(items, {
      ...opts,
      onLine: (line) => {
        if (line.startsWith('<warningFeedback')) warned = true;
        if (!opts.quiet || line.startsWith('<warningFeedback')) process.stdout.write(line + '\n');
      },
    });
  } catch (e) {
    process.stderr.write(`replay: ${e.message}\n`);
    return /no final answer/.test(e.message) ? 2 : 3;
  }
  return opts.strict && warned ? 1 : 0;
}

if (import.meta.url === `file://${process.argv[1]}`) process.exitCode = await main(process.argv.slice(2));
