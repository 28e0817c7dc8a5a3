// The viewer in a real browser: Debian's chromium, headless, WebGL through SwiftShader, driven by
// playwright-core. Run by ctest (viewer.browser) as
//   node viewer/test/browser_test.mjs --bin BUILD/bin --flow-table BUILD/bin/flow_color_table
//        --work DIR [--shots DIR] [--update-reference]
// It trains the smoke profile's `both` variant (seconds), predicts its train scenes, writes a viewer
// folder with labels, the prediction and TeFlow's votes (`teflow view --votes`), serves it on the
// loopback and checks, failing on any console error, page error or HTTP error:
//   1. the points drawn equal the manifest's count in every view; scrubbing to another frame
//      changes them;
//   2. the page's colour wheel equals the C++ FlowColor on a table of flows (exactly);
//   3. the pixel at the top point of the fastest object has that point's flow colour;
//   4. a click on a cluster shows the same record as `teflow supervise --json` of that window;
//   5. the canvas of a fixed fixture folder (fixture.mjs) matches viewer/test/reference.png (mean absolute
//      difference ≤ 1.0 of 255 per channel and ≤ 0.5 % of the pixels off by more than 48);
//   6. the screenshot button downloads a PNG of the canvas;
//   7. bad input: a prediction folder of other frames, a missing scene, a port in use — each a
//      clear error naming it, exit status non-zero;
// and prints the frame rate it measured.
import { execFileSync, spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchBrowser } from './launch.mjs';
import { writeFixture } from './fixture.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..', '..');
const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1] && !all[i + 1].startsWith('--') ? all[i + 1] : true]);
  return acc;
}, []));
const bin = path.resolve(args.bin || path.join(root, 'build', 'bin'));
const work = path.resolve(args.work || path.join(root, 'build', 'viewer-test'));
const shots = args.shots ? path.resolve(args.shots) : path.join(work, 'shots');
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(shots, { recursive: true });

let failures = 0;
function check(ok, what, detail = '') {
  console.log(`${ok ? 'PASS' : 'FAIL'} ${what}${detail ? ` — ${detail}` : ''}`);
  if (!ok) failures += 1;
}
function run(tool, toolArgs, options = {}) {
  try {
    return { code: 0, out: execFileSync(path.join(bin, tool), toolArgs, { cwd: root, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], ...options }) };
  } catch (e) {
    return { code: e.status ?? 1, out: `${e.stdout || ''}${e.stderr || ''}` };
  }
}
function must(result, what) {
  if (result.code !== 0) { console.log(result.out); throw new Error(`${what} failed (exit ${result.code})`); }
  return result.out;
}
// `teflow view --serve`: resolves with its URL once it prints it.
function serve(folder, port = 0) {
  const child = spawn(path.join(bin, 'teflow'), ['view', '--serve', '--out', folder, '--port', String(port)], { cwd: root });
  let text = '';
  return new Promise((resolve, reject) => {
    child.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) resolve({ child, url: m[0], port: Number(m[1]) });
    });
    child.stderr.on('data', (d) => { text += d; });
    child.on('exit', (code) => reject(new Error(`teflow view --serve exited ${code}: ${text}`)));
  });
}


// ---- data: a trained smoke model, its predictions, labels and votes
const experiment = 'experiments/ablate_pool.yaml';
const common = ['--profile', 'smoke', '--set', `data.cache_dir=${work}/cache`, '--set', 'data.frames_per_scene=20'];
must(run('teflow-run', [experiment, '--only', 'both', ...common, '--set', `runtime.output_dir=${work}/runs`]), 'teflow-run (smoke)');
const checkpoint = `${work}/runs/ablate_pool/both/best.pt`;
must(run('teflow', ['predict', '--checkpoint', checkpoint, '--experiment', experiment, ...common, '--split', 'train', '--out', `${work}/pred`]), 'teflow predict');
const viewArgs = ['view', '--experiment', experiment, '--variant', 'both', ...common, '--split', 'train', '--scene', 'scene-1',
  '--pred', `both=${work}/pred`, '--votes', '--checkpoint', checkpoint];
const written = must(run('teflow', [...viewArgs, '--out', `${work}/view`]), 'teflow view');
console.log(written.trim());
const manifest = JSON.parse(fs.readFileSync(`${work}/view/manifest.json`, 'utf8'));
const fixture = writeFixture(`${work}/fixture`, `${work}/view`);

// ---- 7. bad input
{
  must(run('teflow', ['predict', '--checkpoint', checkpoint, '--experiment', experiment, '--profile', 'smoke',
    '--set', `data.cache_dir=${work}/cache-8`, '--split', 'train', '--out', `${work}/pred-8`]), 'teflow predict (8 frames)');
  const mismatch = run('teflow', ['view', '--experiment', experiment, ...common, '--split', 'train', '--scene', 'scene-1',
    '--pred', `both=${work}/pred-8`, '--out', `${work}/bad`]);
  check(mismatch.code !== 0 && /pred-8\/scene-1\.h5 has 8 frames .*the scene scene-1 has 20/.test(mismatch.out),
    'a prediction folder of other frames is refused, naming the file and both frame counts', mismatch.out.trim().split('\n').pop());
  const missing = run('teflow', ['view', '--experiment', experiment, ...common, '--split', 'train', '--scene', 'scene-9', '--out', `${work}/bad`]);
  check(missing.code !== 0 && /--scene scene-9: not a scene of .*its scenes: scene-0 scene-1/.test(missing.out),
    'a missing scene is refused, listing the scenes there', missing.out.trim().split('\n').pop());
}

// ---- the browser
const server = await serve(`${work}/view`);
const busy = run('teflow', ['view', '--serve', '--out', `${work}/view`, '--port', String(server.port)]);
check(busy.code !== 0 && new RegExp(`--port ${server.port}: cannot listen on 127.0.0.1:${server.port} .*in use`).test(busy.out),
  'a port in use is refused, naming it and what to do', busy.out.trim().split('\n').pop());
const fixtureServer = await serve(fixture);

const browser = await launchBrowser();
const problems = [];
async function open(url) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 }, deviceScaleFactor: 1, acceptDownloads: true });
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()} ${r.url()}`); });
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  await page.goto(url);
  await page.evaluate(() => window.teflowViewer.ready);
  return page;
}
const viewer = (page, f, arg) => page.evaluate(f, arg);
try {
  const page = await open(server.url);

  // 1. points drawn; scrubbing
  const drawn0 = await viewer(page, () => window.teflowViewer.drawn());
  check(drawn0.length === manifest.views.length && drawn0.every((d) => d.count === manifest.frames[0].points && d.visible),
    'every view draws the manifest\'s points of frame 0', JSON.stringify(drawn0) + ` manifest ${manifest.frames[0].points}`);
  const sum0 = await viewer(page, () => window.teflowViewer.positionsSum());
  await viewer(page, () => window.teflowViewer.setFrame(5));
  const drawn5 = await viewer(page, () => window.teflowViewer.drawn());
  const sum5 = await viewer(page, () => window.teflowViewer.positionsSum());
  check(drawn5.every((d) => d.count === manifest.frames[5].points) && sum5 !== sum0,
    'scrubbing to frame 5 draws its points instead', `${drawn5.map((d) => d.count)} vs manifest ${manifest.frames[5].points}; sums ${sum0.toFixed(2)} -> ${sum5.toFixed(2)}`);

  // 2. the colour wheel
  const table = JSON.parse(execFileSync(path.resolve(args['flow-table'] || path.join(bin, 'flow_color_table')), { encoding: 'utf8' }));
  const js = await viewer(page, (rows) => rows.map(([u, v, r]) => window.teflowViewer.flowColor(u, v, r)), table);
  const off = table.filter((row, i) => row[3] !== js[i][0] || row[4] !== js[i][1] || row[5] !== js[i][2]);
  check(off.length === 0, `the page's colour wheel equals the C++ FlowColor on ${table.length} flows`, off.length ? `first differing: ${JSON.stringify(off[0])}` : '');

  // 3. the pixel of a moving object
  const target = await viewer(page, async () => {
    const v = window.teflowViewer;
    await v.setFrame(4);
    v.setColor('flow'); v.setPointSize(6); v.topDown();
    const d = v.current(), n = d.entry.points;
    let best = -1, speed = 0;
    for (let i = 0; i < n; ++i) {
      if (d.ground[i] || !d.instance[i]) continue;
      const s = Math.hypot(d.flow[3 * i], d.flow[3 * i + 1]);
      if (s > speed) { speed = s; best = i; }
    }
    let top = best;  // the object's highest point is what the camera above sees
    for (let i = 0; i < n; ++i) if (d.instance[i] === d.instance[best] && d.points[3 * i + 2] > d.points[3 * top + 2]) top = i;
    const p = v.project(0, top);
    return { index: top, speed, p, pixel: v.pixel(p.x, p.y), expected: v.flowColor(d.flow[3 * top], d.flow[3 * top + 1], v.state.maxFlow) };
  });
  const diff = Math.max(...[0, 1, 2].map((c) => Math.abs(target.pixel[c] - target.expected[c])));
  check(diff <= 12, 'the pixel at the top point of the fastest object has its flow colour',
    `point ${target.index} (${target.speed.toFixed(3)} m/frame) at (${target.p.x.toFixed(1)}, ${target.p.y.toFixed(1)}): pixel ${target.pixel.slice(0, 3)} expected ${target.expected}`);
  await page.screenshot({ path: `${shots}/flow-truth-prediction.png` });
  await viewer(page, () => window.teflowViewer.setColor('error'));
  await page.screenshot({ path: `${shots}/error.png` });

  // 4. a cluster click against `teflow supervise --json`
  const voteFrame = manifest.frames.findIndex((f) => f.files.votes &&
    JSON.parse(fs.readFileSync(`${work}/view/${f.files.votes}`, 'utf8')).clusters.some((c) => c.winner >= 0));
  check(voteFrame >= 0, 'some frame has a cluster with a target (for the click)');
  if (voteFrame >= 0) {
    const votes = JSON.parse(fs.readFileSync(`${work}/view/${manifest.frames[voteFrame].files.votes}`, 'utf8'));
    const record = votes.clusters.find((c) => c.winner >= 0);
    const where = await viewer(page, async ({ frame, cluster }) => {
      const v = window.teflowViewer;
      await v.setFrame(frame);
      v.setColor('cluster'); v.setPointSize(6); v.topDown();
      const d = v.current();
      let top = -1;
      for (let i = 0; i < d.entry.points; ++i) if (d.cluster[i] === cluster && (top < 0 || d.points[3 * i + 2] > d.points[3 * top + 2])) top = i;
      return v.project(0, top);
    }, { frame: voteFrame, cluster: record.cluster });
    const box = await page.locator('#canvas').boundingBox();
    await page.mouse.click(box.x + where.x, box.y + where.y);
    const selected = await viewer(page, () => window.teflowViewer.selected());
    const supervisedFile = `${work}/supervise.json`;
    const labels = manifest.labels.replace(/^label sidecar /, '').replace(/\/[^/]+\.h5$/, '');
    const location = path.dirname(fs.readdirSync(`${work}/cache`, { recursive: true })
      .map((f) => path.join(`${work}/cache`, f)).find((f) => f.endsWith('/train/scene-1.h5')));
    must(run('teflow', ['supervise', '--experiment', experiment, '--variant', 'both', '--profile', 'smoke', '--data', location,
      '--scene', 'scene-1', '--frame', String(manifest.frames[voteFrame].index), '--labels', labels, '--checkpoint', checkpoint,
      '--json', supervisedFile]), 'teflow supervise');
    const supervised = JSON.parse(fs.readFileSync(supervisedFile, 'utf8')).clusters.find((c) => c.cluster === record.cluster);
    const close = (a, b) => a.length === b.length && a.every((x, i) => Math.abs(x - b[i]) <= 1e-6 * Math.max(1, Math.abs(b[i])));
    const shown = selected && selected.record;
    const same = shown && supervised && shown.cluster === supervised.cluster && shown.winner === supervised.winner &&
      close(shown.target, supervised.target) && shown.candidates.length === supervised.candidates.length &&
      shown.candidates.every((c, k) => close(c.flow, supervised.candidates[k].flow) &&
        Math.abs(c.weight - supervised.candidates[k].weight) <= 1e-6 && c.agrees_with_winner === supervised.candidates[k].agrees_with_winner);
    const text = await viewer(page, () => window.teflowViewer.panelText());
    const targetText = `target (${supervised.target.map((x) => (Math.abs(x) < 5e-4 ? 0 : x).toFixed(3)).join(', ')})`;
    check(same && text.includes(targetText), `a click on cluster ${record.cluster} of frame ${manifest.frames[voteFrame].index} shows teflow supervise's record`,
      `${shown ? shown.candidates.length : 0} candidates, winner ${shown ? shown.winner : '-'}; panel has "${targetText}": ${text.includes(targetText)}`);
    await page.screenshot({ path: `${shots}/cluster-votes.png` });
  }

  // 6. the screenshot button
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#shot')]);
  const png = fs.readFileSync(await download.path());
  check(png.subarray(1, 4).toString() === 'PNG' && png.readUInt32BE(16) > 0, 'the screenshot button downloads a PNG',
    `${download.suggestedFilename()}, ${png.readUInt32BE(16)} x ${png.readUInt32BE(20)}`);

  // the frame rate on this scene (two views)
  const fps = await viewer(page, () => window.teflowViewer.measureFps(30));
  console.log(`frame rate: ${fps.toFixed(1)} frames/s (${manifest.views.length} views of ${manifest.frames[0].points} points, SwiftShader)`);
  await page.close();

  // 5. the fixture's screenshot against the reference
  const fixturePage = await open(fixtureServer.url);
  const reference = path.join(here, 'reference.png');
  await fixturePage.screenshot({ path: `${shots}/fixture-page.png` });
  const canvasPng = await viewer(fixturePage, () => window.teflowViewer.canvasPng());
  fs.writeFileSync(`${shots}/fixture.png`, Buffer.from(canvasPng.split(',')[1], 'base64'));
  if (args['update-reference'] || !fs.existsSync(reference)) {
    fs.copyFileSync(`${shots}/fixture.png`, reference);
    check(args['update-reference'] === true, 'reference.png written (run again to compare)', reference);
  } else {
    const cmp = await viewer(fixturePage, async ({ a, b }) => {
      const load = (src) => new Promise((resolve, reject) => { const im = new Image(); im.onload = () => resolve(im); im.onerror = reject; im.src = src; });
      const [ia, ib] = await Promise.all([load(a), load(b)]);
      const pixels = (im) => { const c = document.createElement('canvas'); c.width = im.width; c.height = im.height; const x = c.getContext('2d'); x.drawImage(im, 0, 0); return x.getImageData(0, 0, im.width, im.height).data; };
      if (ia.width !== ib.width || ia.height !== ib.height) return { size: `${ia.width}x${ia.height} vs ${ib.width}x${ib.height}` };
      const pa = pixels(ia), pb = pixels(ib);
      let sum = 0, far = 0;
      for (let i = 0; i < pa.length; i += 4) {
        let m = 0;
        for (let c = 0; c < 3; ++c) { const d = Math.abs(pa[i + c] - pb[i + c]); sum += d; m = Math.max(m, d); }
        if (m > 48) far += 1;
      }
      return { mean: sum / (pa.length / 4 * 3), far: far / (pa.length / 4) };
    }, { a: `data:image/png;base64,${fs.readFileSync(`${shots}/fixture.png`).toString('base64')}`, b: `data:image/png;base64,${fs.readFileSync(reference).toString('base64')}` });
    check(!cmp.size && cmp.mean <= 1.0 && cmp.far <= 0.005, 'the fixture\'s screenshot matches viewer/test/reference.png',
      cmp.size || `mean difference ${cmp.mean.toFixed(3)} of 255, ${(100 * cmp.far).toFixed(3)} % of pixels off by > 48`);
  }
  await fixturePage.close();
} finally {
  await browser.close();
  server.child.kill();
  fixtureServer.child.kill();
}
check(problems.length === 0, 'no console error, page error or HTTP error', problems.slice(0, 5).join('; '));
console.log(failures ? `${failures} check(s) failed` : 'all checks passed');
process.exit(failures ? 1 : 0);
