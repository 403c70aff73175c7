// Browser end-to-end tests of the study: Debian's chromium driven by playwright-core.
// usage: node study_e2e.js PERCAL_BINARY MAKE_TEST_SET_BINARY
// Each flow runs against a real `percal serve` on a synthetic set; answers are checked in
// the SQLite database with the sqlite3 command-line tool.
'use strict';
const {chromium} = require('playwright-core');
const {spawn, execFileSync} = require('child_process');
const assert = require('assert');
const fs = require('fs');
const http = require('http');
const os = require('os');
const path = require('path');

const [percal, makeTestSet] = process.argv.slice(2);
if (!percal || !makeTestSet) {
  console.error('usage: node study_e2e.js PERCAL MAKE_TEST_SET');
  process.exit(2);
}
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'percal-e2e-'));
const TOKEN = 'e2e-admin-token';
const PAIRS = 4;

function sql(db, query) {
  return execFileSync('sqlite3', ['-readonly', db, query], {encoding: 'utf8'}).trim();
}

// A local endpoint standing in for MTurk's externalSubmit and Prolific's completion page.
function startPlatform() {
  const hits = [];
  const server = http.createServer((req, res) => {
    let body = '';
    req.on('data', (c) => { body += c; });
    req.on('end', () => {
      hits.push({method: req.method, url: req.url, body});
      res.writeHead(200, {'Content-Type': 'text/html'});
      res.end('<html><body><p id="platform">received</p></body></html>');
    });
  });
  return new Promise((ok) => server.listen(0, '127.0.0.1', () => ok({server, hits, port: server.address().port})));
}

function startServe(set, db, config) {
  return new Promise((ok, fail) => {
    const child = spawn(percal, ['serve', set, '--db', db, '--config', config, '--port', '0', '--admin-token', TOKEN],
                        {stdio: ['ignore', 'pipe', 'inherit']});
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) ok({child, base: 'http://127.0.0.1:' + m[1]});
    });
    child.on('exit', (code) => fail(new Error('percal serve exited with ' + code + ': ' + out)));
  });
}

// The participant's HIT items, waiting until the page's session request has created the HIT
// (the page may still be posting it when the test starts answering).
async function participantHit(db, externalId) {
  for (let i = 0; i < 200; i++) {
    const items = participantHitNow(db, externalId);
    if (items.length >= PAIRS) return items;
    await new Promise((r) => setTimeout(r, 50));
  }
  throw new Error('no HIT of ' + PAIRS + ' pairs for ' + externalId + ' in the database');
}

function participantHitNow(db, externalId) {
  const rows = sql(db, `SELECT i.position, i.gt_side, s.kind FROM hit_items i JOIN hits h ON h.id = i.hit_id ` +
                       `JOIN participants p ON p.id = h.participant_id JOIN stimuli s ON s.id = i.stimulus_id WHERE p.external_id = '${externalId}' ` +
                       `AND h.status IN ('active','completed') ORDER BY h.created_at DESC, i.position`);
  if (!rows) return [];
  return rows.split('\n').slice(0, PAIRS).map((r) => { const [pos, gt, kind] = r.split('|'); return {pos: +pos, gt, kind}; });
}

async function waitReady(page, position) {
  await page.waitForSelector(`#trial[data-ready="1"][data-position="${position}"]`, {timeout: 10000});
}

// Answers positions [from, to) with `how` ('mouse' | 'keys-fj' | 'keys-arrows'); sentinels
// wrong when failSentinels; other pairs alternate sides.
async function answer(page, db, externalId, from, to, how, failSentinels = false) {
  const items = await participantHit(db, externalId);
  for (let p = from; p < to; p++) {
    await waitReady(page, p);
    await page.waitForTimeout(30);
    const it = items[p];
    let side = it.kind === 'sentinel' ? it.gt : (p % 2 ? 'left' : 'right');
    if (it.kind === 'sentinel' && failSentinels) side = it.gt === 'left' ? 'right' : 'left';
    if (how === 'mouse') await page.click('#choice-' + side);
    else if (how === 'keys-fj') await page.keyboard.press(side === 'left' ? 'f' : 'j');
    else await page.keyboard.press(side === 'left' ? 'ArrowLeft' : 'ArrowRight');
  }
}

async function waitAcked(db, externalId, n) {
  for (let i = 0; i < 200; i++) {
    const c = +sql(db, `SELECT count(*) FROM answers a JOIN participants p ON p.id = a.participant_id WHERE p.external_id = '${externalId}'`);
    if (c >= n) return c;
    await new Promise((r) => setTimeout(r, 50));
  }
  throw new Error('answers of ' + externalId + ' were not stored');
}

async function main() {
  const set = path.join(work, 'set');
  execFileSync(makeTestSet, [set, '30', '6', '512', '384']);  // the stimuli's size: a 900 px window cannot hold two
  const platform = await startPlatform();
  const config = path.join(work, 'study.json');
  fs.writeFileSync(config, JSON.stringify({
    hit: {pairs_per_hit: PAIRS, sentinels_per_hit: 1, target_answers_per_stimulus: 20},
    checks: {min_response_ms: 0},
    client: {min_window_width: 800, min_window_height: 500},
    recruitment: {prolific_completion_url: `http://127.0.0.1:${platform.port}/prolific/complete`,
                  mturk_submit_origins: [`http://127.0.0.1:${platform.port}`]},
    server: {rate_ip_per_second: 0},
  }));
  const db = path.join(work, 'study.sqlite');
  const serve = await startServe(set, db, config);
  process.on('exit', () => serve.child.kill('SIGKILL'));  // never leave the server behind
  for (const sig of ['SIGINT', 'SIGTERM']) process.on(sig, () => process.exit(1));  // (also when ctest times out)
  // A fresh profile per run (persistent context: playwright's way to pass --user-data-dir).
  const context = await chromium.launchPersistentContext(path.join(work, 'chromium-profile'), {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: {width: 1280, height: 800},
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync'],
  });
  const results = [];
  async function flow(name, body) {
    const page = await context.newPage();
    const t0 = Date.now();
    try {
      await body(page);
      results.push([name, 'ok', Date.now() - t0]);
    } catch (e) {
      results.push([name, 'FAILED: ' + e.message.split('\n')[0], Date.now() - t0]);
      console.error(e);
    } finally {
      await page.close();
    }
  }
  const base = serve.base;

  await flow('lab participant completes a HIT by mouse', async (page) => {
    await page.goto(base + '/?participant=mouse-1');
    assert.strictEqual(await page.textContent('#landing-question'),
                       'Select the image where the orientation of the virtual object looks most natural to you');
    await page.click('#start');
    // Stimuli show at their native size in a wide window: not stretched to the column (style.css).
    await waitReady(page, 0);
    const sizes = await page.evaluate(() => [...document.querySelectorAll('.choice img')].map((i) => [i.clientWidth, i.naturalWidth]));
    assert.ok(sizes.length === 2 && sizes.every(([shown, native]) => native > 0 && shown === native),
              'images not shown at native size: ' + JSON.stringify(sizes));
    // A window too narrow for both at native size: both shrink, keep their aspect and fit side by side.
    await page.setViewportSize({width: 900, height: 800});
    const narrow = await page.evaluate(() => [...document.querySelectorAll('.choice img')].map((i) => {
      const r = i.getBoundingClientRect();
      return [r.width, r.height, i.naturalWidth, i.naturalHeight, r.right, document.documentElement.clientWidth];
    }));
    assert.ok(narrow.length === 2 && narrow.every(([w, h, nw, nh, right, win]) => w > 0 && w < nw && Math.abs(w / h - nw / nh) < 0.02 && right <= win),
              'images not shrunk to fit a narrow window: ' + JSON.stringify(narrow));
    await page.setViewportSize({width: 1280, height: 800});
    await answer(page, db, 'mouse-1', 0, PAIRS, 'mouse');
    await page.waitForSelector('#end:not([hidden])');
    const code = (await page.textContent('#completion-code')).trim();
    assert.strictEqual(code, sql(db, "SELECT completion_code FROM hits h JOIN participants p ON p.id = h.participant_id WHERE p.external_id = 'mouse-1'"));
    assert.strictEqual(sql(db, "SELECT count(*) FROM answers_export WHERE worker_id = 'mouse-1' AND response_ms > 0"), String(PAIRS));
    // Feedback with markup is stored verbatim and shown as text in the dashboard.
    await page.fill('#feedback', '<img src=x id=injected onerror="window.pwned=1">');
    await page.click('#feedback-send');
    await page.waitForSelector('#feedback-status:text("Thank you.")');
  });

  await flow('keyboard answers with a reload in the middle resume the same HIT', async (page) => {
    await page.goto(base + '/?participant=keys-1');
    await page.click('#start');
    await answer(page, db, 'keys-1', 0, 2, 'keys-fj');
    await waitAcked(db, 'keys-1', 2);
    await page.reload();
    await waitReady(page, 2);  // resumed without the landing page, at the third pair
    const width = await page.$eval('#progress-bar', (e) => e.style.width);
    assert.strictEqual(width, '50%');
    await answer(page, db, 'keys-1', 2, PAIRS, 'keys-arrows');
    await page.waitForSelector('#end:not([hidden])');
    assert.strictEqual(sql(db, "SELECT count(*) FROM hits h JOIN participants p ON p.id = h.participant_id WHERE p.external_id = 'keys-1'"), '1');
    assert.strictEqual(sql(db, "SELECT group_concat(position) FROM (SELECT position FROM answers_export WHERE worker_id = 'keys-1' ORDER BY position)"), '0,1,2,3');
    // Coming back after the end: already done, same code, no new HIT.
    await page.goto(base + '/?participant=keys-1');
    await page.waitForSelector('#end:not([hidden])');
    assert.ok((await page.textContent('#end-message')).includes('already taken part'));
  });

  await flow('MTurk preview, then the accepted HIT posts to turkSubmitTo/mturk/externalSubmit', async (page) => {
    await page.goto(base + '/?assignmentId=ASSIGNMENT_ID_NOT_AVAILABLE&hitId=HIT1&workerId=WPREVIEW');
    await page.waitForSelector('#landing-notice:not([hidden])');
    assert.ok((await page.textContent('#landing-notice')).includes('Preview'));
    assert.strictEqual(await page.isVisible('#start'), false);
    const turk = encodeURIComponent(`http://127.0.0.1:${platform.port}`);
    await page.goto(base + `/?assignmentId=ASSIGN42&hitId=HIT1&workerId=WORKER7&turkSubmitTo=${turk}`);
    await page.click('#start');
    await answer(page, db, 'WORKER7', 0, PAIRS, 'mouse');
    await page.waitForSelector('#mturk-form:not([hidden])');
    const code = (await page.textContent('#completion-code')).trim();
    await Promise.all([page.waitForNavigation(), page.click('#mturk-submit')]);
    const post = platform.hits.find((h) => h.url === '/mturk/externalSubmit');
    assert.ok(post, 'no POST to /mturk/externalSubmit');
    assert.strictEqual(post.method, 'POST');
    const form = new URLSearchParams(post.body);
    assert.strictEqual(form.get('assignmentId'), 'ASSIGN42');
    assert.strictEqual(form.get('completion_code'), code);
  });

  await flow('Prolific participant who passes is redirected with the completion code', async (page) => {
    await page.goto(base + '/?PROLIFIC_PID=PGOOD1&STUDY_ID=S1&SESSION_ID=X1');
    await page.click('#start');
    await answer(page, db, 'PGOOD1', 0, PAIRS, 'keys-fj');
    await page.waitForURL(/\/prolific\/complete\?cc=/, {timeout: 10000});
    assert.ok(page.url().endsWith('/prolific/complete?cc=C0MPLETE'), page.url());
  });

  await flow('Prolific participant who fails a sentinel gets the other code', async (page) => {
    await page.goto(base + '/?PROLIFIC_PID=PBAD1&STUDY_ID=S1&SESSION_ID=X2');
    await page.click('#start');
    await answer(page, db, 'PBAD1', 0, PAIRS, 'mouse', true);
    await page.waitForURL(/\/prolific\/complete\?cc=/, {timeout: 10000});
    assert.ok(page.url().endsWith('/prolific/complete?cc=CHECKFAIL'), page.url());
    assert.strictEqual(sql(db, "SELECT count(*) FROM answers_export WHERE worker_id = 'PBAD1' AND flagged = 1"), String(PAIRS));
  });

  await flow('a missing image shows a clear error instead of starting', async (page) => {
    // Break one image of the next HIT: the loader must stop with the configured message.
    await page.route('**/api/image/**/1/left', (route) => route.fulfill({status: 404, body: 'gone'}));
    await page.goto(base + '/?participant=broken-1');
    await page.click('#start');
    await page.waitForSelector('#loading-error:not([hidden])');
    assert.ok((await page.textContent('#loading-error')).includes('could not be loaded'));
    assert.strictEqual(await page.isVisible('#trial'), false);
  });

  await flow('admin dashboard shows participant text escaped; gallery filters', async (page) => {
    await page.goto(base + '/admin?token=' + TOKEN);
    await page.waitForSelector('#participants-table td');
    assert.strictEqual(await page.$('#injected'), null, 'participant text was parsed as HTML');
    assert.strictEqual(await page.evaluate(() => window.pwned), undefined);
    const cells = await page.$$eval('#participants-table td', (tds) => tds.map((t) => t.textContent));
    assert.ok(cells.includes('<img src=x id=injected onerror="window.pwned=1">'));
    assert.ok((await page.textContent('#overview')).includes('of 30 trial stimuli'));
    await page.goto(base + '/admin/gallery');  // the token stays in the session
    await page.waitForSelector('.gallery-item');
    assert.strictEqual(await page.textContent('#gallery-count'), '36 of 36');
    // Sorted by the frame figure, the cut pairs come first, worst first, with their caption (the
    // synthetic set cuts trials 3, 10, 17 and 24 in the perturbed image: 13, 20, 27, 34 px).
    await page.selectOption('#sort-by', 'object_at_edge');
    const firstIds = await page.$$eval('.gallery-item', (items) => items.slice(0, 4).map((e) => e.textContent));
    ['exp1-00024', 'exp1-00017', 'exp1-00010', 'exp1-00003'].forEach((id, k) => assert.ok(firstIds[k].includes(id), `item ${k} is not ${id}`));
    assert.ok(firstIds[0].includes('cut by the frame (34 px on its border)'), 'no frame caption on the worst pair');
    await page.check('#filter-failing');  // the 4 cut pairs and the 6 sentinels, which have no figures
    assert.strictEqual(await page.textContent('#gallery-count'), '10 of 36');
    await page.uncheck('#filter-failing');
    await page.selectOption('#sort-by', '');
    await page.selectOption('#filter-kind', 'sentinel');
    assert.strictEqual(await page.textContent('#gallery-count'), '6 of 36');
    await page.waitForFunction(() => {
      const img = document.querySelector('.gallery-item img');
      return img && img.complete && img.naturalWidth > 0;
    }, null, {timeout: 5000});  // the token-protected image route served it
    // A narrow window: every image and caption stays inside the window (they wrap and shrink).
    await page.setViewportSize({width: 700, height: 800});
    const overflow = await page.evaluate(() => [...document.querySelectorAll('.gallery-item img, .gallery-item figcaption')]
      .map((e) => e.getBoundingClientRect().right).filter((r) => r > document.documentElement.clientWidth + 0.5));
    assert.deepStrictEqual(overflow, [], 'gallery runs past a 700 px window');
    await page.setViewportSize({width: 1280, height: 800});
    await page.goto(base + '/admin?token=wrong-token');
    await page.waitForSelector('#admin-error:not([hidden])');
    assert.ok((await page.textContent('#admin-error')).includes('wrong admin token'));
  });

  await context.close();
  serve.child.removeAllListeners('exit');
  serve.child.kill('SIGTERM');
  platform.server.close();
  console.log('\nstudy e2e results:');
  for (const [name, status, ms] of results) console.log(`  ${status === 'ok' ? 'PASS' : 'FAIL'}  ${name}  (${ms} ms)${status === 'ok' ? '' : '  ' + status}`);
  const failed = results.filter((r) => r[1] !== 'ok').length;
  fs.rmSync(work, {recursive: true, force: true});
  process.exit(failed ? 1 : 0);
}

main().catch((e) => {
  console.error(e);
  process.exit(1);
});
