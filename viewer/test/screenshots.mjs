// Pictures and the frame rate of a viewer folder, taken in the test browser (Debian's chromium,
// headless, WebGL on SwiftShader): what docs/viewer.md and the README show.
//   node viewer/test/screenshots.mjs --url http://127.0.0.1:PORT/ --out DIR [--frame K]
//        [--width 1600 --height 800] [--fps-frames 30]
// Writes DIR/flow.png (every view coloured by the flow wheel), DIR/error.png (end-point error),
// DIR/votes.png (the panel of the cluster with the most points among those with a target, in the
// first frame from K on that has one) and prints the frames per second of drawing and of
// stepping to the next frame (load + colour + draw).
import fs from 'node:fs';
import { launchBrowser } from './launch.mjs';

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
  return acc;
}, []));
const out = args.out || 'shots';
fs.mkdirSync(out, { recursive: true });
const browser = await launchBrowser();
const page = await browser.newPage({
  viewport: { width: Number(args.width || 1600), height: Number(args.height || 800) }, deviceScaleFactor: 1,
});
page.on('pageerror', (e) => console.log(`page error: ${e.message}`));
await page.goto(args.url);
await page.evaluate(() => window.teflowViewer.ready);
const frame = Number(args.frame || 0);
const info = await page.evaluate(async (k) => {
  const v = window.teflowViewer;
  await v.setFrame(k);
  v.setPointSize(2);
  v.setColor('flow');
  return { points: v.current().entry.points, views: v.drawn().length };
}, frame);
await page.screenshot({ path: `${out}/flow.png` });
await page.evaluate(() => window.teflowViewer.setColor('error'));
await page.screenshot({ path: `${out}/error.png` });

const n = Number(args['fps-frames'] || 30);
const draw = await page.evaluate((count) => window.teflowViewer.measureFps(count), n);
const step = await page.evaluate(async (count) => {
  const v = window.teflowViewer, frames = v.state.manifest.frames.length;
  v.setColor('flow');
  const t0 = performance.now();
  for (let i = 1; i <= count; ++i) { await v.setFrame(i % frames); v.pixel(0, 0); }
  return count / ((performance.now() - t0) / 1000);
}, Math.min(n, 20));
console.log(`${info.views} views of ${info.points} points: drawing ${draw.toFixed(1)} frames/s, stepping through frames ${step.toFixed(1)} frames/s`);

// The votes of the largest cluster with a target.
const clicked = await page.evaluate(async (k) => {
  const v = window.teflowViewer, frames = v.state.manifest.frames;
  for (let f = k; f < frames.length; ++f) {
    if (!frames[f].files.votes) continue;
    await v.setFrame(f);
    const d = v.current();
    const records = d.votes.clusters.filter((c) => c.winner >= 0).sort((a, b) => b.points - a.points);
    if (!records.length) continue;
    v.setColor('cluster');
    v.setPointSize(4);
    v.topDown();
    let top = -1;
    for (let i = 0; i < d.entry.points; ++i) {
      if (d.cluster[i] === records[0].cluster && (top < 0 || d.points[3 * i + 2] > d.points[3 * top + 2])) top = i;
    }
    return { frame: f, cluster: records[0].cluster, at: v.project(0, top) };
  }
  return null;
}, frame);
if (clicked) {
  const box = await page.locator('#canvas').boundingBox();
  await page.mouse.click(box.x + clicked.at.x, box.y + clicked.at.y);
  await page.mouse.move(2, box.y + box.height - 2);
  await page.screenshot({ path: `${out}/votes.png` });
  console.log(`votes: cluster ${clicked.cluster} of frame position ${clicked.frame}`);
} else {
  console.log('votes: no frame with a cluster target from --frame on');
}
await browser.close();
