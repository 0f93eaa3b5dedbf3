// Renders a sphere with three.js in headless Chromium (SwiftShader WebGL 2) and writes the
// linear float image as PFM (RGBA, rows bottom to top), so that a test can hold it against
// mirrorball's own render of the same scene.
//
//   node three_render.mjs --dir DIR --out OUT.pfm [--pmrem specular.ktx2 | --latlong sky.hdr]
//        [--roughness R] [--metalness M] [--size N] [--eye x,y,z] [--fov DEG]
//
// --pmrem: DIR/specular.ktx2 and DIR/mirrorball_pmrem.js from `mirrorball prefilter --preset
// three -o DIR`, used as scene.environment without three.js's PMREM pass.
// --latlong: an equirectangular .hdr in DIR, filtered by three.js's own PMREM.
// --cube 'faces/{face}.hdr': six faces ({face}, {face:px} or {face:right} names) as a
// CubeTexture, a mirror (MeshBasicMaterial's envMap).
// --mirror (with --latlong): the lat-long as a mirror's envMap, no PMREM.
// Needs three (npm install in this folder) and a Chromium (CHROMIUM, else chromium on PATH).
import { createServer } from 'node:http';
import { readFileSync, writeFileSync, existsSync } from 'node:fs';
import { spawn } from 'node:child_process';
import { join, resolve, extname, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => {
    if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
    return acc;
  }, []),
);
const dir = resolve(args.dir ?? '.');
const size = Number(args.size ?? 256);
const settings = {
  pmrem: args.pmrem ?? null,
  latlong: args.latlong ?? null,
  cube: args.cube ?? null,
  mirror: 'mirror' in args,
  roughness: Number(args.roughness ?? 0.5),
  metalness: Number(args.metalness ?? 1),
  size,
  eye: (args.eye ?? '0,0,3').split(',').map(Number),
  fov: Number(args.fov ?? 40),
};

const page = `<!doctype html><html><body><pre id="out">pending</pre>
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
const s = ${JSON.stringify(settings)};
const out = document.getElementById('out');
try {
  const canvas = document.createElement('canvas');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false });
  renderer.toneMapping = THREE.NoToneMapping;
  const scene = new THREE.Scene();
  if (s.pmrem) {
    const { loadMirrorballPMREM } = await import('/dir/mirrorball_pmrem.js');
    scene.environment = await loadMirrorballPMREM('/dir/' + s.pmrem);
  } else if (s.latlong) {
    const { HDRLoader } = await import('three/addons/loaders/HDRLoader.js');
    const tex = await new HDRLoader().loadAsync('/dir/' + s.latlong);
    tex.mapping = THREE.EquirectangularReflectionMapping;
    if (s.mirror) scene.userData.cube = tex;
    else scene.environment = tex;
  } else if (s.cube) {
    const { HDRLoader } = await import('three/addons/loaders/HDRLoader.js');
    const schemes = {
      '{face}': ['posx', 'negx', 'posy', 'negy', 'posz', 'negz'],
      '{face:px}': ['px', 'nx', 'py', 'ny', 'pz', 'nz'],
      '{face:right}': ['right', 'left', 'top', 'bottom', 'front', 'back'],
    };
    const name = (k) => Object.entries(schemes).reduce((p, [t, n]) => p.replaceAll(t, n[k]), s.cube);
    const faces = await Promise.all([0, 1, 2, 3, 4, 5].map((k) => new HDRLoader().loadAsync('/dir/' + name(k))));
    const cube = new THREE.CubeTexture(faces);
    cube.format = THREE.RGBAFormat; cube.type = faces[0].type; cube.colorSpace = THREE.LinearSRGBColorSpace;
    cube.minFilter = THREE.LinearFilter; cube.magFilter = THREE.LinearFilter; cube.generateMipmaps = false;
    cube.needsUpdate = true;
    scene.userData.cube = cube;
  }
  const material = s.cube || s.mirror
    ? new THREE.MeshBasicMaterial({ envMap: scene.userData.cube })
    : new THREE.MeshStandardMaterial({ color: 0xffffff, metalness: s.metalness, roughness: s.roughness });
  scene.add(new THREE.Mesh(new THREE.SphereGeometry(1, 512, 256), material));
  const camera = new THREE.PerspectiveCamera(s.fov, 1, 0.1, 100);
  camera.position.set(...s.eye);
  camera.lookAt(0, 0, 0);
  const target = new THREE.WebGLRenderTarget(s.size, s.size, { type: THREE.FloatType });
  renderer.setRenderTarget(target);
  renderer.setClearColor(0x000000, 0);
  renderer.render(scene, camera);
  const px = new Float32Array(s.size * s.size * 4);
  renderer.readRenderTargetPixels(target, 0, 0, s.size, s.size, px);
  const bytes = new Uint8Array(px.buffer);
  let bin = '';
  for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  // three.js swaps in a PMREM of its own for any environment it filters; a prefiltered
  // texture is bound as it is
  const bound = renderer.properties.get(material).envMap;
  const asIs = s.pmrem ? (bound === scene.environment ? 'as-is' : 'refiltered') : 'n/a';
  out.textContent = 'ok ' + asIs + ' ' + btoa(bin);
} catch (e) {
  out.textContent = 'error ' + (e && e.stack ? e.stack : e);
}
</script></body></html>`;

const types = { '.js': 'text/javascript', '.html': 'text/html', '.hdr': 'application/octet-stream' };
const threeRoot = join(here, 'node_modules', 'three');
const server = createServer((req, res) => {
  const url = decodeURIComponent(req.url.split('?')[0]);
  let file = null;
  if (url === '/') {
    res.writeHead(200, { 'content-type': 'text/html' });
    return res.end(page);
  } else if (url.startsWith('/three/')) file = join(threeRoot, url.slice(7));
  else if (url.startsWith('/dir/')) file = join(dir, url.slice(5));
  if (!file || !existsSync(file)) {
    res.writeHead(404);
    return res.end();
  }
  res.writeHead(200, { 'content-type': types[extname(file)] ?? 'application/octet-stream' });
  res.end(readFileSync(file));
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const url = `http://127.0.0.1:${server.address().port}/`;
const chromium = process.env.CHROMIUM ?? 'chromium';
const child = spawn(chromium, [
  '--headless', '--no-sandbox', '--disable-gpu-sandbox', '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', '--virtual-time-budget=120000',
  '--run-all-compositor-stages-before-draw', '--dump-dom', url,
], { stdio: ['ignore', 'pipe', 'pipe'] });
let dom = '';
let log = '';
child.stdout.on('data', (d) => (dom += d));
child.stderr.on('data', (d) => (log += d));
const code = await new Promise((ok) => child.on('close', ok));
server.close();
const m = dom.match(/<pre id="out">(ok|error|pending) ?([^<]*)<\/pre>/);
if (!m || m[1] !== 'ok') {
  console.error(`three.js render failed (chromium exit ${code}): ${m ? m[1] + ' ' + m[2] : 'no output'}\n${log.slice(-2000)}`);
  process.exit(1);
}
const [asIs, data] = m[2].split(' ');
if (settings.pmrem && asIs !== 'as-is') {
  console.error(`three.js did not use ${settings.pmrem} as it is (${asIs})`);
  process.exit(1);
}
const px = Buffer.from(data, 'base64');
writeFileSync(args.out, Buffer.concat([Buffer.from(`PF4\n${size} ${size}\n-1.0\n`), px]));
console.log(`wrote ${args.out}: ${size} x ${size} RGBA float; environment ${asIs}`);
