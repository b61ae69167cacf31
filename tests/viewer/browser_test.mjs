// The replay page in a real browser: a small recorded run, `modloco view`, then headless Chromium plays the page.
// Checks that the page raised no JavaScript error, that it reports the frame, module and docking counts of the
// trajectory file, that it played, and that its screenshot shows a rendered scene (many colours in the middle).
// A second page holds two segments (the run, then a wheel-less one) and must play from the first into the second.
// A third is the replay a tiny `modloco demo` writes: the assembly, then the learned gait. A fourth, the replay of
// a short on-line learning run with its plot of speed against learning time.
// Usage: node browser_test.mjs --cli MODLOCO --chromium CHROMIUM --work DIR   (exit 77: skipped, no Chromium)
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { inflateSync } from 'node:zlib';

const args = process.argv.slice(2);
const opt = (name) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : '';
};
const cli = opt('--cli');
const chromium = opt('--chromium');
const work = opt('--work');
if (!chromium || !existsSync(chromium)) {
  console.log('viewer browser test: skipped, no Chromium (./setup installs it)');
  process.exit(77);
}

let passed = 0;
let failed = 0;
function check(ok, what) {
  if (ok) ++passed;
  else ++failed;
  console.log((ok ? 'ok      ' : 'FAILED  ') + what);
}
function run(cmd, argv, timeoutMs) {
  const r = spawnSync(cmd, argv, { encoding: 'latin1', timeout: timeoutMs, maxBuffer: 256 << 20 });
  if (r.error) throw new Error(cmd + ': ' + r.error.message);
  return r;
}

// the counts a page should report, read straight from the file's header
function headerCounts(file) {
  const b = readFileSync(file);
  if (b.subarray(0, 8).toString('latin1') !== 'MLTRAJ\r\n') throw new Error(file + ': bad magic');
  const h = JSON.parse(b.subarray(12, 12 + b.readUInt32LE(8)).toString('utf8'));
  const ids = new Set();
  let frames = 0;
  let docks = 0;
  for (const s of h.segments) {
    frames += s.frames;
    docks += s.events.filter((e) => e.type === 'dock').length;
    for (const m of s.modules) ids.add(m.id);
  }
  return { frames, modules: ids.size, docks };
}

// one file holding the segments of both: b's blocks move behind a's data
function mergeTrajectories(fileA, fileB, out) {
  const parts = [fileA, fileB].map((f) => {
    const b = readFileSync(f);
    const n = b.readUInt32LE(8);
    return { header: JSON.parse(b.subarray(12, 12 + n).toString('utf8')), data: b.subarray(12 + n) };
  });
  const [a, b] = parts;
  for (const s of b.header.segments) {
    for (const key of ['times', 'poses']) if (s[key]) s[key].offset += a.data.length;
    a.header.segments.push(s);
  }
  const text = Buffer.from(JSON.stringify(a.header), 'utf8');
  const len = Buffer.alloc(4);
  len.writeUInt32LE(text.length);
  writeFileSync(out, Buffer.concat([Buffer.from('MLTRAJ\r\n', 'latin1'), len, text, a.data, b.data]));
}

// a minimal PNG reader (8-bit RGB or RGBA, not interlaced): enough for Chromium's screenshots
function readPng(file) {
  const b = readFileSync(file);
  let at = 8;
  let width = 0;
  let height = 0;
  let channels = 0;
  const idat = [];
  while (at < b.length) {
    const len = b.readUInt32BE(at);
    const type = b.subarray(at + 4, at + 8).toString('latin1');
    const data = b.subarray(at + 8, at + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0 || (data[9] !== 2 && data[9] !== 6)) throw new Error('unsupported PNG');
      channels = data[9] === 6 ? 4 : 3;
    } else if (type === 'IDAT') {
      idat.push(data);
    }
    at += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    for (let x = 0; x < stride; ++x) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= channels ? px[y * stride + x - channels] : 0;
      const up = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? px[(y - 1) * stride + x - channels] : 0;
      let p = 0;
      if (filter === 1) p = a;
      else if (filter === 2) p = up;
      else if (filter === 3) p = (a + up) >> 1;
      else if (filter === 4) {
        const q = a + up - c;
        const pa = Math.abs(q - a);
        const pb = Math.abs(q - up);
        const pc = Math.abs(q - c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? up : c;
      }
      px[y * stride + x] = (v + p) & 255;
    }
  }
  return { width, height, channels, px };
}

rmSync(work, { recursive: true, force: true });
mkdirSync(work, { recursive: true });
const runDir = join(work, 'run');

// a small arena and lenient docking, so that the six modules meet and dock within seconds
const rec = run(cli, ['assemble', '--modules', '6', '--time', '4', '--seed', '2', '--no-plot', '--record',
  '--set', 'world.arena_radius=0.15', '--set', 'assembly.min_spacing=0.07', '--dmax', '0.5', '--lmax', '0.8',
  '--delta-max', '15', '--out', runDir], 120000);
check(rec.status === 0, 'assemble --record exits 0' + (rec.status ? ': ' + rec.stderr : ''));
const view = run(cli, ['view', runDir], 60000);
check(view.status === 0, 'view exits 0' + (view.status ? ': ' + view.stderr : ''));
const page = join(runDir, 'replay.html');
const expected = headerCounts(join(runDir, 'trajectory.mlt'));
check(expected.frames === 123 && expected.modules === 6, 'the file has 123 frames of 6 modules (found ' +
  expected.frames + ' of ' + expected.modules + ')');
check(expected.docks >= 1, 'the run docked at least once (' + expected.docks + '; if the physics changed, pick a seed that docks)');

// a second segment, as a demo would append one: three modules without wheels, shown as ids 0..2 again
const runDir2 = join(work, 'run2');
const rec2 = run(cli, ['assemble', '--modules', '3', '--time', '1', '--seed', '5', '--no-plot', '--record',
  '--set', 'world.arena_radius=0.15', '--set', 'assembly.legs=false', '--out', runDir2], 120000);
check(rec2.status === 0, 'a second assemble --record exits 0' + (rec2.status ? ': ' + rec2.stderr : ''));
const merged = join(work, 'two.mlt');
mergeTrajectories(join(runDir, 'trajectory.mlt'), join(runDir2, 'trajectory.mlt'), merged);
const page2 = join(work, 'two.html');
const view2 = run(cli, ['view', runDir, '--trajectory', merged, '--out', page2], 60000);
check(view2.status === 0, 'view accepts the two-segment file' + (view2.status ? ': ' + view2.stderr : ''));
const expected2 = headerCounts(merged);

const html = readFileSync(page, 'latin1');
check(!/src=["']https?:|href=["']https?:|import\(["']https?:/.test(html), 'the page loads nothing from the network');

// open a page in headless Chromium; its DOM once the virtual time budget is spent, and a screenshot
function openPage(file, hash, shot) {
  const browser = run(chromium, ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run',
    '--disable-background-networking', '--enable-unsafe-swiftshader', '--use-angle=swiftshader',
    '--user-data-dir=' + join(work, 'profile'), '--window-size=800,600', '--virtual-time-budget=6000',
    '--screenshot=' + shot, '--dump-dom', 'file://' + file + hash], 120000);
  const dom = browser.stdout || '';
  const tag = (dom.match(/<output id="status"[^>]*>/) || [''])[0];
  const attr = (name) => {
    const m = tag.match(new RegExp('data-' + name + '="([^"]*)"'));
    return m ? m[1] : undefined;
  };
  const errorText = (dom.match(/<div id="error"[^>]*>([^<]*)</) || ['', ''])[1];
  const text = (id) => (dom.match(new RegExp('<div id="' + id + '"[^>]*>([^<]*)<')) || ['', ''])[1];
  return { tag, attr, errorText, text, stderr: browser.stderr || '' };
}

function checkPage(name, p, want) {
  check(p.tag !== '', name + ': the page has its status element');
  check(p.attr('state') === 'ready', name + ': ready (state ' + p.attr('state') + ')');
  check(p.attr('errors') === '0', name + ': no JavaScript error (' + p.attr('errors') + ')');
  check(p.errorText === '', name + ': no error shown' + (p.errorText ? ': ' + p.errorText.slice(0, 300) : ''));
  check(p.attr('frames') === String(want.frames), name + ': frames ' + p.attr('frames') + ' = ' + want.frames);
  check(p.attr('modules') === String(want.modules), name + ': modules ' + p.attr('modules') + ' = ' + want.modules);
  check(p.attr('docks') === String(want.docks), name + ': docking events ' + p.attr('docks') + ' = ' + want.docks);
  check(Number(p.attr('rendered')) >= 2 && Number(p.attr('time')) > Number(want.from || 0),
    name + ': it played (' + p.attr('rendered') + ' renders, t = ' + p.attr('time') + ' s)');
  // the clock (data-clock: its text at the last render) in plain seconds, on the page's one timeline, not the
  // segment's own clock
  const clock = p.attr('clock') || '';
  const m = clock.match(/^t = (\d+\.\d\d) s$/);
  check(m !== null && Math.abs(Number(m[1]) - Number(p.attr('time')) - (want.clockStart || 0)) < 0.006,
    name + ': the clock reads the timeline in seconds ("' + clock + '", timeline at ' + p.attr('time') + ' s)');
  check(p.attr('shadows') === 'on', name + ': shadows on');
  const readout = /centre: \d+\.\d{3} m from where it was at t = \d+\.\d\d s \(path \d+\.\d{3} m\)/;
  if (want.trail) {
    check(Number(p.attr('trail')) >= 1 && readout.test(p.text('distance')),
      name + ': a trail of ' + p.attr('trail') + ' points and the distance "' + p.text('distance') + '"');
  }
}

const shot = join(work, 'shot.png');
const one = openPage(page, '', shot);
checkPage('one segment', one, expected);

// the two-segment page, started just before the second segment: it must play into it
const two = openPage(page2, '#t=3.9', join(work, 'shot2.png'));
checkPage('two segments', two, { ...expected2, from: 3.9 });
check(two.attr('segments') === '2' && two.attr('segment') === '1',
  'two segments: it went on into the second (' + two.attr('segment') + ' of ' + two.attr('segments') + ')');
check(expected2.frames === expected.frames + 32 && expected2.modules === 6, 'the merged file has both segments');

if (existsSync(shot)) {
  const c = sceneColours(shot);
  check(c.width === 800 && c.colours >= 12, 'the screenshot shows a scene (' + c.colours + ' colours in its middle)');
} else {
  check(false, 'Chromium wrote a screenshot' + (one.stderr ? ': ' + one.stderr.slice(-400) : ''));
}

// the demo's own page: a tiny `modloco demo` (the scene above, short gait evaluations, a small budget) writes
// replay.html with the assembly and the learned gait; started near the end of the assembly, it must play into
// the gait and show it
const demoDir = join(work, 'demo');
const demo = run(cli, ['demo', '--modules', '6', '--time', '4', '--seed', '2', '--budget', '40s', '--jobs', '2',
  '--set', 'world.arena_radius=0.15', '--set', 'assembly.min_spacing=0.07', '--set', 'dock.d_max_cm=0.5',
  '--set', 'dock.l_max_cm=0.8', '--set', 'dock.delta_max_deg=15', '--set', 'locomotion.settle=0.2',
  '--set', 'locomotion.transition=0.3', '--set', 'locomotion.eval_time=1', '--out', demoDir], 240000);
check(demo.status === 0, 'demo exits 0' + (demo.status ? ': ' + demo.stderr.slice(-600) : ''));
const expected3 = headerCounts(join(demoDir, 'trajectory.mlt'));
const summary = JSON.parse(readFileSync(join(demoDir, 'summary.json'), 'utf8'));
check(summary.trajectory.segments.length === 2 && summary.trajectory.segments[1].name === 'learned gait',
  'the demo recorded the assembly and the learned gait');
check(expected3.modules === 6 && expected3.frames === summary.trajectory.segments[0].frames +
  summary.trajectory.segments[1].frames, 'the demo file holds both segments (' + expected3.frames + ' frames)');
const demoShot = join(work, 'demo.png');
const three = openPage(join(demoDir, 'replay.html'), '#t=3.5', demoShot);
checkPage('demo', three, { ...expected3, from: 3.5, trail: true });
check(three.attr('segments') === '2' && three.attr('segment') === '1',
  'demo: it played on into the learned gait (' + three.attr('segment') + ' of ' + three.attr('segments') + ')');

// the replay of a learning run (`modloco learn --record`, docs/learning.md "Replay"): its sampled windows play one
// after the other, and the plot of every window's speed over learning time is drawn with the window shown
const learnDir = join(work, 'learn');
const chain4 = new URL('../../data/groups/chain4.json', import.meta.url).pathname;
const learn = run(cli, ['learn', '--group', chain4, '--method', 'random', '--seed', '1', '--time', '5s',
  '--window', '1', '--set', 'locomotion.settle=0.2', '--set', 'locomotion.transition=0.3', '--record',
  '--out', learnDir], 240000);
check(learn.status === 0, 'learn --record exits 0' + (learn.status ? ': ' + learn.stderr.slice(-600) : ''));
const viewLearn = run(cli, ['view', learnDir], 60000);
check(viewLearn.status === 0, 'view of a learning run exits 0' + (viewLearn.status ? ': ' + viewLearn.stderr : ''));
const logRows = readFileSync(join(learnDir, 'log.csv'), 'utf8').trim().split('\n').length - 1;
const four = openPage(join(learnDir, 'replay.html'), '#t=0.5', join(work, 'learn.png'));
// the clock starts where the first window did: after the 0.2 s settle
checkPage('learning', four, { ...headerCounts(join(learnDir, 'trajectory.mlt')), from: 0.5, clockStart: 0.2 });
check(four.attr('learning-windows') === String(logRows) && Number(four.attr('learning-segments')) >= 2,
  'learning: the page knows every window (' + four.attr('learning-windows') + ' of ' + logRows + ') and shows ' +
  four.attr('learning-segments') + ' of them');
check(Number(four.attr('learning-window')) >= 0 && /^learning time \d+\.\d min of /.test(four.text('learning')),
  'learning: a window is shown with its place in the learning ("' + four.text('learning') + '")');

// the video export, when ffmpeg is there: 2 s of the first run at 2x, 10 frames a second, small frames (21
// frames: one every 0.2 s of the timeline, both ends included), then a GIF of its first second (6 frames)
const haveFfmpeg = spawnSync('ffmpeg', ['-version']).status === 0 && spawnSync('ffprobe', ['-version']).status === 0;
if (haveFfmpeg) {
  const mp4 = join(work, 'replay.mp4');
  const v = run(cli, ['view', runDir, '--out', join(work, 'for-video.html'), '--video', mp4, '--video-fps', '10',
    '--video-speed', '2', '--video-size', '320x240'], 120000);
  check(v.status === 0, 'view --video exits 0' + (v.status ? ': ' + v.stderr.slice(-600) : ''));
  const probe = run('ffprobe', ['-v', 'error', '-count_frames', '-select_streams', 'v:0', '-show_entries',
    'stream=codec_name,width,height,nb_read_frames', '-of', 'csv=p=0', mp4], 60000);
  check(probe.stdout.trim() === 'h264,320,240,21',
    'the video is H.264, 320x240, 21 frames (' + probe.stdout.trim() + ')');
  const gif = join(work, 'replay.gif');
  const g = run(cli, ['view', runDir, '--out', join(work, 'for-video.html'), '--video', gif, '--video-fps', '5',
    '--video-speed', '1', '--video-size', '160x120', '--video-to', '1'], 120000);
  check(g.status === 0 && readFileSync(gif).subarray(0, 6).toString('latin1') === 'GIF89a',
    'view --video writes a GIF' + (g.status ? ': ' + g.stderr.slice(-600) : ''));
  const gprobe = run('ffprobe', ['-v', 'error', '-count_frames', '-show_entries', 'stream=nb_read_frames', '-of',
    'csv=p=0', gif], 60000);
  check(gprobe.stdout.trim() === '6', 'the GIF has 6 frames (' + gprobe.stdout.trim() + ')');
} else {
  console.log('skipped: the video export (no ffmpeg; ./setup installs it)');
}

function sceneColours(file) {
  const img = readPng(file);
  // the middle of the 3-D view, clear of the text overlays and of the control bar
  const colours = new Set();
  const x0 = Math.floor(img.width * 0.25);
  const x1 = Math.floor(img.width * 0.75);
  const y0 = Math.floor(img.height * 0.2);
  const y1 = Math.floor(img.height * 0.7);
  for (let y = y0; y < y1; ++y)
    for (let x = x0; x < x1; ++x) {
      const i = (y * img.width + x) * img.channels;
      colours.add((img.px[i] << 16) | (img.px[i + 1] << 8) | img.px[i + 2]);
    }
  return { width: img.width, colours: colours.size };
}
if (existsSync(demoShot)) {
  const c = sceneColours(demoShot);
  check(c.width === 800 && c.colours >= 12, 'the demo screenshot shows a scene (' + c.colours + ' colours in its middle)');
} else {
  check(false, 'Chromium wrote the demo screenshot' + (three.stderr ? ': ' + three.stderr.slice(-400) : ''));
}

console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
