#!/usr/bin/env node
// SPDX-License-Identifier: MIT
// Serves the replay page and pose logs on 127.0.0.1 (a page opened as a
// file may not fetch, so ?run= needs a server; the file picker does not).
//   node serve.mjs RUN.poses.gz [MORE.poses.gz ...] [--port 8765]
import { createReadStream, existsSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { basename, extname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const PAGE_DIR = fileURLToPath(new URL('./page/', import.meta.url));
const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript', '.css': 'text/css', '.png': 'image/png' };

/// Starts the server; `runs` maps a name to a file served as /runs/NAME.
/// Resolves to { server, url(name) }.
export function startServer(runs = {}, port = 0, pageDir = PAGE_DIR) {
  const server = createServer((req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    let file = null;
    let type = 'application/octet-stream';
    if (path.startsWith('/runs/')) {
      file = runs[path.slice(6)] || null;
    } else {
      const rel = path === '/' ? 'index.html' : path.slice(1);
      if (!rel.includes('..')) file = join(pageDir, rel);
      type = TYPES[extname(rel)] || type;
    }
    if (!file || !existsSync(file) || !statSync(file).isFile()) {
      res.writeHead(404, { 'content-type': 'text/plain' });
      res.end('not found\n');
      return;
    }
    res.writeHead(200, { 'content-type': type, 'content-length': statSync(file).size, 'cache-control': 'no-store' });
    createReadStream(file).pipe(res);
  });
  return new Promise((ok, fail) => {
    server.once('error', fail);
    server.listen(port, '127.0.0.1', () => {
      const base = `http://127.0.0.1:${server.address().port}/`;
      ok({ server, base, url: (name, extra = '') => `${base}?run=runs/${encodeURIComponent(name)}${extra}` });
    });
  });
}

async function main() {
  const args = process.argv.slice(2);
  let port = 8765;
  const runs = {};
  for (let k = 0; k < args.length; ++k) {
    if (args[k] === '--port') port = Number(args[++k]);
    else if (args[k] === '--help' || args[k] === '-h') {
      console.log('usage: node serve.mjs RUN.poses.gz [MORE ...] [--port 8765]');
      return;
    } else {
      const f = resolve(args[k]);
      if (!existsSync(f)) {
        console.error(`serve.mjs: ${args[k]}: no such file`);
        process.exit(2);
      }
      runs[basename(f)] = f;
    }
  }
  if (!existsSync(join(PAGE_DIR, 'replay.js'))) {
    console.error(`serve.mjs: ${PAGE_DIR} has no replay.js: build the page first (cmake --build build --target hurdle_replay)`);
    process.exit(2);
  }
  const { base, url } = await startServer(runs, port);
  const names = Object.keys(runs);
  console.log(names.length ? names.map((n) => `replay: ${url(n)}`).join('\n') : `replay page: ${base} (pick a file)`);
  console.log('Ctrl-C stops the server.');
}

if (import.meta.url === pathToFileURL(process.argv[1]).href) main();
