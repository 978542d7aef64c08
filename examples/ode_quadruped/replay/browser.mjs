// SPDX-License-Identifier: MIT
// Debian's chromium under puppeteer-core, headless, WebGL by SwiftShader
// (no GPU needed); puppeteer's own browser download is never used.
import puppeteer from 'puppeteer-core';

export async function launch(chromium = process.env.HURDLE_CHROMIUM || '/usr/bin/chromium', width = 1280, height = 800) {
  return puppeteer.launch({
    executablePath: chromium,
    headless: true,
    defaultViewport: { width, height },
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
      `--window-size=${width},${height}`],
  });
}

/// Waits until the page has read its log (or refused it); returns the status element's data.
export async function loaded(page, timeoutMs = 60000) {
  await page.waitForFunction(() => {
    const s = document.getElementById('status');
    return s && (s.dataset.state === 'ready' || s.dataset.state === 'error');
  }, { timeout: timeoutMs, polling: 100 });
  return page.evaluate(() => {
    const s = document.getElementById('status');
    const m = document.getElementById('message');
    return { ...s.dataset, text: s.textContent, message: m.hidden ? '' : m.textContent };
  });
}
