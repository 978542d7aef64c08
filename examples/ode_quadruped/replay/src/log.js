// SPDX-License-Identifier: MIT
// Reads a pose log (docs/pose-log.md) into typed arrays; every problem is a
// LogError whose message says what is wrong with the file.

export class LogError extends Error {}

const MAGIC = 'HRDLPOSE';
const VERSION = 1;
export const Rec = {
  header: 1, frame: 2, touch: 3, reflex: 4, detection: 5,
  trialStart: 6, signal: 7, trialEnd: 8, stride: 9, end: 10,
};
const SENSORS = ['', 'fore', 'base', 'back'];

function startsWith(bytes, text) {
  if (bytes.length < text.length) return false;
  for (let i = 0; i < text.length; ++i) if (bytes[i] !== text.charCodeAt(i)) return false;
  return true;
}

/// Gunzips what it can: a cut gzip stream yields the bytes before the cut
/// and the error, so a run that was killed still shows its first part.
async function gunzip(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  const reader = stream.getReader();
  const chunks = [];
  let total = 0;
  let error = null;
  for (;;) {
    let step;
    try {
      step = await reader.read();
    } catch (e) {
      error = e;
      break;
    }
    if (step.done) break;
    chunks.push(step.value);
    total += step.value.length;
  }
  const out = new Uint8Array(total);
  let at = 0;
  for (const c of chunks) {
    out.set(c, at);
    at += c.length;
  }
  return { bytes: out, error };
}

function describeStart(bytes) {
  const head = Array.from(bytes.slice(0, 8));
  const text = head.every((b) => (b >= 32 && b < 127) || b === 9 || b === 10 || b === 13);
  return text ? JSON.stringify(String.fromCharCode(...head)) : `bytes ${head.map((b) => b.toString(16).padStart(2, '0')).join(' ')}`;
}

/// Parses a whole file (gzip'd or not). Returns the log; throws LogError.
/// log.problem is set when the file was cut short but had frames to show.
export async function readLog(buffer, name = 'the file') {
  let bytes = new Uint8Array(buffer);
  if (bytes.length === 0) throw new LogError(`${name} is empty: not a pose log`);
  let problem = null;
  if (bytes[0] === 0x1f && bytes[1] === 0x8b) {
    const g = await gunzip(bytes);
    if (g.error) problem = `the gzip stream ends early (${g.error.message || g.error})`;
    bytes = g.bytes;
  }
  if (!startsWith(bytes, MAGIC)) {
    if (problem && bytes.length < MAGIC.length) throw new LogError(`${name} is truncated or corrupt: ${problem}`);
    throw new LogError(
      `${name} is not a hurdle pose log (it starts with ${describeStart(bytes)}; ` +
      'a pose log is the .poses.gz that hurdle_quadruped --poses FILE writes)');
  }
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  let at = MAGIC.length;
  const records = [];  // [type, offset, length]
  while (at < bytes.length) {
    if (at + 5 > bytes.length) {
      problem = problem || 'the last record is cut short';
      break;
    }
    const type = view.getUint8(at);
    const n = view.getUint32(at + 1, true);
    if (at + 5 + n > bytes.length) {
      problem = problem || 'the last record is cut short';
      break;
    }
    records.push([type, at + 5, n]);
    at += 5 + n;
  }
  if (records.length === 0 || records[0][0] !== Rec.header) {
    throw new LogError(`${name} is truncated or corrupt: no header record${problem ? ` (${problem})` : ''}`);
  }
  let header;
  try {
    header = JSON.parse(new TextDecoder().decode(bytes.subarray(records[0][1], records[0][1] + records[0][2])));
  } catch (e) {
    throw new LogError(`${name}: its header is not valid JSON (${e.message})`);
  }
  if (header.format !== 'hurdle-pose-log') throw new LogError(`${name}: header format '${header.format}' is not hurdle-pose-log`);
  if (header.version > VERSION) {
    throw new LogError(`${name} is version ${header.version} of the pose log; this page reads version ${VERSION} (rebuild the page)`);
  }
  const nb = header.bodies.length;
  const ns = header.rays.count;
  const frameSize = 49 + 28 * nb + 13 * ns;
  const log = {
    name, header, problem, complete: false, nb, ns,
    touches: [], reflexes: [], detections: [], trials: [], signals: [], strides: [], end: null,
  };
  const frameAt = [];
  for (const [type, off, n] of records) {
    const t = n >= 8 ? view.getFloat64(off, true) : NaN;
    switch (type) {
      case Rec.frame:
        if (n !== frameSize) throw new LogError(`${name}: a frame has ${n} bytes, the header's robot needs ${frameSize}`);
        frameAt.push(off);
        break;
      case Rec.touch:
        log.touches.push({ t, leg: view.getUint8(off + 8), code: view.getUint8(off + 9) });
        break;
      case Rec.reflex:
        log.reflexes.push({ t, on: view.getUint8(off + 8) === 1 });
        break;
      case Rec.detection: {
        const m = view.getUint16(off + 14, true);
        const o = new Float32Array(m);
        for (let i = 0; i < m; ++i) o[i] = view.getFloat32(off + 16 + 4 * i, true);
        let peak = 0;
        for (const x of o) peak = Math.max(peak, Math.abs(x));
        log.detections.push({ t, trial: view.getInt32(off + 8, true), phase: view.getUint16(off + 12, true), o, peak });
        break;
      }
      case Rec.trialStart:
        log.trials.push({
          index: view.getInt32(off + 8, true), start: t, distance: view.getFloat32(off + 12, true),
          obstacle: [0, 1, 2].map((k) => view.getFloat32(off + 16 + 4 * k, true)), end: null,
        });
        break;
      case Rec.signal:
        log.signals.push({
          t, trial: view.getInt32(off + 8, true), delta: view.getInt8(off + 12),
          applied: view.getUint8(off + 13) === 1, sensor: SENSORS[view.getUint8(off + 14)] || '',
        });
        break;
      case Rec.trialEnd: {
        const index = view.getInt32(off + 8, true);
        const flags = view.getUint8(off + 13);
        const tr = log.trials.find((x) => x.index === index);
        const result = {
          t, signal: view.getInt8(off + 12), cleared: (flags & 1) !== 0, fallen: (flags & 2) !== 0,
          sensor: SENSORS[view.getUint8(off + 14)] || '', collisions: view.getUint16(off + 15, true),
          reflexes: view.getUint16(off + 17, true), duration: view.getFloat32(off + 23, true),
        };
        if (tr) tr.end = result;
        break;
      }
      case Rec.stride:
        log.strides.push({ t, trial: view.getInt32(off + 8, true), length: view.getFloat32(off + 12, true) });
        break;
      case Rec.end:
        log.end = {
          t, frames: view.getUint32(off + 8, true), trials: view.getUint32(off + 12, true),
          signals: view.getUint32(off + 16, true),
        };
        break;
      default:
        break;  // a later version's record: skipped
    }
  }
  const nf = frameAt.length;
  if (nf === 0) {
    throw new LogError(`${name} has no frames${problem ? `: it is truncated (${problem})` : ' (was the run cut short?)'}`);
  }
  const f = {
    count: nf,
    time: new Float64Array(nf), trial: new Int32Array(nf), flags: new Uint8Array(nf), touch: new Uint8Array(nf * 4),
    bl: new Float32Array(nf), phase: new Float32Array(nf), obstacle: new Float32Array(nf * 3),
    bodies: new Float32Array(nf * nb * 7), rayOrigin: new Float32Array(nf * 3), rayHit: new Float32Array(nf * ns * 3),
    rayWhat: new Uint8Array(nf * ns),
  };
  for (let k = 0; k < nf; ++k) {
    let p = frameAt[k];
    f.time[k] = view.getFloat64(p, true);
    f.trial[k] = view.getInt32(p + 8, true);
    f.flags[k] = view.getUint8(p + 12);
    for (let l = 0; l < 4; ++l) f.touch[4 * k + l] = view.getUint8(p + 13 + l);
    f.bl[k] = view.getFloat32(p + 17, true);
    f.phase[k] = view.getFloat32(p + 21, true);
    p += 25;
    for (let c = 0; c < 3; ++c, p += 4) f.obstacle[3 * k + c] = view.getFloat32(p, true);
    for (let c = 0; c < nb * 7; ++c, p += 4) f.bodies[nb * 7 * k + c] = view.getFloat32(p, true);
    for (let c = 0; c < 3; ++c, p += 4) f.rayOrigin[3 * k + c] = view.getFloat32(p, true);
    for (let i = 0; i < ns; ++i) {
      for (let c = 0; c < 3; ++c, p += 4) f.rayHit[3 * (ns * k + i) + c] = view.getFloat32(p, true);
      f.rayWhat[ns * k + i] = view.getUint8(p);
      p += 1;
    }
  }
  log.frames = f;
  log.duration = f.time[nf - 1];
  log.complete = log.end !== null && !problem;
  if (!log.complete && !problem) problem = 'it has no end record (the run was stopped before it finished)';
  log.problem = problem;
  if (log.complete && (log.end.frames !== nf || log.end.trials !== log.trials.filter((x) => x.end).length ||
                       log.end.signals !== log.signals.length)) {
    throw new LogError(`${name} is corrupt: its end record counts ${log.end.frames} frames, ${log.end.trials} trials and ` +
                       `${log.end.signals} signals, the file holds ${nf}, ${log.trials.length} and ${log.signals.length}`);
  }
  return log;
}

/// Index of the last frame at or before time t (binary search).
export function frameIndex(log, t) {
  const time = log.frames.time;
  let lo = 0;
  let hi = time.length - 1;
  if (t <= time[0]) return 0;
  if (t >= time[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (time[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}
