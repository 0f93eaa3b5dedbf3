// Parses KTX2 files with npm's ktx-parse (the parser three.js builds on) and checks what the
// KTX 2.0 specification asks of them; prints one line a file, exits 1 on the first failure.
//
//   cd scripts/validate && npm install --no-save ktx-parse@2.0.0 three && node ktx2_check.mjs FILE...
//
// Zstandard levels are inflated with three.js's decoder (zstddec, WebAssembly) and must give
// exactly the length the level index says; `--same A B` checks that two files hold the same
// texels level by level (a Zstandard file and the same texture uncompressed).
import { readFileSync } from 'node:fs';
import { read, KHR_SUPERCOMPRESSION_NONE, KHR_SUPERCOMPRESSION_ZSTD } from 'ktx-parse';
import { ZSTDDecoder } from 'three/examples/jsm/libs/zstddec.module.js';

const zstd = new ZSTDDecoder();
await zstd.init();
const raw = (c) => c.levels.map((lv) =>
  c.supercompressionScheme === KHR_SUPERCOMPRESSION_ZSTD
    ? zstd.decode(lv.levelData, lv.uncompressedByteLength) : lv.levelData);
const args = process.argv.slice(2);
if (args[0] === '--same') {
  const [a, b] = args.slice(1).map((p) => raw(read(new Uint8Array(readFileSync(p)))));
  const same = a.length === b.length && a.every((l, k) => l.length === b[k].length && l.every((x, i) => x === b[k][i]));
  console.log(`${args[1]} and ${args[2]}: ${same ? 'the same texels in every level' : 'FAIL: texels differ'}`);
  process.exit(same ? 0 : 1);
}

const TEXEL = { 97: 8, 109: 16, 122: 4, 123: 4, 131: 16 };
const BLOCK = { 131: 4 };
let failed = false;
for (const path of args) {
  const fail = (m) => { console.log(`${path}: FAIL ${m}`); failed = true; };
  const bytes = new Uint8Array(readFileSync(path));
  let c;
  try { c = read(bytes); } catch (e) { fail(`ktx-parse: ${e.message}`); continue; }
  const texel = TEXEL[c.vkFormat];
  if (!texel) { fail(`vkFormat ${c.vkFormat}`); continue; }
  const faces = c.faceCount;
  if (!(faces === 1 || faces === 6)) fail(`faceCount ${faces}`);
  if (faces === 6 && c.pixelWidth !== c.pixelHeight) fail('cube faces not square');
  if (c.pixelDepth !== 0 || c.layerCount !== 0) fail('depth or layers');
  if (c.levels.length !== Math.max(1, c.levelCount)) fail('level count');
  c.levels.forEach((lv, k) => {
    const w = Math.max(1, c.pixelWidth >> k), h = Math.max(1, c.pixelHeight >> k);
    const b = BLOCK[c.vkFormat] ?? 1;
    const want = Math.ceil(w / b) * Math.ceil(h / b) * faces * texel;
    if (lv.uncompressedByteLength !== want) fail(`level ${k}: uncompressed ${lv.uncompressedByteLength} != ${want}`);
    if (c.supercompressionScheme === KHR_SUPERCOMPRESSION_NONE && lv.levelData.byteLength !== want)
      fail(`level ${k}: ${lv.levelData.byteLength} bytes != ${want}`);
  });
  const dfd = c.dataFormatDescriptor[0];
  if (dfd.colorModel !== (BLOCK[c.vkFormat] ? 133 : 1) || dfd.transferFunction !== 1) fail(`DFD model ${dfd.colorModel} transfer ${dfd.transferFunction}`);
  if (dfd.bytesPlane[0] !== texel) fail(`bytesPlane0 ${dfd.bytesPlane[0]}`);
  const keys = Object.keys(c.keyValue);
  const sorted = [...keys].sort();
  if (keys.join() !== sorted.join()) fail(`keys not sorted: ${keys}`);
  if (!('KTXwriter' in c.keyValue)) fail('no KTXwriter');
  if (faces === 6 && !String(c.keyValue.KTXorientation ?? '').startsWith('rd')) fail('cube KTXorientation');
  if (c.supercompressionScheme === KHR_SUPERCOMPRESSION_ZSTD) {
    raw(c).forEach((l, k) => {
      if (l.length !== c.levels[k].uncompressedByteLength) fail(`level ${k}: inflates to ${l.length}`);
    });
  }
  const sc = c.supercompressionScheme === KHR_SUPERCOMPRESSION_ZSTD ? 'zstd' : 'none';
  console.log(`${path}: ok vkFormat ${c.vkFormat}, ${c.pixelWidth}x${c.pixelHeight}, ${faces} faces, ${c.levels.length} levels, ${sc}, keys ${keys.join(' ')}`);
}
process.exit(failed ? 1 : 0);
