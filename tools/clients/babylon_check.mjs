// Loads .glb files with Babylon.js's glTF loader (npm babylonjs + babylonjs-loaders, pinned in
// package-lock.json) in headless Chromium with WebGL on SwiftShader, the way a Babylon page runs,
// rather than NullEngine in Node, which skips the GPU upload of morph targets and textures.
// For every animation group it jumps to the first and last frame and records how far nodes
// moved, how much morph influences and scales changed. Prints one JSON line per file behind
// FLORIGEN_RESULT: node names, morph target managers, animation groups, WebGL errors.
//   node babylon_check.mjs a.glb b.glb
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { checkEachFile } from './chromium.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const files = process.argv.slice(2);
const scripts = {
  '/babylon.js': path.join(here, 'node_modules/babylonjs/babylon.js'),
  '/babylonjs.loaders.min.js': path.join(here, 'node_modules/babylonjs-loaders/babylonjs.loaders.min.js'),
};
const page_html = `<!doctype html><html><body><canvas id="c" width="64" height="64"></canvas>
<script src="/babylon.js"></script>
<script src="/babylonjs.loaders.min.js"></script>
<script>
// Every named node's world position and scale, and every morph influence, by node name.
function snapshot(scene) {
  scene.render();
  const positions = {}, scales = {}, influences = {};
  for (const n of [...scene.transformNodes, ...scene.meshes]) {
    positions[n.name] = n.getAbsolutePosition().asArray();
    scales[n.name] = n.absoluteScaling.asArray();
    const m = n.morphTargetManager;
    if (m) for (let k = 0; k < m.numTargets; k++) influences[n.name + '#' + k] = [m.getTarget(k).influence];
  }
  return { positions, scales, influences };
}
function largestChange(a, b, which) {
  let best = 0;
  for (const k of Object.keys(a)) {
    if (which && !which(k)) continue;
    best = Math.max(best, Math.hypot(...a[k].map((v, i) => v - b[k][i])));
  }
  return best;
}
window.check = async (url) => {
  const engine = new BABYLON.Engine(document.getElementById('c'), false, { preserveDrawingBuffer: true });
  const scene = new BABYLON.Scene(engine);
  new BABYLON.ArcRotateCamera('camera', 1, 1.2, 2, new BABYLON.Vector3(0, 0.3, 0), scene);
  new BABYLON.HemisphericLight('light', new BABYLON.Vector3(0, 1, 0), scene);
  const container = await BABYLON.LoadAssetContainerAsync(url, scene, {
    pluginExtension: '.glb',
    pluginOptions: { gltf: { animationStartMode: BABYLON.GLTFLoaderAnimationStartMode.NONE } },
  });
  container.addAllToScene();
  const names = [...scene.transformNodes, ...scene.meshes].map((n) => n.name);
  const morphs = scene.meshes.filter((m) => m.morphTargetManager)
    .map((m) => ({ name: m.name, targets: m.morphTargetManager.numTargets }));
  const groups = [];
  for (const g of scene.animationGroups) {
    const fps = g.targetedAnimations.length ? g.targetedAnimations[0].animation.framePerSecond : 60;
    g.start(false, 1, g.from, g.to);
    g.pause();
    g.goToFrame(g.from);
    const first = snapshot(scene);
    g.goToFrame(g.to);
    const last = snapshot(scene);
    g.stop();
    groups.push({
      name: g.name, from: g.from / fps, to: g.to / fps, animations: g.targetedAnimations.length,
      // A petal of the plant's only flower (petal.W.I) or of flower K (flower.K.petal.W.I);
      // character classes, not backslashes, inside this template string.
      petalMoved: largestChange(first.positions, last.positions, (k) => /^(flower[.][0-9]+[.])?petal[.]/.test(k)),
      influenceChanged: largestChange(first.influences, last.influences),
      scaleChanged: largestChange(first.scales, last.scales),
    });
  }
  const gl = engine._gl;
  const webgl = gl ? gl.getError() : -1;
  engine.dispose();
  return { names, morphs, groups, webgl };
};
window.ready = true;
</script></body></html>`;

const server = http.createServer((req, res) => {
  const url = decodeURIComponent(req.url);
  if (url === '/') { res.writeHead(200, { 'content-type': 'text/html' }); return res.end(page_html); }
  if (url === '/favicon.ico') { res.writeHead(204); return res.end(); }
  const m = url.match(/^\/files\/(\d+)\.glb$/);
  const file = m ? files[Number(m[1])] : scripts[url];
  if (!file || !fs.existsSync(file)) { res.writeHead(404); return res.end(); }
  res.writeHead(200, { 'content-type': file.endsWith('.js') ? 'text/javascript' : 'model/gltf-binary' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const port = server.address().port;
let ok = false;
try {
  ok = await checkEachFile(`http://127.0.0.1:${port}/`, files, 60000);
} finally {
  server.close();
}
process.exit(ok ? 0 : 1);
