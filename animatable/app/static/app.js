// The animatable viewer: upload, follow the job, show the rigged character with its skeleton, a bone's weights as a
// heat map, input pose vs rest pose, and motions with play/pause and a timeline. window.appState mirrors what is on
// screen so tests can read it.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const $ = (id) => document.getElementById(id);
const state = window.appState = { status: 'idle', job: null, bones: 0, heatBone: -1, heatSum: 0, pose: 'input',
                                  clip: null, playing: false, time: 0, frames: 0, warnings: [] };

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeeeeea);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(2, 4, 3);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
const controls = new OrbitControls(camera, renderer.domElement);
const clock = new THREE.Clock();
let current = null;   // { root, meshes, skeleton, helper, saved, mixer, action }
let info = { motions: [], fbx: false };

function resize() {
  const { clientWidth: w, clientHeight: h } = $('view');
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

renderer.setAnimationLoop(() => {
  const dt = clock.getDelta();
  if (current && current.mixer && state.playing) {
    current.mixer.update(dt);
    state.time = current.action.time;
    state.frames += 1;
    $('timeline').value = state.time / current.action.getClip().duration;
  }
  controls.update();
  renderer.render(scene, camera);
});

// ---- upload and job progress ----
$('file').addEventListener('change', () => { $('rig').disabled = !$('file').files.length; });
const drop = $('drop');
drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
drop.addEventListener('dragleave', () => drop.classList.remove('over'));
drop.addEventListener('drop', (e) => {
  e.preventDefault();
  drop.classList.remove('over');
  if (e.dataTransfer.files.length) {
    $('file').files = e.dataTransfer.files;
    $('rig').disabled = false;
  }
});

$('upload').addEventListener('submit', async (e) => {
  e.preventDefault();
  const form = new FormData();
  form.append('file', $('file').files[0]);
  const f = e.target.elements;
  form.append('skeleton', f.skeleton.value);
  form.append('weights', f.weights.value);
  form.append('fingers', f.fingers.checked ? '1' : '0');
  form.append('keep_pose', f.keep_pose.checked ? '1' : '0');
  form.append('upright', f.upright.checked ? '1' : '0');
  form.append('up', f.up.value);
  $('error').textContent = '';
  $('stages').innerHTML = '<li>uploading…</li>';
  state.status = 'uploading';
  const res = await fetch('/api/jobs', { method: 'POST', body: form });
  const job = await res.json();
  if (!res.ok) return fail(job.error);
  state.job = job;
  poll(job.id, performance.now());
});

async function poll(id, started) {
  const job = await (await fetch(`/api/jobs/${id}`)).json();
  state.status = job.status;
  state.job = job;
  const waited = ((performance.now() - started) / 1000).toFixed(1);
  $('stages').innerHTML = job.stages.map(([name, s]) => `<li>${name} ${s.toFixed(2)} s</li>`).join('') +
    (job.status === 'done' || job.status === 'failed' ? '' : `<li>${job.status}… (${waited} s)</li>`);
  if (job.status === 'failed') return fail(job.error);
  if (job.status !== 'done') return setTimeout(() => poll(id, started), 250);
  showReport(job);
  await load(characterUrl(''));
}

function fail(message) {
  state.status = 'failed';
  $('error').textContent = message || 'failed';
}

function characterUrl(motion, fmt = 'glb', forView = true) {
  const q = new URLSearchParams();
  if (motion) q.set('motion', motion);
  if (forView && state.job.splats) q.set('view', '1');
  return `/api/jobs/${state.job.id}/character.${fmt}?${q}`;
}

function showReport(job) {
  state.warnings = job.report.warnings;
  const notes = job.report.warnings.map((w) => `<li>${w}</li>`);
  if (job.report.turned_deg) {                              // the rig stood it up: the way back where that was wrong
    notes.push(`<li>stood up (turned ${Math.round(job.report.turned_deg)}°); if it already stood upright in the file, ` +
               'rig it again with “it stands upright in the file” ticked</li>');
  }
  if (job.report.arms_down) {                               // arms hanging: read again by the arms-down network
    notes.push("<li>read again with its arms down, by the network trained on such stances</li>");
  }
  if (job.report.arms_raised) {                             // an A-pose: read again with its arms raised to a T-pose
    notes.push("<li>read again with its arms raised, as the network reads a T-pose best</li>");
  }
  if (job.report.pedestal) {                                // it stood on a base: left out of the reading
    notes.push(`<li>its base (${job.report.pedestal} vertices) bound to a joint of its own, “base”, that no motion moves</li>`);
  }
  $('warnings').innerHTML = notes.join('') ||
    `<li style="color:#484">no warnings (confidence ${job.report.confidence})</li>`;
  $('controls').hidden = false;
  updateDownloads();
}

function updateDownloads() {
  const m = $('motion').value;
  const links = [`<a href="${characterUrl(m, 'glb', false)}" download>GLB${m ? ' with ' + m : ''}</a>`];
  if (info.fbx) links.push(`<a href="${characterUrl(m, 'fbx', false)}" download>FBX</a>`);
  if (state.job.splats) links.push(`<a href="${characterUrl('', 'ply', false)}" download>rigged splats (PLY)</a>`);
  $('downloads').innerHTML = 'Download: ' + links.join(' · ');
}

// ---- the character in the scene ----
async function load(url) {
  const gltf = await new GLTFLoader().loadAsync(url);
  if (current) { scene.remove(current.root); scene.remove(current.helper); }
  const root = gltf.scene;
  const meshes = [];
  root.traverse((o) => { if (o.isSkinnedMesh) { meshes.push(o); o.userData.material = o.material; } });
  const skeleton = meshes[0].skeleton;
  const helper = new THREE.SkeletonHelper(root);
  helper.material.depthTest = false;
  helper.renderOrder = 1;
  scene.add(root, helper);
  const saved = skeleton.bones.map((b) => [b.position.clone(), b.quaternion.clone(), b.scale.clone()]);
  current = { root, meshes, skeleton, helper, saved, mixer: null, action: null };
  const bones = skeleton.bones.map((b, i) => [b, i]).filter(([b]) => !b.userData.end);
  state.bones = bones.length;
  if ($('bone').options.length !== bones.length + 1) {
    $('bone').innerHTML = '<option value="-1">(none)</option>' +
      bones.map(([b, i]) => `<option value="${i}">${b.name.replace(/^mixamorig:?/, '')}</option>`).join('');
  }
  frame(root);
  if (gltf.animations.length) {
    current.mixer = new THREE.AnimationMixer(root);
    current.action = current.mixer.clipAction(gltf.animations[0]);
    current.action.play();
    current.action.paused = false;
    current.mixer.setTime(0);
    state.clip = gltf.animations[0].name;
  } else {
    state.clip = null;
  }
  state.playing = false;
  state.time = 0;
  $('play').disabled = $('timeline').disabled = !current.action;
  $('play').textContent = 'Play';
  setPose(current.action ? 'input' : $('pose').value);
  heat(Number($('bone').value));
}

function frame(root) {
  if (state.framed) return;
  const box = new THREE.Box3().setFromObject(root);
  const size = box.getSize(new THREE.Vector3()).length();
  const centre = box.getCenter(new THREE.Vector3());
  controls.target.copy(centre);
  camera.position.copy(centre).add(new THREE.Vector3(0, size * 0.1, size * 1.3));
  camera.near = size / 100;
  camera.far = size * 100;
  camera.updateProjectionMatrix();
  state.framed = true;
}

function setPose(which) {
  state.pose = which;
  $('pose').value = which;
  const { skeleton, saved } = current;
  if (which === 'rest') skeleton.pose();
  else skeleton.bones.forEach((b, i) => { b.position.copy(saved[i][0]); b.quaternion.copy(saved[i][1]); b.scale.copy(saved[i][2]); });
}

function heat(bone) {
  state.heatBone = bone;
  let total = 0;
  for (const mesh of current.meshes) {
    if (bone < 0) { mesh.material = mesh.userData.material; continue; }
    const g = mesh.geometry;
    const idx = g.attributes.skinIndex, wt = g.attributes.skinWeight;
    const colors = new Float32Array(idx.count * 3);
    for (let v = 0; v < idx.count; v++) {
      let w = 0;
      for (let j = 0; j < idx.itemSize; j++) if (idx.getComponent(v, j) === bone) w += wt.getComponent(v, j);
      total += w;
      colors[3 * v] = 0.15 + 0.85 * w; colors[3 * v + 1] = 0.15 + 0.6 * w * (1 - w) * 4 * 0.5; colors[3 * v + 2] = 0.6 * (1 - w);
    }
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    mesh.material = new THREE.MeshLambertMaterial({ vertexColors: true });
  }
  state.heatSum = total;
}

$('bone').addEventListener('change', (e) => heat(Number(e.target.value)));
$('pose').addEventListener('change', (e) => {
  if (current.action) { state.playing = false; $('play').textContent = 'Play'; }
  setPose(e.target.value);
});
$('play').addEventListener('click', () => {
  if (!current.action) return;
  state.playing = !state.playing;
  $('play').textContent = state.playing ? 'Pause' : 'Play';
});
$('timeline').addEventListener('input', (e) => {
  if (!current.action) return;
  current.mixer.setTime(Number(e.target.value) * current.action.getClip().duration);
  state.time = current.action.time;
});
$('motion').addEventListener('change', async (e) => {
  updateDownloads();
  await load(characterUrl(e.target.value));
});
$('bvh').addEventListener('change', async () => {
  const form = new FormData();
  form.append('file', $('bvh').files[0]);
  const res = await fetch(`/api/jobs/${state.job.id}/motions`, { method: 'POST', body: form });
  const body = await res.json();
  if (!res.ok) return fail(body.error);
  $('motion').insertAdjacentHTML('beforeend', `<option value="${body.name}">${$('bvh').files[0].name}</option>`);
  $('motion').value = body.name;
  $('motion').dispatchEvent(new Event('change'));
});

fetch('/api/info').then((r) => r.json()).then((body) => {
  info = body;
  $('motion').innerHTML = '<option value="">(none)</option>' +
    body.motions.map((m) => `<option value="${m.name}" title="${m.description}">${m.name}</option>`).join('');
  state.ready = true;
});
