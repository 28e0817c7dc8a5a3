// A fixed viewer folder for the reference screenshot of browser_test.mjs: the page of a folder
// `teflow view` wrote, over a disc of points whose flow points away from the centre (the colour
// wheel laid out on the ground) in the truth's view and turned by 30° in a "prediction" view, with
// a box standing on it. It does not depend on the synthetic world or on training.
import fs from 'node:fs';
import path from 'node:path';

export function writeFixture(folder, written) {
  fs.mkdirSync(path.join(folder, 'frames', '0'), { recursive: true });
  for (const f of ['index.html', 'viewer.js', 'viewer.css']) fs.copyFileSync(path.join(written, f), path.join(folder, f));
  fs.cpSync(path.join(written, 'three'), path.join(folder, 'three'), { recursive: true });
  const source = JSON.parse(fs.readFileSync(path.join(written, 'manifest.json'), 'utf8'));
  const points = [], truth = [], pred = [], ground = [];
  const turn = Math.PI / 6;
  for (let x = -30; x <= 30; x += 0.75) {
    for (let y = -30; y <= 30; y += 0.75) {
      if (x * x + y * y > 900) continue;
      const u = x / 25, v = y / 25;
      points.push(x, y, -1.8); ground.push(1);
      truth.push(u, v, 0);
      pred.push(u * Math.cos(turn) - v * Math.sin(turn), u * Math.sin(turn) + v * Math.cos(turn), 0);
    }
  }
  for (let x = 5; x <= 9; x += 0.25) for (let y = -2; y <= 0; y += 0.25) for (let z = -1.5; z <= 0; z += 0.5) {
    points.push(x, y, z); ground.push(0); truth.push(0.8, 0, 0); pred.push(0.6, 0.1, 0);
  }
  const n = ground.length;
  const write = (name, array) => fs.writeFileSync(path.join(folder, 'frames', '0', name), Buffer.from(array.buffer));
  write('points.f32', new Float32Array(points));
  write('flow.f32', new Float32Array(truth));
  write('pred0.f32', new Float32Array(pred));
  write('ground.u8', new Uint8Array(ground));
  const identity = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  const manifest = {
    format: 1, scene: 'fixture', source: 'viewer/test/fixture.mjs', labels: 'none',
    views: [{ name: 'ground truth', flow: 'flow' }, { name: 'turned 30°', flow: 'pred0' }],
    max_flow: 1, max_error: 0.5, classes: source.classes, wheel: source.wheel,
    frames: [{ index: 0, key: '0', points: n, pose: identity,
      files: { points: 'frames/0/points.f32', flow: 'frames/0/flow.f32', pred0: 'frames/0/pred0.f32', ground: 'frames/0/ground.u8' } }],
  };
  fs.writeFileSync(path.join(folder, 'manifest.json'), JSON.stringify(manifest));
  return folder;
}
