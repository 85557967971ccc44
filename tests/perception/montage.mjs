// Lays PNG tiles out in a labelled grid (the AU atlas, docs/images/au-atlas.png).
//
//   node montage.mjs OUT.png COLUMNS TILE.png=LABEL ...
// Tiles keep their size (they must share it); each gets its label in a strip above it, in a
// built-in 5x7 pixel font (A-Z, 0-9 and a few signs; other characters print as a space).
import { readFileSync, writeFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';

import { PNG } from 'pngjs';

// 5x7 glyphs, one string of 7 rows of 5 bits each ('#' set).
const kGlyphs = {
  A: ' ### #   ##   #######   ##   ##   #', B: '#### #   ##   ##### #   ##   ##### ',
  C: ' ### #   ##    #    #    #   # ### ', D: '#### #   ##   ##   ##   ##   ##### ',
  E: '######    #### #    #    #    #####', F: '######    #### #    #    #    #    ',
  G: ' ### #   ##    # ####   ##   # ####', H: '#   ##   #######   ##   ##   ##   #',
  I: ' ###   #    #    #    #    #   ### ', J: '  ###   #    #    #    # #  #  ##  ',
  K: '#   ##  # # #  ##   # #  #  # #   #', L: '#    #    #    #    #    #    #####',
  M: '#   ### ### # ##   ##   ##   ##   #', N: '#   ###  ## # ##  ###   ##   ##   #',
  O: ' ### #   ##   ##   ##   ##   # ### ', P: '#### #   ##   ##### #    #    #    ',
  Q: ' ### #   ##   ##   ## # ##  #  ## #', R: '#### #   ##   ##### # #  #  # #   #',
  S: ' #####    #     ###     #    ##### ', T: '#####  #    #    #    #    #    #  ',
  U: '#   ##   ##   ##   ##   ##   # ### ', V: '#   ##   ##   ##   ##   # # #   #  ',
  W: '#   ##   ##   ## # ## # ### ###   #', X: '#   ##   # # #   #   # # #   ##   #',
  Y: '#   ##   # # #   #    #    #    #  ', Z: '#####    #   #   #   #   #    #####',
  0: ' ### #   ##  ### # ###  ##   # ### ', 1: '  #   ##    #    #    #    #   ### ',
  2: ' ### #   #    #   #   #   #   #####', 3: '#####   #   #     #     ##   # ### ',
  4: '   #   ##  # # #  ######   #    #  ', 5: '######    ####     #    ##   # ### ',
  6: '  ##  #   #    #### #   ##   # ### ', 7: '#####    #   #   #   #    #    #   ',
  8: ' ### #   ##   # ### #   ##   # ### ', 9: ' ### #   ##   # ####    #   #  ##  ',
  '+': '       #    #  #####  #    #       ', '-': '               #####               ',
  '.': '                              ##   ', '=': '          #####     #####          ',
  '(': '   #   #   #    #    #     #     # ', ')': ' #     #     #    #    #   #   #   ',
};

const kScale = 2;           // font pixels per glyph bit
const kLabelRows = 7 * kScale + 8;

function drawLabel(img, x0, y0, text) {
  let x = x0;
  for (const ch of text.toUpperCase()) {
    const glyph = kGlyphs[ch];
    if (glyph)
      for (let r = 0; r < 7; ++r)
        for (let c = 0; c < 5; ++c) {
          if (glyph[r * 5 + c] !== '#') continue;
          for (let dy = 0; dy < kScale; ++dy)
            for (let dx = 0; dx < kScale; ++dx) {
              const px = x + c * kScale + dx, py = y0 + r * kScale + dy;
              if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
              const i = (py * img.width + px) * 4;
              img.data[i] = img.data[i + 1] = img.data[i + 2] = 235;
              img.data[i + 3] = 255;
            }
        }
    x += 6 * kScale;
  }
}

export function montage(out, columns, tiles) {
  const images = tiles.map(({ file }) => PNG.sync.read(readFileSync(file)));
  const w = images[0].width, h = images[0].height;
  for (const [i, im] of images.entries())
    if (im.width !== w || im.height !== h) throw new Error(`${tiles[i].file}: ${im.width}x${im.height}, not ${w}x${h}`);
  const rows = Math.ceil(images.length / columns);
  const sheet = new PNG({ width: columns * w, height: rows * (h + kLabelRows) });
  sheet.data.fill(0);
  for (let i = 3; i < sheet.data.length; i += 4) sheet.data[i] = 255;
  images.forEach((im, k) => {
    const ox = (k % columns) * w, oy = Math.floor(k / columns) * (h + kLabelRows);
    drawLabel(sheet, ox + 6, oy + 4, tiles[k].label);
    PNG.bitblt(im, sheet, 0, 0, w, h, ox, oy + kLabelRows);
  });
  writeFileSync(out, PNG.sync.write(sheet));
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const [out, columns, ...rest] = process.argv.slice(2);
  if (!out || !(Number(columns) > 0) || rest.length === 0) {
    console.error('usage: node montage.mjs OUT.png COLUMNS TILE.png=LABEL ...');
    process.exit(2);
  }
  montage(out, Number(columns), rest.map((arg) => {
    const eq = arg.lastIndexOf('=');
    return eq > 0 ? { file: arg.slice(0, eq), label: arg.slice(eq + 1) } : { file: arg, label: '' };
  }));
}
