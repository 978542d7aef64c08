#!/usr/bin/env node
// SPDX-License-Identifier: MIT
// The replay page in headless chromium, on a recorded pose log:
//   node replay_test.mjs --log RUN.poses.gz --summary RUN.json [--screenshot OUT.png] [--chromium PATH]
// Checks the trials and signals the page reports against the run's JSON
// summary, that no console error occurs, that the robot shows on a
// screenshot, and that a cut and a foreign file get a clear message.
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { PNG } from 'pngjs';
import { launch, loaded } from './browser.mjs';
import { startServer } from './serve.mjs';

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, k, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[k + 1]]);
  return acc;
}, []));
if (!args.log || !args.summary) {
  console.error('usage: node replay_test.mjs --log RUN.poses.gz --summary RUN.json [--screenshot OUT.png]');
  process.exit(2);
}

let passed = 0;
let failed = 0;
function check(ok, what, detail = '') {
  if (ok) ++passed; else ++failed;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? `: ${detail}` : ''}`);
}

const summary = JSON.parse(readFileSync(args.summary, 'utf8'));
const wantTrials = summary.trials.length;
const wantSignals = summary.trials.reduce((n, t) => n + t.learning_signals, 0);
if (wantSignals === 0) console.log('note: the run has no learning signal, so the signal count checks little');

// A cut log (the first 60 % of the file) and a foreign one (the summary itself).
const scratch = mkdtempSync(join(tmpdir(), 'hurdle-replay-'));
const whole = readFileSync(args.log);
const cut = join(scratch, 'cut.poses.gz');
writeFileSync(cut, whole.subarray(0, Math.floor(whole.length * 0.6)));
const { server, url } = await startServer({ 'run.poses.gz': args.log, 'cut.poses.gz': cut });
const browser = await launch(args.chromium);
try {
  const page = await browser.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  const t0 = Date.now();
  await page.goto(url('run.poses.gz'));
  const st = await loaded(page);
  const loadS = (Date.now() - t0) / 1000;
  check(st.state === 'ready', 'the page reads the log', st.text);
  check(Number(st.trials) === wantTrials, 'trials reported', `${st.trials}, the summary has ${wantTrials}`);
  check(Number(st.signals) === wantSignals, 'learning signals reported', `${st.signals}, the summary has ${wantSignals}`);
  check(st.complete === 'true', 'the log is complete');
  console.log(`     load: ${loadS.toFixed(2)} s from navigation to ready (parsing ${st.loadMs} ms), ${st.frames} frames, ${whole.length} bytes`);

  // A step-over: the first trial cleared without a signal, shortly before it ends.
  const info = await page.evaluate(() => window.hurdleReplay.info());
  const clean = info.trials.find((t) => t.end && t.end.cleared && t.end.signal === 0) || info.trials[0];
  const at = (await page.evaluate((n) => window.hurdleReplay.stepOverTime(n), clean.index + 1)) ?? clean.end.t - 0.35;
  await page.evaluate((t) => window.hurdleReplay.seek(t), at);
  await new Promise((ok) => setTimeout(ok, 300));
  const box = await page.evaluate(() => window.hurdleReplay.robotScreenBox());
  const shot = PNG.sync.read(await page.screenshot({ type: 'png' }));
  if (args.screenshot) writeFileSync(args.screenshot, PNG.sync.write(shot));
  const bg = [(box.background >> 16) & 255, (box.background >> 8) & 255, box.background & 255];
  let inside = 0;
  let differ = 0;
  for (let y = Math.max(0, Math.floor(box.y)); y < Math.min(shot.height, Math.ceil(box.y + box.height)); ++y) {
    for (let x = Math.max(0, Math.floor(box.x)); x < Math.min(shot.width, Math.ceil(box.x + box.width)); ++x) {
      const i = 4 * (y * shot.width + x);
      ++inside;
      const d = Math.abs(shot.data[i] - bg[0]) + Math.abs(shot.data[i + 1] - bg[1]) + Math.abs(shot.data[i + 2] - bg[2]);
      if (d > 60) ++differ;
    }
  }
  check(inside > 2000, 'the robot is on the screen', `${inside} px in its box at t = ${at.toFixed(2)} s (trial ${clean.index + 1})`);
  // The floor is not the background colour either, so count only the robot's
  // own colours: blue torso, dark or grey legs.
  let robotPx = 0;
  for (let y = Math.max(0, Math.floor(box.y)); y < Math.min(shot.height, Math.ceil(box.y + box.height)); ++y) {
    for (let x = Math.max(0, Math.floor(box.x)); x < Math.min(shot.width, Math.ceil(box.x + box.width)); ++x) {
      const i = 4 * (y * shot.width + x);
      const [r, g, b] = [shot.data[i], shot.data[i + 1], shot.data[i + 2]];
      const blue = b > r + 40 && b > g + 10;
      const dark = r < 90 && g < 90 && b < 90;
      if (blue || dark) ++robotPx;
    }
  }
  check(robotPx > 0.08 * inside, 'robot pixels in its box', `${robotPx} of ${inside} (${differ} differ from the background)`);
  check(errors.length === 0, 'no console error', errors.join(' | '));

  // A cut file: a clear message, not a blank canvas.
  await page.goto(url('cut.poses.gz'));
  const cutSt = await loaded(page);
  const said = `${cutSt.text} ${cutSt.message}`;
  check(/truncated/.test(said) && cutSt.message !== '', 'a cut log is reported as truncated', said);

  // A foreign file through the file picker.
  await page.goto(url('run.poses.gz').split('?')[0]);
  await page.waitForFunction(() => document.getElementById('status').dataset.state === 'empty', { timeout: 20000 });
  const input = await page.$('#file');
  await input.uploadFile(resolve(args.summary));  // chromium ignores a path with '..' in it
  await page.waitForFunction(() => document.getElementById('status').dataset.state === 'error', { timeout: 20000 });
  const foreign = await page.evaluate(() => document.getElementById('message').textContent);
  check(/is not a hurdle pose log/.test(foreign), 'a foreign file is refused by name', foreign);
} finally {
  await browser.close();
  server.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
