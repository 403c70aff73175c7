// End-to-end test of the main job (`percal run`) on a tiny study file: every stage runs
// (design, Blender renders, stimulus set), the server serves a HIT to a headless-browser
// participant, simulated participants answer through the HTTP API, `analyze` writes the
// report and a measure file, and `score` uses that measure.
// usage: node main_job_e2e.js PERCAL_BINARY
'use strict';
const {chromium} = require('playwright-core');
const {spawn, execFileSync} = require('child_process');
const assert = require('assert');
const fs = require('fs');
const net = require('net');
const os = require('os');
const path = require('path');

const percal = process.argv[2];
if (!percal) {
  console.error('usage: node main_job_e2e.js PERCAL');
  process.exit(2);
}
const PANORAMAS = '/usr/share/blender/datafiles/studiolights/world';
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'percal-main-job-'));
const PAIRS_PER_HIT = 4;

function sql(db, query) {
  return execFileSync('sqlite3', ['-readonly', db, query], {encoding: 'utf8'}).trim();
}

function freePort() {
  return new Promise((ok) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => ok(p)); });
  });
}

// Runs `percal args...`, resolves with its output once `until` appears (the process keeps
// running) or with its exit code when it ends.
function runPercal(args, until) {
  const child = spawn(percal, args, {stdio: ['ignore', 'pipe', 'pipe']});
  let out = '';
  const done = new Promise((ok) => {
    const onData = (d) => {
      process.stdout.write(d);
      out += d;
      if (until && out.includes(until)) ok({child, out, running: true});
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', onData);
    child.on('exit', (code, signal) => ok({child, out, code, signal, running: false}));
  });
  return done;
}

async function main() {
  const port = await freePort();
  const studyPath = path.join(work, 'tiny_study.json');
  fs.writeFileSync(studyPath, JSON.stringify({
    name: 'tiny e2e study',
    work_dir: 'work',
    panoramas: {dir: PANORAMAS, scenes: {'city.exr': {type: 'urban', indoor: false}, 'forest.exr': {type: 'nature', indoor: false}}},
    design: {experiment: 'exp1', pairs: 6, seed: 3, width: 96, height: 72, sentinel_fraction: 0.2, size_min: 0.3, size_max: 0.5},
    render: {samples: 8, workers: 2},
    server: {port, recruitment: 'lab', hit: {pairs_per_hit: PAIRS_PER_HIT, sentinels_per_hit: 1, target_answers_per_stimulus: 100},
             checks: {min_response_ms: 0}, client: {min_window_width: 800, min_window_height: 500}},
    simulate: {participants: 6, seed: 2},
    analysis: {bootstrap: 20},
  }, null, 2));
  const w = path.join(work, 'work');

  // 1. Build everything and serve.
  const first = await runPercal(['run', studyPath], 'serving until Ctrl-C');
  assert.ok(first.running, 'percal run stopped early:\n' + first.out);
  process.on('exit', () => first.child.kill('SIGKILL'));
  for (const stage of ['design', 'render']) assert.ok(first.out.includes(`percal run: ${stage}: running`), stage + ' did not run');
  const manifest = fs.readFileSync(path.join(w, 'stimuli', 'manifest.jsonl'), 'utf8').trim().split('\n').map(JSON.parse);
  assert.strictEqual(manifest.length, 6);
  for (const m of manifest) for (const k of ['gt', 'perturbed']) assert.ok(fs.statSync(path.join(w, 'stimuli', m.images[k])).size > 0);
  const link = first.out.match(/participant link: (http:\/\/\S+)/)[1];
  const admin = first.out.match(/admin dashboard:\s+(http:\/\/\S+)/)[1];

  // 2. A browser participant completes a HIT.
  const context = await chromium.launchPersistentContext(path.join(work, 'chromium-profile'), {
    executablePath: '/usr/bin/chromium', headless: true, viewport: {width: 1280, height: 800},
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync'],
  });
  const page = await context.newPage();
  await page.goto(link + '?participant=browser-1');
  await page.click('#start');
  for (let p = 0; p < PAIRS_PER_HIT; p++) {
    await page.waitForSelector(`#trial[data-ready="1"][data-position="${p}"]`, {timeout: 20000});
    await page.waitForTimeout(30);
    await page.click(p % 2 ? '#choice-left' : '#choice-right');
  }
  await page.waitForSelector('#end:not([hidden])', {timeout: 20000});
  const dashboard = await context.newPage();
  await dashboard.goto(admin);
  await dashboard.waitForLoadState('networkidle');
  await context.close();
  const db = path.join(w, 'study.sqlite');
  assert.strictEqual(sql(db, "SELECT count(*) FROM answers_export WHERE worker_id = 'browser-1'"), String(PAIRS_PER_HIT));

  // 3. Ctrl-C stops the server cleanly.
  first.child.kill('SIGINT');
  const stopped = await new Promise((ok) => first.child.on('exit', (code, signal) => ok({code, signal})));
  assert.strictEqual(stopped.code, 0, 'percal run did not stop cleanly: ' + JSON.stringify(stopped));

  // 4. Again with simulated participants: the built stages are up to date, answers come back
  //    through the HTTP API, and the report and the measure are written.
  const second = await runPercal(['run', studyPath, '--simulate', '--no-serve']);
  assert.strictEqual(second.code, 0, second.out);
  assert.ok(second.out.includes('percal run: design: up to date'));
  assert.ok(second.out.includes('percal run: render: up to date'));
  const simulated = +sql(db, "SELECT count(*) FROM answers_export WHERE worker_id LIKE 'sim%'");
  assert.ok(simulated >= 6 * PAIRS_PER_HIT, 'simulated answers: ' + simulated);
  const report = fs.readFileSync(path.join(w, 'report', 'report.html'), 'utf8');
  assert.ok(/simulated/i.test(report), 'the report does not say the answers are simulated');
  const measurePath = path.join(w, 'report', 'measure.json');
  const measure = JSON.parse(fs.readFileSync(measurePath, 'utf8'));
  assert.deepStrictEqual(Object.keys(measure.planes).sort(), ['hfov', 'pitch', 'roll', 'xi']);
  // --no-serve alone: nothing needs the server, so it is not started and not announced.
  const third = await runPercal(['run', studyPath, '--no-serve']);
  assert.strictEqual(third.code, 0, third.out);
  assert.ok(third.out.includes('percal run: built;') && !third.out.includes('being served'), third.out);

  // 5. score uses that measure.
  const preds = path.join(work, 'predictions.csv');
  fs.writeFileSync(preds, 'image_id,method,gt_roll,est_roll\nimg1,demo,2.0,7.0\nimg2,demo,-3.0,-1.0\n');
  const scoreOut = path.join(work, 'scores');
  execFileSync(percal, ['score', '--measure', measurePath, '--predictions', preds, '--gt', 'gt_roll=roll:deg',
                        '--est', 'est_roll=roll:deg', '--out', scoreOut, '--no-plot'], {stdio: 'inherit'});
  const scores = fs.readFileSync(path.join(scoreOut, 'scores.csv'), 'utf8');
  assert.ok(scores.includes('img1') && scores.includes('roll'), scores);
  console.log('main job e2e: ok (work folder ' + work + ')');
}

main().catch((e) => { console.error(e); process.exit(1); });
