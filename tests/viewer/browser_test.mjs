// Browser test of `wts view`: writes a scene with `wts scene`, turns it into the self-contained viewer page
// with `wts view`, opens that page from file:// in Debian's headless Chromium (driven by playwright-core from
// viewer/node_modules) and checks what the page reports on <body> (data-ready, data-meshes, data-points,
// data-robot-poses, data-error) against the scene's own files, that the WebGL canvas is not blank, and
// that the page logged no error and asked for nothing over the network.
//
//   node tests/viewer/browser_test.mjs WTS_EXE WORKDIR
//
// Prints one line per check, the page's load time and the HTML size, and closes with
// "viewer: N passed, M failed"; exits 1 on any failure (also when Chromium or the npm packages are missing:
// scripts/setup.sh installs them, and a skip would hide a broken setup).
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { inflateSync } from 'node:zlib';

const CHROMIUM = '/usr/bin/chromium';
const VIEWER_DIR = resolve(dirname(fileURLToPath(import.meta.url)), '../../viewer');
const READY_TIMEOUT_MS = 30000;
// At least this share of the canvas's pixels must differ from its most common colour (the background).
const MIN_DRAWN_FRACTION = 0.03;
const CANVAS_ONLY_STYLE = 'body * { visibility: hidden !important; } canvas { visibility: visible !important; }';
// Chromium flags for a closed network: no background connections, updates, sync or first-run work; WebGL
// on the CPU through SwiftShader (no GPU on these machines).
const CHROMIUM_ARGS = [
  '--no-sandbox',
  '--disable-gpu',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-quic',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--no-first-run',
];

function fatal(message) {
  console.log(`FAIL: ${message}`);
  console.log('viewer: 0 passed, 1 failed');
  process.exit(1);
}

function requirePrerequisites() {
  const missing = [];
  if (!existsSync(CHROMIUM)) missing.push(CHROMIUM);
  for (const pkg of ['three', 'playwright-core']) {
    const file = join(VIEWER_DIR, 'node_modules', pkg, 'package.json');
    if (!existsSync(file)) missing.push(file);
  }
  if (missing.length > 0) fatal(`missing ${missing.join(', ')}: run scripts/setup.sh`);
}

// Runs the wts program; a failure ends the test with the command and its last error line.
function runWts(exe, args) {
  const result = spawnSync(exe, args, { encoding: 'utf8' });
  if (result.error) fatal(`cannot run ${exe}: ${result.error.message}`);
  if (result.status !== 0) {
    const lines = `${result.stderr}${result.stdout}`.trim().split('\n');
    const why = result.status === null ? `was killed by ${result.signal}` : `exited ${result.status}`;
    fatal(`wts ${args.join(' ')} ${why}: ${lines[lines.length - 1] || '(no output)'}`);
  }
}

function sceneObjectCount(sceneDir) {
  const file = join(sceneDir, 'scene.json');
  const objects = JSON.parse(readFileSync(file, 'utf8')).objects;
  if (!Array.isArray(objects)) fatal(`${file}: no "objects" array`);
  return objects.length;
}

function plyVertexCount(file) {
  const head = readFileSync(file).subarray(0, 4096).toString('latin1');
  const end = head.indexOf('end_header');
  const match = /^element vertex (\d+)$/m.exec(head.slice(0, end));
  if (end < 0 || !match) fatal(`${file}: no "element vertex N" line in the PLY header`);
  return Number(match[1]);
}

// Decodes an 8-bit RGB or RGBA PNG (what Chromium's screenshots are) into {width, height, channels, data}.
function decodePng(buffer) {
  let offset = 8;
  let header = null;
  const idat = [];
  while (offset < buffer.length) {
    const length = buffer.readUInt32BE(offset);
    const type = buffer.toString('latin1', offset + 4, offset + 8);
    const body = buffer.subarray(offset + 8, offset + 8 + length);
    if (type === 'IHDR') {
      header = { width: body.readUInt32BE(0), height: body.readUInt32BE(4), depth: body[8], color: body[9] };
    }
    if (type === 'IDAT') idat.push(body);
    offset += 12 + length;
  }
  const channels = { 2: 3, 6: 4 }[header?.color];
  if (!header || header.depth !== 8 || !channels || buffer[28] !== 0) {
    throw new Error('screenshot is not an 8-bit non-interlaced RGB/RGBA PNG');
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = header.width * channels;
  const data = Buffer.alloc(stride * header.height);
  for (let y = 0; y < header.height; ++y) {
    unfilterRow(raw, y * (stride + 1), data, y * stride, stride, channels);
  }
  return { width: header.width, height: header.height, channels, data };
}

function unfilterRow(raw, rawStart, out, outStart, stride, bpp) {
  const filter = raw[rawStart];
  for (let i = 0; i < stride; ++i) {
    const x = raw[rawStart + 1 + i];
    const a = i >= bpp ? out[outStart + i - bpp] : 0;
    const b = outStart > 0 ? out[outStart - stride + i] : 0;
    const c = i >= bpp && outStart > 0 ? out[outStart - stride + i - bpp] : 0;
    let predictor = 0;
    if (filter === 1) predictor = a;
    else if (filter === 2) predictor = b;
    else if (filter === 3) predictor = (a + b) >> 1;
    else if (filter === 4) {
      const p = a + b - c;
      const pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      predictor = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
    }
    out[outStart + i] = (x + predictor) & 0xff;
  }
}

// Share of the image's pixels that differ from its most common colour (the background), and how many colours.
function drawnFraction(image) {
  const counts = new Map();
  for (let i = 0; i < image.data.length; i += image.channels) {
    const key = (image.data[i] << 16) | (image.data[i + 1] << 8) | image.data[i + 2];
    counts.set(key, (counts.get(key) ?? 0) + 1);
  }
  const total = Math.max(1, image.width * image.height);
  let background = 0;
  for (const count of counts.values()) background = Math.max(background, count);
  return { fraction: 1 - background / total, colours: counts.size, pixels: total };
}

// Opens the page, waits for data-ready or data-error, and returns what the page reported.
async function loadPage(chromium, htmlFile, workDir) {
  const profile = join(workDir, 'chromium-profile');
  rmSync(profile, { recursive: true, force: true });
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: { width: 1280, height: 800 },
  });
  const problems = [];
  try {
    const page = context.pages()[0] ?? (await context.newPage());
    const oneLine = (text) => text.replace(/\s*\n\s*/g, ' ');
    page.on('console', (m) => m.type() === 'error' && problems.push(`console error: ${oneLine(m.text())}`));
    page.on('pageerror', (e) => problems.push(`page error: ${oneLine(e.message)}`));
    page.on('request', (r) => {
      if (!/^(file|data|blob):/.test(r.url())) problems.push(`network request: ${r.url()}`);
    });
    const start = performance.now();
    try {
      await page.goto(pathToFileURL(htmlFile).href, { waitUntil: 'load', timeout: READY_TIMEOUT_MS });
      await page.waitForFunction(
        () => document.body && (document.body.dataset.ready === '1' || document.body.dataset.error !== undefined),
        null, { timeout: READY_TIMEOUT_MS, polling: 50 });
    } catch (e) {
      const seen = problems.length > 0 ? ` (${problems.join(' | ')})` : '';
      fatal(`${htmlFile} set neither data-ready nor data-error: ${e.message.split('\n')[0]}${seen}`);
    }
    const loadMs = performance.now() - start;
    // A few more frames, so that errors of the render loop and late draws show up too.
    await page.evaluate(() => new Promise((done) => {
      let frames = 10;
      const tick = () => (--frames > 0 ? requestAnimationFrame(tick) : done());
      requestAnimationFrame(tick);
    }));
    const body = await page.evaluate(() => ({ ...document.body.dataset }));
    const canvas = await page.evaluate(() => {
      const all = [...document.querySelectorAll('canvas')].map((c) => c.getBoundingClientRect());
      const largest = all.sort((a, b) => b.width * b.height - a.width * a.height)[0];
      return largest ? { x: largest.x, y: largest.y, width: largest.width, height: largest.height } : null;
    });
    await page.screenshot({ path: join(workDir, 'view.png') });
    // The blank check looks at the WebGL canvas alone: the page's panels (HTML over the canvas) are hidden.
    const png = canvas && (await page.screenshot({ clip: canvas, style: CANVAS_ONLY_STYLE }));
    return { problems, loadMs, body, canvas, png };
  } finally {
    await context.close();
    rmSync(profile, { recursive: true, force: true });
  }
}

function check(results, ok, what) {
  results.push(ok);
  console.log(`${ok ? 'ok  ' : 'FAIL'}: ${what}`);
}

async function main() {
  const [exe, workArg] = process.argv.slice(2);
  if (!exe || !workArg) fatal('usage: node browser_test.mjs WTS_EXE WORKDIR');
  requirePrerequisites();
  const workDir = resolve(workArg);
  const sceneDir = join(workDir, 'scene');
  const htmlFile = join(workDir, 'view.html');
  rmSync(sceneDir, { recursive: true, force: true });
  rmSync(htmlFile, { force: true });
  mkdirSync(workDir, { recursive: true });
  runWts(exe, ['scene', '--env', '4', '--seed', '3', '--out', sceneDir, '--width', '320', '--height', '192']);
  runWts(exe, ['view', sceneDir, '--out', htmlFile]);
  const objects = sceneObjectCount(sceneDir);
  const points = plyVertexCount(join(sceneDir, 'cloud.ply'));
  const htmlBytes = statSync(htmlFile).size;

  const { chromium } = createRequire(join(VIEWER_DIR, 'package.json'))('playwright-core');
  const page = await loadPage(chromium, htmlFile, workDir);
  const { body } = page;
  console.log(`viewer: html ${(htmlBytes / 1048576).toFixed(2)} MiB (${htmlBytes} bytes), ` +
              `load ${page.loadMs.toFixed(0)} ms (navigation to data-ready)`);
  console.log(`viewer: body ${JSON.stringify(body)}`);

  const results = [];
  check(results, page.problems.length === 0,
        page.problems.length === 0 ? 'no console errors, page errors or network requests'
                                   : page.problems.join(' | '));
  check(results, body.error === undefined && body.ready === '1',
        body.error === undefined ? 'data-ready="1"' : `data-error: ${body.error}`);
  check(results, Number(body.meshes) === objects,
        `data-meshes ${body.meshes} == ${objects} objects in scene.json`);
  check(results, Number(body.points) === points, `data-points ${body.points} == ${points} points in cloud.ply`);
  check(results, Number(body.robotPoses) >= 1, `data-robot-poses ${body.robotPoses} >= 1`);
  if (page.canvas) {
    const drawn = drawnFraction(decodePng(page.png));
    check(results, drawn.colours > 1 && drawn.fraction >= MIN_DRAWN_FRACTION,
          `canvas not blank: ${(100 * drawn.fraction).toFixed(1)}% of ${drawn.pixels} pixels differ from the ` +
          `background (>= ${100 * MIN_DRAWN_FRACTION}%), ${drawn.colours} colours; screenshot ${workDir}/view.png`);
  } else {
    check(results, false, 'the page has no <canvas>');
  }
  const failed = results.filter((ok) => !ok).length;
  console.log(`viewer: ${results.length - failed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

main().catch((e) => fatal(e.message ?? String(e)));
