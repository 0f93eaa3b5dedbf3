// Loads KTX2 files with three.js's KTX2Loader in Node (no browser: the loader's parse path for
// uncompressed formats needs no worker) and prints what three.js makes of each: texture
// class, type, format, size and its mip levels' lengths. Exits 1 when a file is refused or a
// level's length is not width x height x faces x channels.
//
//   cd scripts/validate && npm install --no-save ktx-parse@2.0.0 three && node three_load.mjs FILE...
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { KTX2Loader } from 'three/examples/jsm/loaders/KTX2Loader.js';

const loader = new KTX2Loader();
// a WebGL renderer with no compressed-texture extensions: what matters for the uncompressed
// formats is only that the loader is initialised
loader.detectSupport({ extensions: { has: () => false, get: () => null } });
let failed = false;
for (const path of process.argv.slice(2)) {
  const buf = readFileSync(path);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  try {
    const tex = await new Promise((ok, bad) => loader.parse(ab, ok, bad));
    const types = { [THREE.HalfFloatType]: 'HalfFloat', [THREE.FloatType]: 'Float', [THREE.UnsignedInt101111Type]: 'UInt101111', [THREE.UnsignedInt5999Type]: 'UInt5999' };
    const levels = tex.mipmaps.map((m) => `${m.width}x${m.height}:${m.data.length}`);
    const ch = tex.format === THREE.RGBAFormat ? 4 : 1;
    const faces = tex.mipmaps[0].data.length / (tex.mipmaps[0].width * tex.mipmaps[0].height * ch);
    const bad = tex.mipmaps.some((m) => m.data.length !== m.width * m.height * ch * faces);
    if (bad) failed = true;
    console.log(`${path}: ${bad ? 'FAIL' : 'ok'} ${tex.constructor.name}, type ${types[tex.type] ?? tex.type}, ${tex.image.width}x${tex.image.height}, ${faces} face(s) of data a level, levels ${levels.join(' ')}`);
  } catch (e) {
    failed = true;
    console.log(`${path}: refused: ${e?.message ?? e}`);
  }
}
process.exit(failed ? 1 : 0);
