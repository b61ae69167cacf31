// Reads a modloco trajectory file (docs/viewer.md): magic, a JSON header, zlib blocks of frame times and of
// poses coded as zigzag residuals of the prediction 2 q[f-1] - q[f-2], stored as four byte planes.
import { unzlibSync } from 'fflate';

const MAGIC = 'MLTRAJ\r\n';
const VALUES_PER_BODY = 7;

function fail(what) {
  throw new Error('trajectory: ' + what);
}

function block(data, where, name, expected) {
  if (!where || !Number.isInteger(where.offset) || !Number.isInteger(where.bytes)) fail(name + ': missing block');
  if (where.offset < 0 || where.bytes <= 0 || where.offset + where.bytes > data.length) fail(name + ': block runs past the end');
  const raw = unzlibSync(data.subarray(where.offset, where.offset + where.bytes), { out: new Uint8Array(expected) });
  if (raw.length !== expected) fail(name + ': inflates to ' + raw.length + ' bytes, expected ' + expected);
  return raw;
}

/** bytes: Uint8Array of a whole file; returns { header, segments: [{ ...header segment, times, poses, bodies }] } */
export function decodeTrajectory(bytes) {
  if (bytes.length < 12) fail('file too short');
  for (let i = 0; i < 8; ++i) if (bytes[i] !== MAGIC.charCodeAt(i)) fail('not a modloco trajectory (bad magic)');
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const hlen = dv.getUint32(8, true);
  if (12 + hlen > bytes.length) fail('header runs past the end');
  const header = JSON.parse(new TextDecoder().decode(bytes.subarray(12, 12 + hlen)));
  if (header.format !== 'modloco-trajectory' || header.version !== 1) fail('unsupported format or version');
  const data = bytes.subarray(12 + hlen);
  const segments = header.segments.map((s, si) => {
    const name = 'segment ' + si;
    const frames = s.frames;
    let bodies = 0;
    const firstBody = [];
    for (const m of s.modules) {
      firstBody.push(bodies);
      bodies += m.legs ? 4 : 2;
    }
    const V = bodies * VALUES_PER_BODY;
    const times = new Float64Array(frames);
    const poses = new Float32Array(frames * V);
    if (frames > 0) {
      const t = block(data, s.times, name + '.times', frames * 8);
      const tv = new DataView(t.buffer, t.byteOffset, t.byteLength);
      for (let f = 0; f < frames; ++f) times[f] = tv.getFloat64(8 * f, true);
    }
    if (frames > 0 && V > 0) {
      const n = frames * V;
      const p = block(data, s.poses, name + '.poses', n * 4);
      for (let v = 0; v < V; ++v) {
        const unit = v % VALUES_PER_BODY < 3 ? header.pos_unit : header.quat_unit;
        let q1 = 0;
        let q2 = 0;
        for (let f = 0; f < frames; ++f) {
          const i = v * frames + f;
          const z = (p[i] | (p[n + i] << 8) | (p[2 * n + i] << 16) | (p[3 * n + i] << 24)) >>> 0;
          const r = (z >>> 1) ^ -(z & 1);
          const q = (2 * q1 - q2 + r) | 0;
          q2 = q1;
          q1 = q;
          poses[f * V + v] = q * unit;
        }
      }
    }
    return { ...s, times, poses, bodies, firstBody, valuesPerFrame: V };
  });
  return { header, segments };
}
