// The independent judge of Vagus renders: face-api's SSD MobileNet v1 face detector and its
// expression net (7 classes, trained on photographs of people), on the tfjs WASM backend with
// one thread, so the same image always gets the same verdict.
//
//   node judge.mjs IMAGE.png ...      one JSON line per image on stdout:
//   {"file":..., "faces":N, "score":S, "top":"happy", "p":0.99, "second":"sad", "p2":0.01,
//    "expressions":{...}}
// A file that cannot be read gets {"file":..., "error":"..."}; the exit status is 0 unless the
// judge itself cannot start.
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { PNG } from 'pngjs';

const require = createRequire(import.meta.url);
const here = path.dirname(fileURLToPath(import.meta.url));
const faceapi = require('@vladmandic/face-api/dist/face-api.node-wasm.js');
const wasmBackend = require('@tensorflow/tfjs-backend-wasm');
const tf = faceapi.tf;

// The smallest detection score that counts as a face, face-api's default.
export const kMinFaceScore = 0.5;

export async function startJudge() {
  const wasm = path.join(here, 'node_modules', '@tensorflow', 'tfjs-backend-wasm', 'dist') + path.sep;
  wasmBackend.setWasmPaths(wasm);
  wasmBackend.setThreadsCount(1);
  await tf.setBackend('wasm');
  await tf.ready();
  const models = path.join(here, 'node_modules', '@vladmandic', 'face-api', 'model');
  await faceapi.nets.ssdMobilenetv1.loadFromDisk(models);
  await faceapi.nets.faceExpressionNet.loadFromDisk(models);
  await faceapi.nets.faceLandmark68Net.loadFromDisk(models);
  return judgeFile;
}

async function judgeFile(file) {
  let png;
  try {
    png = PNG.sync.read(readFileSync(file));
  } catch (e) {
    return { file, error: String(e.message || e) };
  }
  const rgb = new Uint8Array(png.width * png.height * 3);
  for (let i = 0, j = 0; i < png.data.length; i += 4, j += 3) {
    rgb[j] = png.data[i];
    rgb[j + 1] = png.data[i + 1];
    rgb[j + 2] = png.data[i + 2];
  }
  const input = tf.tensor3d(rgb, [png.height, png.width, 3], 'int32');
  try {
    const options = new faceapi.SsdMobilenetv1Options({ minConfidence: kMinFaceScore });
    const found = await faceapi.detectAllFaces(input, options).withFaceLandmarks().withFaceExpressions();
    if (found.length === 0) return { file, faces: 0 };
    const best = found.reduce((a, b) => (b.detection.score > a.detection.score ? b : a));
    const ranked = Object.entries(best.expressions).sort((a, b) => b[1] - a[1]);
    const expressions = Object.fromEntries(ranked.map(([k, v]) => [k, Number(v.toFixed(4))]));
    return {
      file, faces: found.length, score: Number(best.detection.score.toFixed(4)),
      top: ranked[0][0], p: Number(ranked[0][1].toFixed(4)),
      second: ranked[1][0], p2: Number(ranked[1][1].toFixed(4)), expressions,
    };
  } finally {
    input.dispose();
  }
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const judge = await startJudge();
  for (const file of process.argv.slice(2)) console.log(JSON.stringify(await judge(file)));
}
