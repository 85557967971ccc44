// The record of everything the panel sent, in order, as text a script can replay: BML
// documents and <?vagus ...?> instructions back to back, as vagusd reads them on its BML port
// (`nc 127.0.0.1 7500 < session.bml`, or docs/PANEL.md for virtual time).
//
// Consecutive clock advances (the panel's virtual-time clock sends one every few tens of
// milliseconds) are kept as one `<?vagus advance S?>` with their sum: in virtual time feedback
// times do not depend on how an advance is split (docs/DAEMON.md), so the sum replays the same
// session. In real time the wall-clock gap before each entry is kept as a comment.

export const kMaxLogEntries = 5000;  // older entries are dropped (and counted) beyond this

export class SessionLog {
  constructor({ maxEntries = kMaxLogEntries, now = () => Date.now() } = {}) {
    this.entries = [];     // {seq, text, kind: 'document'|'instruction'|'advance', seconds, wall}
    this.dropped = 0;
    this.maxEntries = maxEntries;
    this.now = now;
    this.seq = 0;
    this.listeners = new Set();
  }

  // Adds what was sent; returns the entry (an advance may extend the last entry instead).
  add(text) {
    const adv = /^<\?vagus\s+advance\s+([0-9.]+)\s*\?>$/.exec(text.trim());
    const last = this.entries[this.entries.length - 1];
    if (adv && last && last.kind === 'advance') {
      last.seconds += Number(adv[1]);
      last.text = `<?vagus advance ${formatSeconds(last.seconds)}?>`;
      last.count += 1;
      last.wall = this.now();  // the gap to the next entry counts from the last advance
      this.emit('update', last);
      return last;
    }
    const entry = {
      seq: ++this.seq,
      text: adv ? `<?vagus advance ${formatSeconds(Number(adv[1]))}?>` : text.trim(),
      kind: adv ? 'advance' : text.trim().startsWith('<?') ? 'instruction' : 'document',
      seconds: adv ? Number(adv[1]) : 0,
      count: 1,
      wall: this.now(),
    };
    this.entries.push(entry);
    if (this.entries.length > this.maxEntries) {
      const removed = this.entries.shift();
      this.dropped += 1;
      this.emit('drop', removed);
    }
    this.emit('add', entry);
    return entry;
  }

  clear() {
    this.entries = [];
    this.dropped = 0;
    this.emit('clear', null);
  }

  on(listener) { this.listeners.add(listener); return () => this.listeners.delete(listener); }
  emit(type, entry) { for (const l of this.listeners) l(type, entry); }

  // The text of entry i (an index into entries): the entry, after its gap comment when
  // wallGaps is set (wall-clock seconds since the previous entry).
  entryText(i, { wallGaps = false } = {}) {
    const e = this.entries[i];
    const prev = this.entries[i - 1];
    const gap = wallGaps && prev ? `<!-- +${((e.wall - prev.wall) / 1000).toFixed(3)} s -->\n` : '';
    return gap + e.text + '\n';
  }

  header() {
    return this.dropped > 0 ? `<!-- ${this.dropped} earlier entries dropped (log limit ${this.maxEntries}) -->\n` : '';
  }

  // The replayable text. Comments are allowed between documents and instructions.
  text({ wallGaps = false } = {}) {
    let out = this.header();
    for (let i = 0; i < this.entries.length; ++i) out += this.entryText(i, { wallGaps });
    return out;
  }
}

export function formatSeconds(s) {
  const t = (Math.round(s * 1e6) / 1e6).toFixed(6);
  return t.replace(/0+$/, '').replace(/\.$/, '') || '0';
}
