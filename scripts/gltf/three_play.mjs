// Play a glTF file's animation in three.js and print the world positions of every vertex.
// Usage: node three_play.mjs FILE.glb ANIMATION TIME... > out.json
// Prints {"times": [...], "animations": [[name, duration]], "frames": [[{name, skinned,
// positions: flat x y z (metres) per vertex}, ...] per time]}, one entry per mesh instance in
// scene order (three.js makes one Mesh per primitive; primitives sharing accessors share
// vertices, so the first of each instance is enough).
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

// three.js reports progress with the DOM's ProgressEvent, which node lacks
globalThis.ProgressEvent ??= class extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};
// three.js fetches external buffers; node's fetch has no file: URLs, so serve them here
globalThis.fetch = async (input) => {
  const url = typeof input === "string" ? input : input.url;
  return new Response(fs.readFileSync(fileURLToPath(url)));
};

const here = path.dirname(new URL(import.meta.url).pathname);
const root = process.env.FACER_NODE_MODULES || path.join(here, "..", "..", ".node", "node_modules");
let THREE, GLTFLoader;
try {
  THREE = await import(path.join(root, "three", "build", "three.module.js"));
  ({ GLTFLoader } = await import(path.join(root, "three", "examples", "jsm", "loaders", "GLTFLoader.js")));
} catch (e) {
  console.error("three.js not found in " + root + " (run: make node-tools): " + e);
  process.exit(3);
}
const [file, animName, ...timeArgs] = process.argv.slice(2);
const data = fs.readFileSync(file);
const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
const loader = new GLTFLoader();
const gltf = await new Promise((resolve, reject) =>
  loader.parse(buffer, pathToFileURL(path.dirname(path.resolve(file))).href + "/", resolve, reject));
const scene = gltf.scene;
const clip = animName === "-" ? null : gltf.animations.find((a) => a.name === animName);
if (animName !== "-" && !clip) {
  console.error(`no animation ${animName}; the file has: ` + gltf.animations.map((a) => a.name).join(", "));
  process.exit(4);
}
const mixer = new THREE.AnimationMixer(scene);
if (clip) {
  // play once and hold the last key (the default loop would wrap the end time back to 0)
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
}
// one entry per mesh instance: the primitives of one glTF mesh share their vertices (and
// their world matrix), instances of a mesh on several nodes do not share a world matrix
const meshes = [];
const seen = new Set();
scene.updateMatrixWorld(true);
scene.traverse((o) => {
  const key = o.isMesh ? o.geometry.attributes.position.uuid + o.matrixWorld.elements.join(",") : null;
  if (o.isMesh && !seen.has(key)) {
    seen.add(key);
    meshes.push(o);
  }
});
const frames = [];
const v = new THREE.Vector3();
for (const t of timeArgs.map(Number)) {
  mixer.setTime(t);
  scene.updateMatrixWorld(true);
  const frame = [];
  for (const mesh of meshes) {
    if (mesh.isSkinnedMesh) mesh.skeleton.update();
    const n = mesh.geometry.attributes.position.count;
    const out = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      mesh.getVertexPosition(i, v);
      v.applyMatrix4(mesh.matrixWorld);
      out[3 * i] = v.x; out[3 * i + 1] = v.y; out[3 * i + 2] = v.z;
    }
    frame.push({ name: mesh.name, skinned: !!mesh.isSkinnedMesh, positions: Array.from(out) });
  }
  frames.push(frame);
}
console.log(JSON.stringify({ times: timeArgs.map(Number), animations: gltf.animations.map((a) => [a.name, a.duration]), frames }));
