// The modloco replay: decodes the trajectory embedded in the page and plays it with three.js.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { Line2 } from 'three/examples/jsm/lines/Line2.js';
import { LineGeometry } from 'three/examples/jsm/lines/LineGeometry.js';
import { LineMaterial } from 'three/examples/jsm/lines/LineMaterial.js';
import { decodeTrajectory } from './format.js';

const SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4, 8, 16, 32];
const PALETTE = [0xe6194b, 0x3cb44b, 0x4363d8, 0xf58231, 0x911eb4, 0x42d4f4, 0xf032e6, 0xbfef45, 0x9a6324, 0x469990,
  0x800000, 0x000075, 0xffe119, 0x808000];
const SINGLE = 0xb9bec7;
const WHEEL = 0x3a3d42;
const FLASH_WALL_SECONDS = 1.2;  // a docking flash lasts this long on screen at any speed above 0.25x
const FLASH_POOL = 24;
const TRAIL = 0xd9480f;
const TRAIL_LIFT = 0.002;  // m above the ground, so the ground never hides the trail
const DEAD_ZONE = 0.3;     // the camera lets the group move this fraction of its framing radius before it follows

const $ = (id) => document.getElementById(id);
const status = $('status');

function readEmbedded() {
  const text = $('trajectory').textContent.replace(/\s+/g, '');
  const bin = atob(text);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes;
}

// plain seconds: a clock that reads 4:05.40 s mixes two notations
function fmtTime(t) {
  return t.toFixed(2) + ' s';
}

// the ground's grid, drawn by the GPU at any distance: lines every centimetre, 10 cm and metre, each about a
// pixel wide on screen and faded out where they would crowd closer than a few pixels (fwidth: how far the
// ground coordinate moves from one pixel to the next)
function gridMaterial() {
  return new THREE.ShaderMaterial({
    transparent: true,
    depthWrite: false,
    polygonOffset: true,
    polygonOffsetFactor: -1,
    polygonOffsetUnits: -1,
    vertexShader: `
      varying vec2 vGround;
      void main() {
        vec4 w = modelMatrix * vec4(position, 1.0);
        vGround = w.xy;
        gl_Position = projectionMatrix * viewMatrix * w;
      }`,
    fragmentShader: `
      varying vec2 vGround;
      float lines(float spacing, float width) {
        vec2 c = vGround / spacing;
        vec2 d = fwidth(c);
        vec2 g = abs(fract(c - 0.5) - 0.5) / max(d, vec2(1e-6));
        float line = 1.0 - clamp(min(g.x, g.y) / width, 0.0, 1.0);
        return line * (1.0 - smoothstep(0.08, 0.25, max(d.x, d.y)));
      }
      void main() {
        float a = max(max(0.35 * lines(0.01, 0.8), 0.7 * lines(0.1, 1.0)), 0.95 * lines(1.0, 1.6));
        gl_FragColor = vec4(0.36, 0.41, 0.48, a);
      }`,
  });
}

// per frame, the centre of the modules the camera follows (their long and short parts, weighted by volume as
// for a uniform density; wheels left out), the frame the followed set last changed, and the path's length
// since then: the trail and the distance readout
function prepareTrail(seg) {
  const F = seg.frames;
  const V = seg.valuesPerFrame;
  const wl = seg.shape.long_length;
  const ws = seg.shape.short_length;
  const centres = new Float32Array(3 * F);
  const path = new Float64Array(F);
  seg.trailStart = new Int32Array(F);
  let gi = 0;
  let followed = null;
  let start = 0;
  for (let f = 0; f < F; ++f) {
    while (gi + 1 < seg.groupState.length && seg.groupState[gi + 1].frame <= f) ++gi;
    const gs = seg.groupState[gi];
    const key = gs.members.join(',');
    if (key !== followed) {
      followed = key;
      start = f;
    }
    let x = 0;
    let y = 0;
    let z = 0;
    for (const m of gs.members) {
      const o = f * V + seg.firstBody[m] * 7;
      x += wl * seg.poses[o] + ws * seg.poses[o + 7];
      y += wl * seg.poses[o + 1] + ws * seg.poses[o + 8];
      z += wl * seg.poses[o + 2] + ws * seg.poses[o + 9];
    }
    const w = gs.members.length * (wl + ws) || 1;
    centres.set([x / w, y / w, z / w], 3 * f);
    seg.trailStart[f] = start;
    path[f] = start === f ? 0
      : path[f - 1] + Math.hypot(centres[3 * f] - centres[3 * f - 3], centres[3 * f + 1] - centres[3 * f - 2]);
  }
  seg.centres = centres;
  seg.path = path;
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

// the on-line learning's record (docs/learning.md, "Replay"): every window's learning time, reward and best so far,
// and which segments show which window (their names say, "learning window W at ...")
function prepareLearning(header, segs) {
  const l = header.learning;
  if (!l || !Array.isArray(l.windows) || l.windows.length === 0) return null;
  const win = l.windows;
  for (const s of segs) {
    const m = /^learning window (\d+) /.exec(s.name);
    s.learnWindow = m && Number(m[1]) < win.length ? Number(m[1]) : -1;
  }
  let top = 0;
  for (const w of win) top = Math.max(top, w[1], w[2]);
  return { windows: win, rewardTime: l.reward_time || 20, end: win[win.length - 1][0], top: top > 0 ? top * 1.1 : 1 };
}

function drawLearning(canvas, L, segs, current) {
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const c = canvas.getContext('2d');
  c.clearRect(0, 0, w, h);
  const left = 34;
  const bottom = h - 16;
  const x = (t) => left + (t / L.end) * (w - left - 8);
  const y = (r) => bottom - (r / L.top) * (bottom - 16);
  c.strokeStyle = '#9aa5b1';
  c.beginPath();
  c.moveTo(left, 12);
  c.lineTo(left, bottom);
  c.lineTo(w - 6, bottom);
  c.stroke();
  c.fillStyle = '#4d5968';
  c.font = '10px sans-serif';
  c.fillText(L.top.toFixed(2), 2, 18);
  c.fillText('0', left - 10, bottom);
  c.fillText('m / ' + L.rewardTime + ' s', left + 4, 10);
  const minutes = L.end >= 120;
  c.textAlign = 'right';
  c.fillText((minutes ? (L.end / 60).toFixed(1) + ' min' : L.end.toFixed(0) + ' s') + ' of learning', w - 4, h - 3);
  c.textAlign = 'left';
  c.fillStyle = '#9ecae1';
  for (const [t, r] of L.windows) c.fillRect(x(t) - 1.5, y(r) - 1.5, 3, 3);
  c.strokeStyle = '#08519c';
  c.lineWidth = 2;
  c.beginPath();
  let prev = 0;
  c.moveTo(x(0), y(0));
  for (const [t, , b] of L.windows) { c.lineTo(x(t), y(prev)); c.lineTo(x(t), y(b)); prev = b; }
  c.stroke();
  c.lineWidth = 1.5;
  c.strokeStyle = '#d9480f';
  for (const s of segs) {
    if (s.learnWindow < 0) continue;
    const [t, r] = L.windows[s.learnWindow];
    c.beginPath();
    c.arc(x(t), y(r), 4, 0, 2 * Math.PI);
    c.stroke();
  }
  if (current) {
    c.strokeStyle = '#a33b0b';
    c.beginPath();
    c.moveTo(x(current.time), 12);
    c.lineTo(x(current.time), bottom);
    c.stroke();
  }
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
    prepareTrail(s);
  }
  const total = offset;
  document.title = 'modloco replay: ' + segs.map((s) => s.name).join(' + ');
  const learning = prepareLearning(traj.header, segs);
  const learnPlot = $('learnplot');
  if (learning) learnPlot.style.display = 'block';

  // renderer, camera, light
  const canvas = $('scene');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFSoftShadowMap;
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f5);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.005, 100);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = true;
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
  // the sun casts the shadows; it and its shadow box move with the followed group (see aimSun)
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  const SUN_DIR = new THREE.Vector3(0.6, -0.8, 1.5).normalize();
  sun.castShadow = true;
  sun.shadow.mapSize.set(2048, 2048);
  sun.shadow.bias = -0.0005;
  sun.shadow.normalBias = 0.002;
  scene.add(sun, sun.target);
  function aimSun(at, radius) {
    const r = Math.max(radius, 0.05) * 1.5;
    sun.target.position.copy(at);
    sun.position.copy(at).addScaledVector(SUN_DIR, 4 * r);
    const cam = sun.shadow.camera;
    cam.left = -r;
    cam.right = r;
    cam.top = r;
    cam.bottom = -r;
    cam.near = 0.5 * r;
    cam.far = 8 * r;
    cam.updateProjectionMatrix();
  }
  const grid = gridMaterial();

  // ground, arena wall: per segment, shown with it
  const arenaGroups = segs.map((s) => {
    const g = new THREE.Group();
    const r = s.arena_radius;
    const extent = r > 0 ? r : 2;
    const floorGeom = new THREE.CircleGeometry(extent * 1.6, 96);
    const floor = new THREE.Mesh(floorGeom, new THREE.MeshLambertMaterial({ color: 0xe3e7ec }));
    floor.receiveShadow = true;
    g.add(floor, new THREE.Mesh(floorGeom, grid));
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
      longM.castShadow = true;
      shortM.castShadow = true;
      g.add(longM, shortM);
      return [longM, shortM];
    });
    s.modules.forEach((m, i) => {
      if (!m.legs) return;
      for (let w = 0; w < 2; ++w) {
        const wm = new THREE.Mesh(wheelG, wheelMat);
        wm.castShadow = true;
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

  // the followed group's path: a line of fixed width on screen, rebuilt when the followed set changes
  const trailMat = new LineMaterial({ color: TRAIL, linewidth: 3, worldUnits: false, transparent: true, opacity: 0.9 });
  const trailStartMark = new THREE.Mesh(new THREE.CircleGeometry(1, 24), new THREE.MeshBasicMaterial({ color: TRAIL }));
  trailStartMark.visible = false;
  scene.add(trailStartMark);
  let trail = null;
  let trailKey = '';
  function showTrail(si, s, f, radius) {
    const start = s.trailStart[f];
    const key = si + ':' + start;
    if (key !== trailKey) {
      if (trail) { scene.remove(trail); trail.geometry.dispose(); }
      trailKey = key;
      // the followed set holds until the next group change (or the end of the segment)
      let end = start;
      while (end + 1 < s.frames && s.trailStart[end + 1] === start) ++end;
      const pts = [];
      for (let k = start; k <= end; ++k) pts.push(s.centres[3 * k], s.centres[3 * k + 1], TRAIL_LIFT);
      if (pts.length < 6) pts.push(pts[0], pts[1], pts[2]);
      const geom = new LineGeometry();
      geom.setPositions(pts);
      trail = new Line2(geom, trailMat);
      trail.frustumCulled = false;
      scene.add(trail);
    }
    trail.geometry.instanceCount = f - start;
    trail.visible = f > start;
    trailStartMark.position.set(s.centres[3 * start], s.centres[3 * start + 1], TRAIL_LIFT);
    trailStartMark.scale.setScalar(Math.max(0.004, 0.03 * radius));
    trailStartMark.visible = true;
    return f - start;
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
  const capture = params.has('capture');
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
    trailMat.resolution.set(w, h);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', resize);
  resize();

  // how each segment is framed when it comes on: an arena about the size of its group (the assembly) is shown
  // whole, as before; a group in an arena much larger than itself (the learned gait, 20 m of wall) is framed
  // tightly and seen from the side its path crosses, left to right
  for (const s of segs) {
    const c = s.centres;
    const gs = s.groupState[0];
    // the group's reach from its centre over the whole segment (a gait may rear up or stretch out), from about
    // a hundred frames
    let r = 0;
    const every = Math.max(1, Math.floor(s.frames / 100));
    for (let f = 0; f < s.frames; f += every) {
      for (const m of gs.members) {
        for (let b = 0; b < 2; ++b) {
          const o = f * s.valuesPerFrame + s.firstBody[m] * 7 + 7 * b;
          r = Math.max(r, Math.hypot(s.poses[o] - c[3 * f], s.poses[o + 1] - c[3 * f + 1], s.poses[o + 2]));
        }
      }
    }
    r += s.shape.long_length / 2;
    s.tight = !(s.arena_radius > 0) || s.arena_radius > 4 * r;
    s.frameRadius = s.tight ? Math.max(r, 0.05) : s.arena_radius;
    const L = 3 * (s.frames - 1);
    const dx = c[L] - c[0];
    const dy = c[L + 1] - c[1];
    const d = Math.hypot(dx, dy);
    // looking along z × (direction of travel) puts the travel towards the screen's right
    s.look = s.tight && d > 0.01 ? new THREE.Vector3(-dy / d, dx / d, 0) : new THREE.Vector3(0, 1, 0);
  }
  function frameSegment(s, f) {
    const r = s.frameRadius;
    // an arena from the south, 38 degrees up, as before; a group from its side, 35 degrees up, closer
    const [dist, elevation] = s.tight ? [3.0 * r, 0.62] : [2.17 * r, 0.67];
    if (s.tight) controls.target.set(s.centres[3 * f], s.centres[3 * f + 1], 0);
    else controls.target.set(0, 0, 0);
    camera.position.copy(controls.target)
      .addScaledVector(s.look, -dist * Math.cos(elevation))
      .add(new THREE.Vector3(0, 0, dist * Math.sin(elevation)));
    camera.near = Math.max(0.002, dist / 200);
    camera.far = Math.max(100, dist * 50);
    camera.updateProjectionMatrix();
  }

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
  let trailPoints = 0;
  const distanceText = $('distance');
  let busyMs = 0;

  function locate(g) {
    let i = 0;
    while (i < segs.length - 1 && g > segs[i].offset + segs[i].duration) ++i;
    return i;
  }

  function update(wallDt) {
    const si = locate(now);
    const s = segs[si];
    const local = s.t0 + (now - s.offset);
    const f = lastAtOrBefore(s.times, local);
    if (si !== shownSeg) {
      segs.forEach((_, k) => { arenaGroups[k].visible = k === si; bodyMeshes[k].group.visible = k === si; });
      shownSeg = si;
      frameSegment(s, f);
      snap = true;
    }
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
    // follow the largest group: move target and camera together, smoothly. A tightly framed group may move
    // DEAD_ZONE of its radius off the centre first, so that its motion over the grid shows on screen.
    const c = s.centres;
    centre.set(c[3 * f] + a * (c[3 * f2] - c[3 * f]), c[3 * f + 1] + a * (c[3 * f2 + 1] - c[3 * f + 1]), 0);
    if (follow.checked && gs.members.length > 0) {
      const k = snap ? 1 : 1 - Math.exp(-4 * wallDt);
      lastCentre.copy(controls.target);
      if (s.tight && !snap) {
        const off = pa.subVectors(centre, controls.target);
        const dz = DEAD_ZONE * s.frameRadius;
        const len = off.length();
        if (len > dz) controls.target.addScaledVector(off, k * (1 - dz / len));
      } else {
        controls.target.lerp(centre, k);
      }
      snap = false;
      camera.position.add(pb.subVectors(controls.target, lastCentre));
    }
    aimSun(controls.target, s.frameRadius);
    trailPoints = showTrail(si, s, f, s.frameRadius);
    // one time axis for all segments: the clock is the page's timeline, which starts at the first segment's start
    $('clock').textContent = 't = ' + fmtTime(segs[0].t0 + now);
    $('segment').textContent = segs.length > 1
      ? s.name + ' (' + (si + 1) + '/' + segs.length + ', from t = ' + fmtTime(segs[0].t0 + s.offset) + ')' : s.name;
    $('groups').textContent = gs.groups + ' groups, largest ' + gs.largest + ' \u00b7 frame ' + (f + 1) + '/' + s.frames;
    const t0 = s.trailStart[f];
    const moved = Math.hypot(c[3 * f] - c[3 * t0], c[3 * f + 1] - c[3 * t0 + 1]);
    distanceText.textContent = (gs.largest >= 2 ? 'group' : 'swarm') + ' centre: ' + moved.toFixed(3) +
      ' m from where it was at t = ' + fmtTime(segs[0].t0 + s.offset + s.times[t0] - s.t0) + ' (path ' +
      s.path[f].toFixed(3) + ' m)';
    status.dataset.distance = moved.toFixed(4);
    if (learning) {
      // where the shown window lies in the learning: its end is the log's time; it began a segment's length before
      let current = null;
      if (s.learnWindow >= 0) {
        const [end, reward] = learning.windows[s.learnWindow];
        current = { time: Math.max(0, end - s.duration + (local - s.t0)), reward };
        const best = s.learnWindow > 0 ? learning.windows[s.learnWindow - 1][2] : 0;
        const mins = (v) => (v / 60).toFixed(1) + ' min';
        $('learning').textContent = 'learning time ' + mins(current.time) + ' of ' + mins(learning.end) +
          ' \u00b7 window ' + s.learnWindow + ' of ' + learning.windows.length + ': ' + reward.toFixed(3) + ' m / ' +
          learning.rewardTime + ' s \u00b7 best before it ' + best.toFixed(3);
      } else {
        $('learning').textContent = '';
      }
      status.dataset.learningWindow = String(s.learnWindow);
      drawLearning(learnPlot, learning, segs, current);
    }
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
    status.dataset.trail = String(trailPoints);
    status.dataset.clock = $('clock').textContent;
    requestAnimationFrame(tick);
  }

  status.dataset.frames = String(totalFrames);
  status.dataset.modules = String(ids.size);
  status.dataset.segments = String(segs.length);
  status.dataset.docks = String(totalEvents);
  status.dataset.learningWindows = learning ? String(learning.windows.length) : '0';
  status.dataset.learningSegments = String(segs.filter((s) => s.learnWindow >= 0).length);
  status.dataset.duration = total.toFixed(3);
  status.textContent = totalFrames + ' frames \u00b7 ' + ids.size + ' modules \u00b7 ' + totalEvents + ' docks \u00b7 ' +
    fmtTime(total) + ' simulated';
  status.dataset.shadows = renderer.shadowMap.enabled ? 'on' : 'off';
  update(0);
  status.dataset.loadMs = (performance.now() - began).toFixed(0);
  if (capture) {
    // `modloco view --video` (docs/viewer.md) drives the page: one call per video frame, no animation loop.
    // dt is the wall time between two frames of the video, for the camera's smoothing.
    $('bar').style.display = 'none';
    resize();
    window.modlocoCapture = {
      duration: total,
      show(t, dt) {
        now = Math.min(Math.max(t, 0), total);
        update(dt);
        controls.update();
        renderer.render(scene, camera);
        return Number(status.dataset.errors);
      },
    };
  } else {
    requestAnimationFrame(tick);
  }
  status.dataset.state = 'ready';
}

try {
  start();
} catch (e) {
  window.modlocoFail(e);
}
