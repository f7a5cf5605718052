#!/usr/bin/env node
// Headless-Chromium screenshot of a page, for tests that must see what a person would see
// (the Rerun web viewer, gearsfd-analyze's HTML report). Drives Debian's /usr/bin/chromium with
// playwright-core (no browser download). See README.md in this folder.
//
// Usage: screenshot.mjs URL OUT.png [--wait-ms N] [--wait-for SELECTOR] [--width W] [--height H]
//                       [--timeout-ms N] [--chromium PATH] [--arg FLAG]...
//
// Loads URL in a fresh profile, waits for SELECTOR (if given) and then N ms, writes a PNG of the
// viewport, and prints one JSON line on stdout: {"out", "width", "height", "elapsed_ms",
// "console_errors", "page_errors"}. The page's console errors and uncaught exceptions go to
// stderr. Exit 0 when the PNG was written, 1 on a failure (browser, navigation, selector
// timeout), 2 on a usage error.

import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const USAGE =
  'usage: screenshot.mjs URL OUT.png [--wait-ms N] [--wait-for SELECTOR] [--width W] [--height H] ' +
  '[--timeout-ms N] [--chromium PATH] [--arg FLAG]...';

// Flags that work on these machines: as root without a sandbox, software rendering, and no
// background connections (the closed network refuses them, many at a time).
const CHROMIUM_FLAGS = [
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];

function usage(message) {
  process.stderr.write(`screenshot.mjs: ${message}\n${USAGE}\n`);
  process.exit(2);
}

function parseArgs(argv) {
  const opts = {
    waitMs: 0,
    waitFor: null,
    width: 1600,
    height: 1000,
    timeoutMs: 120000,
    chromium: '/usr/bin/chromium',
    extraArgs: [],
  };
  const positional = [];
  const number = (flag, value) => {
    const n = Number(value);
    if (value === undefined || !Number.isFinite(n) || n < 0) usage(`${flag} needs a non-negative number`);
    return n;
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const next = () => {
      if (i + 1 >= argv.length) usage(`${a} needs a value`);
      return argv[++i];
    };
    switch (a) {
      case '--wait-ms': opts.waitMs = number(a, next()); break;
      case '--wait-for': opts.waitFor = next(); break;
      case '--width': opts.width = number(a, next()); break;
      case '--height': opts.height = number(a, next()); break;
      case '--timeout-ms': opts.timeoutMs = number(a, next()); break;
      case '--chromium': opts.chromium = next(); break;
      case '--arg': opts.extraArgs.push(next()); break;
      case '-h':
      case '--help':
        process.stdout.write(`${USAGE}\n`);
        process.exit(0);
        break;
      default:
        if (a.startsWith('--')) usage(`unknown option ${a}`);
        positional.push(a);
    }
  }
  if (positional.length !== 2) usage('expected URL and OUT.png');
  [opts.url, opts.out] = positional;
  return opts;
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const started = Date.now();
  const profile = mkdtempSync(join(tmpdir(), 'gearsfd-chromium-'));
  let context;
  let consoleErrors = 0;
  let pageErrors = 0;
  try {
    context = await chromium.launchPersistentContext(profile, {
      executablePath: opts.chromium,
      headless: true,
      args: [...CHROMIUM_FLAGS, ...opts.extraArgs],
      viewport: { width: opts.width, height: opts.height },
      timeout: opts.timeoutMs,
    });
    const page = context.pages()[0] ?? (await context.newPage());
    page.on('console', (msg) => {
      if (msg.type() === 'error') {
        consoleErrors += 1;
        process.stderr.write(`console error: ${msg.text()}\n`);
      }
    });
    page.on('pageerror', (err) => {
      pageErrors += 1;
      process.stderr.write(`page error: ${err.message}\n`);
    });
    await page.goto(opts.url, { waitUntil: 'load', timeout: opts.timeoutMs });
    if (opts.waitFor) {
      await page.waitForSelector(opts.waitFor, { timeout: opts.timeoutMs });
    }
    if (opts.waitMs > 0) {
      await page.waitForTimeout(opts.waitMs);
    }
    await page.screenshot({ path: opts.out, fullPage: false });
    process.stdout.write(
      `${JSON.stringify({
        out: opts.out,
        width: opts.width,
        height: opts.height,
        elapsed_ms: Date.now() - started,
        console_errors: consoleErrors,
        page_errors: pageErrors,
      })}\n`,
    );
  } finally {
    if (context) await context.close();
    rmSync(profile, { recursive: true, force: true });
  }
}

main().catch((err) => {
  process.stderr.write(`screenshot.mjs: ${err.message ?? err}\n`);
  process.exit(1);
});
