// Loads .glb files with three.js's GLTFLoader in headless Chromium (WebGL on SwiftShader), plays
// every clip with an AnimationMixer, and prints one JSON line per file behind FLORIGEN_RESULT:
// clip names, durations and track counts, node names, morph target counts, and the scene's
// bounds (morphs and skins applied) at each clip's start, middle and end (and each skinned
// mesh's, by its glTF node name), each material's
// physical properties as three.js applied them (transmission, sheen, clear coat, normal map), and
// every node's world origin and the world position of its local point (5, 5, 5) cm at nine times
// through each clip (to compare the motion of two encodings of one plant). Files with
// EXT_meshopt_compression are decoded with three.js's own MeshoptDecoder.
//   node three_check.mjs a.glb b.glb
import { checkEachFile } from './chromium.mjs';
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const files = process.argv.slice(2);
const page_html = `<!doctype html><html><body>
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
const SAMPLES = 9;
const nodePoints = (scene) => {
  const out = {};
  const probe = new THREE.Vector3();
  scene.traverse((o) => {
    const name = o.userData.name ?? o.name;
    if (!name) return;
    const origin = new THREE.Vector3().setFromMatrixPosition(o.matrixWorld);
    probe.set(0.05, 0.05, 0.05).applyMatrix4(o.matrixWorld);
    out[name] = [...origin.toArray(), ...probe.toArray()];
  });
  return out;
};
// Each leaf's season-stage meshes (nodes leaf.<i>.<stage>, drawn in <species>.leaf.<stage>):
// their world bounds with the morphs applied, by node name.
const leafStages = (scene) => {
  const out = {};
  scene.traverse((o) => {
    if (!o.isMesh || o.isSkinnedMesh || !o.material || !/\.leaf\.[a-z]+$/.test(o.material.name)) return;
    const box = new THREE.Box3().setFromObject(o, true);
    out[o.userData.name ?? o.name] = [...box.min.toArray(), ...box.max.toArray()];
  });
  return out;
};
window.check = async (url) => {
  const gltf = await new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).loadAsync(url);
  const names = [];
  let morphMeshes = 0, textures = new Set();
  const materials = {};
  gltf.scene.traverse((o) => {
    if (o.isMesh && o.material) {
      const m = o.material;
      materials[m.name] = {
        type: m.type, roughness: m.roughness, normalMap: Boolean(m.normalMap),
        transmission: m.transmission ?? 0, ior: m.ior ?? 1.5, specularIntensity: m.specularIntensity ?? 1,
        sheen: m.sheen ?? 0, sheenColor: m.sheenColor ? m.sheenColor.toArray() : null, sheenRoughness: m.sheenRoughness ?? 0,
        clearcoat: m.clearcoat ?? 0, clearcoatRoughness: m.clearcoatRoughness ?? 0,
        vertexTangents: Boolean(o.geometry.attributes.tangent),
      };
    }
    names.push(o.userData.name ?? o.name); // three.js strips "." from o.name; the glTF name is kept here
    if (o.isMesh && o.morphTargetInfluences) morphMeshes++;
    if (o.isMesh && o.material && o.material.map) textures.add(o.material.map.uuid);
  });
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clips = [];
  for (const clip of gltf.animations) {
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    const bounds = [], skinnedBounds = [];
    for (const f of [0, 0.5, 1]) {
      mixer.setTime(clip.duration * f);
      gltf.scene.updateMatrixWorld(true);
      const box = new THREE.Box3().setFromObject(gltf.scene, true);
      bounds.push([box.min.toArray(), box.max.toArray()]);
      const each = {};
      gltf.scene.traverse((o) => {
        if (!o.isSkinnedMesh) return;
        const b = new THREE.Box3().setFromObject(o, true);
        each[o.userData.name ?? o.name] = [b.min.toArray(), b.max.toArray()];
      });
      skinnedBounds.push(each);
    }
    const points = [], stages = [];
    for (let k = 0; k < SAMPLES; k++) {
      action.reset().play(); // a finished, clamped action is paused: start it again
      mixer.setTime(clip.duration * k / (SAMPLES - 1));
      gltf.scene.updateMatrixWorld(true);
      points.push(nodePoints(gltf.scene));
      stages.push(leafStages(gltf.scene));
    }
    action.stop();
    clips.push({ name: clip.name, duration: clip.duration, tracks: clip.tracks.length, bounds, skinnedBounds, points, stages });
  }
  const r = new THREE.WebGLRenderer();
  r.setSize(64, 64);
  const cam = new THREE.PerspectiveCamera(30, 1, 0.01, 100);
  cam.position.set(0, 0.5, 2);
  r.render(gltf.scene, cam);
  return { clips, names, morphMeshes, materials, textures: textures.size, webgl: r.getContext().getError() };
};
window.ready = true;
</script></body></html>`;

const server = http.createServer((req, res) => {
  const url = decodeURIComponent(req.url);
  let file = null;
  if (url === '/') { res.writeHead(200, { 'content-type': 'text/html' }); return res.end(page_html); }
  if (url === '/favicon.ico') { res.writeHead(204); return res.end(); }
  if (url.startsWith('/three/')) file = path.join(here, 'node_modules/three', url.slice('/three/'.length));
  const m = url.match(/^\/files\/(\d+)\.glb$/);
  if (m) file = files[Number(m[1])];
  if (!file || !fs.existsSync(file)) { res.writeHead(404); return res.end(); }
  const type = file.endsWith('.js') ? 'text/javascript' : 'application/octet-stream';
  res.writeHead(200, { 'content-type': type });
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const port = server.address().port;
let ok = false;
try {
  ok = await checkEachFile(`http://127.0.0.1:${port}/`, files, 30000);
} finally {
  server.close();
}
process.exit(ok ? 0 : 1);
