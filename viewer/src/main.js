// The modloco replay: decodes the trajectory embedded in the page and plays it with three.js.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { decodeTrajectory } from './format.js';

const SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4, 8, 16, 32];
const PALETTE = [0xe6194b, 0x3cb44b, 0x4363d8, 0xf58231, 0x911eb4, 0x42d4f4, 0xf032e6, 0xbfef45, 0x9a6324, 0x469990,
  0x800000, 0x000075, 0xffe119, 0x808000];
const SINGLE = 0xb9bec7;
const WHEEL = 0x3a3d42;
const FLASH_WALL_SECONDS = 1.2;  // a docking flash lasts this long on screen at any speed above 0.25x
const FLASH_POOL = 24;

const $ = (id) => document.getElementById(id);
const status = $('status');

function readEmbedded() {
  const text = $('trajectory').textContent.replace(/\s+/g, '');
  const bin = atob(text);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes;
}

function fmtTime(t) {
  const m = Math.floor(t / 60);
  const s = t - 60 * m;
  return (m > 0 ? m + ':' + (s < 10 ? '0' : '') + s.toFixed(2) : s.toFixed(2)) + ' s';
}

// binary search: the last index i with a[i] <= x (0 when x is before the start)
function lastAtOrBefore(a, x) {
  let lo = 0;
  let hi = a.length - 1;
  if (hi < 0 || x <= a[0]) return 0;
  if (x >= a[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (a[mid] <= x) lo = mid;
    else hi = mid;
  }
  return lo;
}

// per segment: colours of the groups, assigned in order of appearance so that scrubbing never changes them
function prepareGroups(seg) {
  const colourOf = new Map();
  let next = 0;
  seg.groupState = seg.groups.map((g) => {
    const size = new Map();
    for (const l of g.labels) size.set(l, (size.get(l) || 0) + 1);
    let largest = -1;
    for (const [l, n] of size) {
      if (n >= 2 && !colourOf.has(l)) colourOf.set(l, PALETTE[next++ % PALETTE.length]);
      if (largest < 0 || n > size.get(largest) || (n === size.get(largest) && l < largest)) largest = l;
    }
    const colours = g.labels.map((l) => (size.get(l) >= 2 ? colourOf.get(l) : SINGLE));
    // the camera follows the largest group; while there is none, the whole swarm
    const members = [];
    g.labels.forEach((l, i) => { if (l === largest || size.get(largest) < 2) members.push(i); });
    return { frame: g.frame, colours, groups: size.size, largest: size.get(largest) || 0, members };
  });
  seg.groupFrames = seg.groupState.map((g) => g.frame);
  seg.eventTimes = seg.events.map((e) => e.time);
}

function start() {
  const began = performance.now();
  const traj = decodeTrajectory(readEmbedded());
  const segs = traj.segments.filter((s) => s.frames > 0);
  if (segs.length === 0) throw new Error('the trajectory has no frames');
  let offset = 0;
  const ids = new Set();
  let totalFrames = 0;
  let totalEvents = 0;
  for (const s of segs) {
    s.t0 = s.times[0];
    s.duration = s.times[s.frames - 1] - s.t0;
    s.offset = offset;  // where the segment starts on the global timeline (s)
    offset += s.duration;
    totalFrames += s.frames;
    totalEvents += s.events.filter((e) => e.type === 'dock').length;
    s.modules.forEach((m) => ids.add(m.id));
    prepareGroups(s);
  }
  const total = offset;
  document.title = 'modloco replay: ' + segs.map((s) => s.name).join(' + ');

  // renderer, camera, light
  const canvas = $('scene');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f5);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.005, 100);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = true;
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(0.6, -0.8, 1.5);
  scene.add(sun);

  // ground, arena wall: per segment, shown with it
  const arenaGroups = segs.map((s) => {
    const g = new THREE.Group();
    const r = s.arena_radius;
    const extent = r > 0 ? r : 2;
    const floor = new THREE.Mesh(new THREE.CircleGeometry(extent * 1.6, 96), new THREE.MeshLambertMaterial({ color: 0xdfe3e8 }));
    g.add(floor);
    const grid = new THREE.GridHelper(extent * 3, Math.round(extent * 3 / 0.1), 0xb5bcc6, 0xccd2da);
    grid.rotation.x = Math.PI / 2;
    grid.position.z = 0.0002;
    g.add(grid);
    if (r > 0) {
      const t = 0.02;
      const wallGeom = new THREE.CylinderGeometry(r + t / 2, r + t / 2, Math.max(s.wall_height, 0.005), 128, 1, true);
      wallGeom.rotateX(Math.PI / 2);
      const wall = new THREE.Mesh(wallGeom, new THREE.MeshLambertMaterial({ color: 0x8796a8, transparent: true, opacity: 0.45, side: THREE.DoubleSide }));
      wall.position.z = s.wall_height / 2;
      g.add(wall);
      const rim = new THREE.Mesh(new THREE.RingGeometry(r, r + t, 128), new THREE.MeshLambertMaterial({ color: 0x5d6b7c, side: THREE.DoubleSide }));
      rim.position.z = s.wall_height + 0.0005;
      g.add(rim);
    }
    g.visible = false;
    scene.add(g);
    return g;
  });

  // bodies: one mesh each; geometry shared per segment shape
  const wheelMat = new THREE.MeshLambertMaterial({ color: WHEEL });
  const bodyMeshes = segs.map((s) => {
    const sh = s.shape;
    const longG = new THREE.BoxGeometry(sh.long_length, sh.width, sh.height);
    const shortG = new THREE.BoxGeometry(sh.short_length, sh.width, sh.height);
    const wheelG = new THREE.CylinderGeometry(sh.wheel_radius, sh.wheel_radius, sh.wheel_width, 20);
    wheelG.rotateX(Math.PI / 2);  // three's cylinders stand on y; the physics' on z
    const g = new THREE.Group();
    const perModule = s.modules.map(() => {
      const longM = new THREE.Mesh(longG, new THREE.MeshLambertMaterial({ color: SINGLE }));
      const shortM = new THREE.Mesh(shortG, new THREE.MeshLambertMaterial({ color: SINGLE }));
      g.add(longM, shortM);
      const list = [longM, shortM];
      return list;
    });
    s.modules.forEach((m, i) => {
      if (!m.legs) return;
      for (let w = 0; w < 2; ++w) {
        const wm = new THREE.Mesh(wheelG, wheelMat);
        g.add(wm);
        perModule[i].push(wm);
      }
    });
    g.visible = false;
    scene.add(g);
    return { group: g, perModule };
  });

  // docking flashes: expanding rings at the dock, reused from a pool
  const flashGeom = new THREE.RingGeometry(0.55, 1, 48);
  const flashes = [];
  for (let i = 0; i < FLASH_POOL; ++i) {
    // drawn over everything: a dock forms between bodies that would otherwise hide it
    const m = new THREE.Mesh(flashGeom, new THREE.MeshBasicMaterial({ color: 0xff8c00, transparent: true, side: THREE.DoubleSide, depthWrite: false, depthTest: false }));
    m.renderOrder = 10;
    m.visible = false;
    scene.add(m);
    flashes.push(m);
  }

  // controls
  const playBtn = $('play');
  const speedSel = $('speed');
  const scrub = $('scrub');
  const follow = $('follow');
  SPEEDS.forEach((v) => {
    const o = document.createElement('option');
    o.value = String(v);
    o.textContent = v + '\u00d7';
    speedSel.appendChild(o);
  });
  scrub.max = String(total);
  scrub.step = 'any';
  const params = new URLSearchParams(location.hash.slice(1));
  let speed = Number(params.get('speed')) || 4;
  if (!SPEEDS.includes(speed)) SPEEDS.push(speed);
  speedSel.value = String(speed);
  let now = Math.min(Math.max(Number(params.get('t')) || 0, 0), total);
  let playing = !params.has('paused');
  if (params.has('nofollow')) follow.checked = false;
  const setPlaying = (p) => {
    playing = p;
    playBtn.textContent = p ? '\u275a\u275a' : '\u25b6';
    playBtn.title = p ? 'pause (space)' : 'play (space)';
  };
  setPlaying(playing);
  playBtn.onclick = () => {
    if (!playing && now >= total) now = 0;
    setPlaying(!playing);
  };
  speedSel.onchange = () => { speed = Number(speedSel.value); };
  scrub.oninput = () => { now = Number(scrub.value); };
  window.addEventListener('keydown', (e) => {
    if (e.target === speedSel) return;
    if (e.code === 'Space') { e.preventDefault(); playBtn.onclick(); }
    if (e.code === 'ArrowRight') now = Math.min(total, now + 1);
    if (e.code === 'ArrowLeft') now = Math.max(0, now - 1);
  });

  // how long a flash lasts in simulated seconds
  const flashSpan = () => FLASH_WALL_SECONDS * Math.max(speed, 0.25);

  // timeline: segment bands and a tick per docking event; ticks just passed glow
  const tl = $('timeline');
  const tctx = tl.getContext('2d');
  function drawTimeline(segIndex, local) {
    const w = tl.clientWidth;
    const h = tl.clientHeight;
    if (tl.width !== w || tl.height !== h) { tl.width = w; tl.height = h; }
    tctx.clearRect(0, 0, w, h);
    const x = (g) => (total > 0 ? (g / total) * w : 0);
    segs.forEach((s, i) => {
      tctx.fillStyle = i % 2 ? '#d3dae3' : '#e2e7ee';
      tctx.fillRect(x(s.offset), 0, Math.max(1, x(s.offset + s.duration) - x(s.offset)), h);
      if (segs.length > 1) {
        tctx.fillStyle = '#5b6776';
        tctx.font = '10px sans-serif';
        tctx.fillText(s.name, x(s.offset) + 3, 10);
      }
      const flash = flashSpan();
      for (const e of s.events) {
        const g = s.offset + e.time - s.t0;
        const age = i === segIndex ? local - e.time : (i < segIndex ? Infinity : -1);
        const lit = age >= 0 && age < flash;
        tctx.fillStyle = e.type === 'dock' ? (lit ? '#ff7b00' : '#d48a2c') : '#7a3fbf';
        const tw = lit ? 4 : 2;
        tctx.fillRect(x(g) - tw / 2, lit ? 0 : h * 0.3, tw, lit ? h : h * 0.7);
      }
    });
    tctx.fillStyle = '#1d2733';
    tctx.fillRect(x(now) - 1, 0, 2, h);
  }
  tl.addEventListener('pointerdown', (e) => {
    const r = tl.getBoundingClientRect();
    now = Math.min(total, Math.max(0, ((e.clientX - r.left) / r.width) * total));
  });

  function resize() {
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', resize);
  resize();

  const first = segs[0];
  const view = first.arena_radius > 0 ? first.arena_radius : 0.5;
  camera.position.set(0, -1.7 * view, 1.35 * view);
  controls.target.set(0, 0, 0);

  const pa = new THREE.Vector3();
  const pb = new THREE.Vector3();
  const qa = new THREE.Quaternion();
  const qb = new THREE.Quaternion();
  const centre = new THREE.Vector3();
  const lastCentre = new THREE.Vector3();
  let shownSeg = -1;
  let rendered = 0;
  let frameIndex = 0;
  let snap = true;  // the first view goes straight to the group
  let busyMs = 0;

  function locate(g) {
    let i = 0;
    while (i < segs.length - 1 && g > segs[i].offset + segs[i].duration) ++i;
    return i;
  }

  function update(wallDt) {
    const si = locate(now);
    const s = segs[si];
    if (si !== shownSeg) {
      segs.forEach((_, k) => { arenaGroups[k].visible = k === si; bodyMeshes[k].group.visible = k === si; });
      shownSeg = si;
    }
    const local = s.t0 + (now - s.offset);
    const f = lastAtOrBefore(s.times, local);
    const f2 = Math.min(f + 1, s.frames - 1);
    const span = s.times[f2] - s.times[f];
    const a = span > 0 ? Math.min(1, Math.max(0, (local - s.times[f]) / span)) : 0;
    frameIndex = f;
    const V = s.valuesPerFrame;
    const P = s.poses;
    const gs = s.groupState[lastAtOrBefore(s.groupFrames, f)];
    // recently docked modules glow
    const glow = new Map();
    const flash = flashSpan();
    const firstRecent = lastAtOrBefore(s.eventTimes, local - flash);
    let used = 0;
    for (let k = firstRecent; k < s.events.length; ++k) {
      const e = s.events[k];
      const age = local - e.time;
      if (age < 0) break;
      if (age >= flash || e.type !== 'dock') continue;
      const fade = 1 - age / flash;
      for (const end of [e.a, e.b]) glow.set(end.module, Math.max(glow.get(end.module) || 0, fade));
      if (used < flashes.length) {
        const m = flashes[used++];
        m.visible = true;
        m.position.set(e.where[0], e.where[1], Math.max(e.where[2], 0.001));
        const size = 0.015 + 0.07 * (1 - fade);
        m.scale.set(size, size, size);
        m.material.opacity = fade;
      }
    }
    for (let k = used; k < flashes.length; ++k) flashes[k].visible = false;
    const meshes = bodyMeshes[si].perModule;
    const idIndex = s.modules;
    for (let m = 0; m < meshes.length; ++m) {
      const list = meshes[m];
      const colour = gs.colours[m];
      const gl = glow.get(idIndex[m].id) || 0;
      for (let b = 0; b < list.length; ++b) {
        const o1 = f * V + (s.firstBody[m] + b) * 7;
        const o2 = f2 * V + (s.firstBody[m] + b) * 7;
        pa.set(P[o1], P[o1 + 1], P[o1 + 2]);
        pb.set(P[o2], P[o2 + 1], P[o2 + 2]);
        qa.set(P[o1 + 4], P[o1 + 5], P[o1 + 6], P[o1 + 3]);
        qb.set(P[o2 + 4], P[o2 + 5], P[o2 + 6], P[o2 + 3]);
        const mesh = list[b];
        mesh.position.lerpVectors(pa, pb, a);
        mesh.quaternion.slerpQuaternions(qa.normalize(), qb.normalize(), a);
        if (b < 2) {
          const mat = mesh.material;
          mat.color.setHex(colour);
          if (b === 1) mat.color.offsetHSL(0, 0, 0.12);  // the short part a shade lighter
          mat.emissive.setRGB(gl, gl * 0.8, gl * 0.3);
        }
      }
    }
    // follow the largest group: move target and camera together, smoothly
    if (follow.checked && gs.members.length > 0) {
      centre.set(0, 0, 0);
      for (const m of gs.members) {
        const o = f * V + s.firstBody[m] * 7;
        centre.x += P[o];
        centre.y += P[o + 1];
      }
      centre.multiplyScalar(1 / gs.members.length);
      const k = snap ? 1 : 1 - Math.exp(-4 * wallDt);
      snap = false;
      lastCentre.copy(controls.target);
      controls.target.lerp(centre, k);
      camera.position.add(pb.subVectors(controls.target, lastCentre));
    }
    $('clock').textContent = 't = ' + fmtTime(local);
    $('segment').textContent = segs.length > 1 ? s.name + ' (' + (si + 1) + '/' + segs.length + ')' : s.name;
    $('groups').textContent = gs.groups + ' groups, largest ' + gs.largest + ' \u00b7 frame ' + (f + 1) + '/' + s.frames;
    drawTimeline(si, local);
    if (document.activeElement !== scrub) scrub.value = String(now);
  }

  let last = performance.now();
  function tick(t) {
    const dt = Math.min(0.1, Math.max(0, (t - last) / 1000));
    last = t;
    if (playing) {
      now += dt * speed;
      if (now >= total) { now = total; setPlaying(false); }
    }
    const t0 = performance.now();
    update(dt);
    controls.update();
    renderer.render(scene, camera);
    busyMs += performance.now() - t0;
    ++rendered;
    status.dataset.updateMs = (busyMs / rendered).toFixed(2);
    status.dataset.frame = String(frameIndex);
    status.dataset.segment = String(shownSeg);
    status.dataset.time = now.toFixed(3);
    status.dataset.rendered = String(rendered);
    requestAnimationFrame(tick);
  }

  status.dataset.frames = String(totalFrames);
  status.dataset.modules = String(ids.size);
  status.dataset.segments = String(segs.length);
  status.dataset.docks = String(totalEvents);
  status.dataset.duration = total.toFixed(3);
  status.textContent = totalFrames + ' frames \u00b7 ' + ids.size + ' modules \u00b7 ' + totalEvents + ' docks \u00b7 ' +
    fmtTime(total) + ' simulated';
  update(0);
  status.dataset.loadMs = (performance.now() - began).toFixed(0);
  status.dataset.state = 'ready';
  requestAnimationFrame(tick);
}

try {
  start();
} catch (e) {
  window.modlocoFail(e);
}
