#!/usr/bin/env node
// SPDX-License-Identifier: MIT
// Renders a stretch of a pose log's replay to MP4, headless: chromium draws
// each frame, ffmpeg (libx264) encodes them. An OUT ending in .png is one
// still at --at S (default: when the right fore paw passes over the obstacle in trial N).
//   node export_mp4.mjs RUN.poses.gz OUT.mp4 [--trial N | --from S --to S] [--seconds S]
//        [--fps 30] [--speed 1] [--size 1280x720] [--chromium PATH] [--check]
//   node export_mp4.mjs RUN.poses.gz OUT.png [--trial N | --at S] [--size 1280x720]
// --trial N (default 1) spans trial N from 1 s before its start to 1 s after
// its end (a run without trials: its last 10 s); --speed 0.5 is slow motion; --check verifies the frame count with ffprobe.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { basename, resolve } from 'node:path';
import { launch, loaded } from './browser.mjs';
import { startServer } from './serve.mjs';

const argv = process.argv.slice(2);
const positional = [];
const opt = { trial: '1', fps: '30', speed: '1', size: '1280x720', chromium: undefined, check: false };
for (let k = 0; k < argv.length; ++k) {
  const a = argv[k];
  if (a === '--check') opt.check = true;
  else if (a.startsWith('--')) opt[a.slice(2)] = argv[++k];
  else positional.push(a);
}
function fail(msg) {
  console.error(`export_mp4: ${msg}`);
  process.exit(2);
}
if (positional.length !== 2) fail('usage: node export_mp4.mjs RUN.poses.gz OUT.mp4 [--trial N | --from S --to S] [--seconds S] [--fps 30] [--speed 1] [--size 1280x720]');
const [log, out] = positional.map((p) => resolve(p));
if (!existsSync(log)) fail(`${positional[0]}: no such file`);
const m = /^(\d+)x(\d+)$/.exec(opt.size);
if (!m || Number(m[1]) % 2 || Number(m[2]) % 2) fail(`--size ${opt.size}: want WIDTHxHEIGHT, both even (H.264 4:2:0)`);
const [width, height] = [Number(m[1]), Number(m[2])];
const fps = Number(opt.fps);
const speed = Number(opt.speed);
if (!(fps > 0) || !(speed > 0)) fail('--fps and --speed must be > 0');
const still = out.endsWith('.png');
if (!still && spawnSync('ffmpeg', ['-version']).status !== 0) fail('ffmpeg not found (apt-get install ffmpeg)');

const { server, url } = await startServer({ [basename(log)]: log });
const browser = await launch(opt.chromium, width, height);
let code = 0;
try {
  const page = await browser.newPage();
  page.on('pageerror', (e) => console.error(`page: ${e}`));
  await page.goto(url(basename(log), '&view=video&timeline=trial'));
  const st = await loaded(page);
  if (st.state !== 'ready') fail(st.text);
  const info = await page.evaluate(() => window.hurdleReplay.info());
  let from = Number(opt.from);
  let to = Number(opt.to);
  if (opt.from === undefined || opt.to === undefined) {
    const tr = info.trials.find((t) => t.index === Number(opt.trial) - 1);
    if (tr) {
      from = tr.start - 1;
      to = (tr.end ? tr.end.t : info.duration) + 1;
    } else if (info.trials.length === 0) {
      from = info.duration - 10;  // a run without trials (walk, detect): its last 10 s
      to = info.duration;
    } else {
      fail(`--trial ${opt.trial}: the log has trials 1-${info.trials.length}`);
    }
  }
  if (still) {
    const over = await page.evaluate((n) => window.hurdleReplay.stepOverTime(n), Number(opt.trial));
    const at = opt.at !== undefined ? Number(opt.at) : over !== null ? over : from;
    await page.evaluate((t) => window.hurdleReplay.seek(t), at);
    await page.screenshot({ path: out, type: 'png' });
    console.log(`${out}: t = ${at.toFixed(2)} s, ${width}x${height}`);
    await browser.close();
    server.close();
    process.exit(0);
  }
  from = Math.max(0, from);
  to = Math.min(info.duration, to);
  if (opt.seconds !== undefined) to = Math.min(to, from + Number(opt.seconds) * speed);
  const frames = Math.max(1, Math.round(((to - from) / speed) * fps));
  const ffmpeg = spawn('ffmpeg', ['-y', '-loglevel', 'error', '-f', 'image2pipe', '-framerate', String(fps), '-i', '-',
    '-c:v', 'libx264', '-pix_fmt', 'yuv420p', '-crf', '20', '-movflags', '+faststart', out], { stdio: ['pipe', 'inherit', 'inherit'] });
  const done = new Promise((ok) => ffmpeg.on('close', ok));
  const started = Date.now();
  for (let k = 0; k < frames; ++k) {
    await page.evaluate((t) => window.hurdleReplay.seek(t), from + (k * speed) / fps);
    const jpeg = await page.screenshot({ type: 'jpeg', quality: 92 });
    if (!ffmpeg.stdin.write(jpeg)) await new Promise((ok) => ffmpeg.stdin.once('drain', ok));
  }
  ffmpeg.stdin.end();
  const rc = await done;
  if (rc !== 0) fail(`ffmpeg exited ${rc}`);
  const secs = (Date.now() - started) / 1000;
  console.log(`${out}: ${frames} frames, ${(frames / fps).toFixed(1)} s of video for t = ${from.toFixed(2)}-${to.toFixed(2)} s ` +
              `at ${speed}x, ${width}x${height}; rendered in ${secs.toFixed(1)} s (${(frames / secs).toFixed(1)} frames/s)`);
  if (opt.check) {
    const probe = spawnSync('ffprobe', ['-v', 'error', '-count_frames', '-select_streams', 'v:0', '-show_entries',
      'stream=nb_read_frames,width,height,codec_name', '-of', 'csv=p=0', out], { encoding: 'utf8' });
    const [codec, w, h, n] = probe.stdout.trim().split(',');
    const ok = codec === 'h264' && Number(w) === width && Number(h) === height && Number(n) === frames;
    console.log(`${ok ? 'ok' : 'FAIL'}: ffprobe reads ${codec} ${w}x${h}, ${n} frames (want h264 ${width}x${height}, ${frames})`);
    console.log(`${ok ? 1 : 0} passed, ${ok ? 0 : 1} failed`);
    if (!ok) code = 1;
  }
} finally {
  await browser.close();
  server.close();
}
process.exit(code);
