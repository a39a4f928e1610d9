// test_dashboard.mjs — the dashboard (GET /) in a real headless browser against a live daemon.
//
//   node tests/browser/test_dashboard.mjs ARCHSIMD TOOLS_DIR OUT_DIR [T_END]
//
// Starts ARCHSIMD on a free port with a temporary database and --token-file, drives Debian's
// Chromium (/usr/bin/chromium, or $ARCHSIM_CHROMIUM) with puppeteer-core (pinned in
// TOOLS_DIR/package.json), and writes screenshots (form.png, job-running.png when the job
// runs long enough, job.png, result.png, lists.png, study.png) to OUT_DIR. T_END (default 2) is run.t_end of the scene the form submits.
//
// Expected outcome (exit 0) when every step holds:
//   1. the page loads without the token; the lists show the API's 401 with its field
//      (Authorization) and message;
//   2. with the token typed in, the lists load ("none yet");
//   3. the form's controls show the defaults and choices GET /v1/fields gives (none is written
//      in the page); it refuses a field that is not a number naming it (params.S) without a request;
//      a value the API refuses (S = 500) shows the API's field (params.S) and message; an
//      unknown key spelt as HTML markup is shown as text (no element is made from it);
//   4. the form submits a tiny scene (fast preset, t_end T_END): the page follows the job to
//      COMPLETE, the result page shows the metrics (beat class, stop reason), the CASA table
//      and the four SVG plots as loaded images — with 1000 samples (run.output_dt = T_END /
//      1000), so that the stored waveform passes 1 MiB and the plots are large replies, two at
//      a time;
//   5. a chain (two steps) and a study (three runs) submitted through the API: the lists show
//      the job, the chain and the study COMPLETE (and the campaigns' runs as jobs); the chain
//      page lists its two steps, the study page its three runs and its work-precision SVG;
//   6. no script error, no failed asset and no Content-Security-Policy violation on the page;
//   7. times are shown in UTC as ISO 8601 to the second: with the browser in a zone that is
//      not UTC (Asia/Kathmandu, +05:45, checked in the page), the job page's created, started
//      and finished and the jobs list's created are the API's timestamps cut to the second
//      ("2026-12-16T23:30:10Z").
// Any step failing exits 1 naming it. Exit 77 (skipped) only when Chromium or puppeteer-core is
// not installed (scripts/install-deps.sh installs both).
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const [archsimd, toolsDir, outDir, tEndArg] = process.argv.slice(2);
if (!archsimd || !toolsDir || !outDir) {
  console.error('usage: test_dashboard.mjs ARCHSIMD TOOLS_DIR OUT_DIR [T_END]');
  process.exit(2);
}
const T_END = tEndArg || '2';
const chromium = process.env.ARCHSIM_CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(chromium)) {
  console.error(`skip: ${chromium} not found (apt-get install chromium; scripts/install-deps.sh)`);
  process.exit(77);
}
let puppeteer;
try {
  puppeteer = createRequire(path.join(path.resolve(toolsDir), 'package.json'))('puppeteer-core');
} catch (e) {
  console.error(`skip: puppeteer-core not installed in ${toolsDir} (scripts/install-node-tools.sh)`);
  process.exit(77);
}

const TOKEN = 'dashboard-test-token-5b8e21';
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'archsim_dashboard.'));
fs.mkdirSync(outDir, { recursive: true });
const tokenFile = path.join(tmp, 'token');
fs.writeFileSync(tokenFile, TOKEN + '\n', { mode: 0o600 });
const portFile = path.join(tmp, 'port');

let failures = 0;
const t0 = Date.now();
function check(ok, what) {
  if (ok) {
    console.log(`ok (${((Date.now() - t0) / 1000).toFixed(1)} s): ${what}`);
  } else {
    console.error(`FAIL: ${what}`);
    ++failures;
  }
  return ok;
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// How long a check waits for the page (every wait polls a state and returns as soon as it holds;
// the suite runs this under ASan on loaded machines too, so the bounds only catch a hang), and
// for a run to COMPLETE.
const WAIT_MS = 30000;
const RUN_WAIT_MS = 120000;

async function startDaemon() {
  const log = fs.openSync(path.join(tmp, 'archsimd.log'), 'w');
  const child = spawn(archsimd, ['--listen', '127.0.0.1:0', '--db', path.join(tmp, 't.db'),
                                 '--port-file', portFile, '--token-file', tokenFile,
                                 '--workers', '1', '--http-threads', '4'],
                      { stdio: ['ignore', log, log],
                        env: Object.assign({}, process.env, { OPENBLAS_NUM_THREADS: '1' }) });
  for (let i = 0; i < 600; ++i) { // 60 s
    if (fs.existsSync(portFile)) {
      const port = Number(fs.readFileSync(portFile, 'utf8').trim());
      if (port > 0) return { child, base: `http://127.0.0.1:${port}` };
    }
    if (child.exitCode !== null) break;
    await sleep(100);
  }
  throw new Error('archsimd did not start: ' + fs.readFileSync(path.join(tmp, 'archsimd.log')));
}

async function text(page, selector) {
  return page.$eval(selector, (e) => e.textContent.trim()).catch(() => null);
}

/* Wait until fn() (in the page) is truthy; false after timeout_ms. */
async function until(page, fn, timeoutMs, ...args) {
  try {
    await page.waitForFunction(fn, { timeout: timeoutMs, polling: 100 }, ...args);
    return true;
  } catch (e) {
    return false;
  }
}

async function main() {
  const { child, base } = await startDaemon();
  const browser = await puppeteer.launch({
    executablePath: chromium,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--no-first-run'],
  });
  try {
    const page = await browser.newPage();
    await page.emulateTimezone('Asia/Kathmandu'); /* +05:45: a local rendering cannot pass */
    await page.setViewport({ width: 1280, height: 900 });
    const problems = [];
    page.on('pageerror', (e) => problems.push('script error: ' + e.message));
    page.on('console', (m) => {
      if (m.type() === 'error' && !/status of 40[014]|Failed to load resource/.test(m.text()))
        problems.push('console error: ' + m.text());
      if (/Content.Security.Policy/i.test(m.text())) problems.push('CSP: ' + m.text());
    });
    page.on('requestfailed', (r) => problems.push('request failed: ' + r.url()));
    page.on('response', (r) => {
      if (!new URL(r.url()).pathname.startsWith('/v1/') && r.status() >= 400)
        problems.push(`asset ${r.url()}: ${r.status()}`);
    });
    await page.evaluateOnNewDocument(() => {
      document.addEventListener('securitypolicyviolation', (e) => {
        console.error('Content-Security-Policy violation: ' + e.violatedDirective + ' ' +
                      e.blockedURI);
      });
    });

    // 1. The page without the token.
    const resp = await page.goto(base + '/', { waitUntil: 'load' });
    check(resp.status() === 200, 'GET / is 200');
    check((resp.headers()['content-type'] || '').startsWith('text/html'), 'GET / is text/html');
    check(/script-src 'self'/.test(resp.headers()['content-security-policy'] || ''),
          'GET / carries a Content-Security-Policy');
    check(await until(page, () => {
      const e = document.querySelector('#list-jobs .error-field');
      return e && e.textContent === 'Authorization';
    }, WAIT_MS), 'without the token the job list shows the 401 naming Authorization');
    check(/bearer token/.test(await text(page, '#list-jobs .error-message') || ''),
          'the 401 message is shown');

    // 2. The token.
    await page.type('#token', TOKEN);
    await page.click('#token-save');
    check(await until(page, () => {
      const b = document.querySelector('#list-jobs .list-body');
      return b && /none yet/.test(b.textContent);
    }, WAIT_MS), 'with the token the job list loads (none yet)');
    check(await until(page, () => /model \d+/.test(document.querySelector('#daemon-info')
                                                           .textContent), WAIT_MS),
          'the header shows the daemon and model version');

    // 3. The form and its errors.
    await page.click('#nav-submit');
    await page.waitForSelector('#scene-form', { visible: true });
    // The form's defaults and choices are the field table's (GET /v1/fields), none the page's.
    check(await until(page, () => document.querySelector('#f-head').options.length > 0,
                      WAIT_MS) &&
          await page.evaluate(async (tok) => {
            const r = await fetch('/v1/fields', { headers: { Authorization: 'Bearer ' + tok } });
            const by = new Map((await r.json()).fields.map((f) => [f.path, f]));
            let n = 0;
            for (const c of document.querySelectorAll('#scene-form [name]')) {
              const f = by.get(c.name);
              if (!f) continue;
              ++n;
              if (c.tagName === 'SELECT') {
                if (c.value !== f.default ||
                    [...c.options].map((o) => o.value).join() !== f.values.join()) return false;
              } else if (c.type === 'checkbox') {
                if (c.checked !== f.default) return false;
              } else if (c.placeholder !== String(f.default) || c.value !== '') {
                return false;
              }
            }
            return n >= 13;
          }, TOKEN), 'the form shows the defaults and choices of GET /v1/fields');
    const setField = async (sel, value) => {
      await page.$eval(sel, (e, v) => { e.value = v; }, value);
    };
    await setField('#f-S', 'abc');
    await page.click('#submit-scene');
    check(await until(page, () => !document.querySelector('#banner').hidden, WAIT_MS) &&
          await text(page, '#banner-field') === 'params.S' &&
          /must be a number/.test(await text(page, '#banner-message') || ''),
          'a field that is not a number is refused naming params.S');
    await setField('#f-S', '500');
    await page.click('#submit-scene');
    check(await until(page, () => /400/.test(document.querySelector('#banner-title').textContent),
                      WAIT_MS) && await text(page, '#banner-field') === 'params.S',
          'S = 500: the API\'s 400 is shown with field params.S');
    console.log('  banner: ' + await text(page, '#banner'));
    await setField('#f-S', '18');
    await setField('#f-extra', '{"params": {"<img src=x id=injected>": 1}}');
    await page.click('#submit-scene');
    check(await until(page, () => /400/.test(document.querySelector('#banner-title').textContent) &&
                                  /<img/.test(document.querySelector('#banner').textContent),
                      WAIT_MS), 'markup in an error message is shown as text');
    check(await page.$('#injected') === null && await page.$('#banner img') === null,
          'no element is made from markup in an error message');
    // 1000 samples (output_dt = t_end / 1000): the stored waveform passes 1 MiB, so its plots
    // are large replies (docs/service.md), of which the daemon serves two at a time
    // (--http-threads 4) and answers more with 503 and Retry-After: the page must still show
    // all four.
    await setField('#f-extra', JSON.stringify({ run: { output_dt: Number(T_END) / 1000 } }));
    await page.select('#f-accuracy', 'fast');
    await setField('#f-t_end', T_END);
    await page.screenshot({ path: path.join(outDir, 'form.png'), fullPage: true });

    // 4. Submit, follow, result.
    await page.click('#submit-scene');
    check(await until(page, () => /^#\/jobs\/\d+$/.test(location.hash), WAIT_MS),
          'the submit goes to the job page');
    // A picture of the job while it runs, when it runs long enough to be seen (not a check).
    if (await until(page, () => {
      const s = document.querySelector('#job-state [data-state]');
      const p = document.querySelector('#job-body progress');
      return s && s.dataset.state === 'RUNNING' && p && p.value > 0;
    }, 5000))
      await page.screenshot({ path: path.join(outDir, 'job-running.png'), fullPage: true });
    const done = await until(page, () => {
      const s = document.querySelector('#job-state [data-state]');
      return s && !['QUEUED', 'RUNNING'].includes(s.dataset.state);
    }, RUN_WAIT_MS);
    const state = await page.$eval('#job-state [data-state]', (e) => e.dataset.state)
                              .catch(() => null);
    check(done && state === 'COMPLETE', `the job page follows the job to COMPLETE (${state})`);
    await page.screenshot({ path: path.join(outDir, 'job.png'), fullPage: true });
    // 7. Times in UTC, ISO 8601, whatever the browser's zone.
    const jobId = await page.evaluate(() => location.hash.split('/').pop());
    const apiJob = await (await fetch(`${base}/v1/jobs/${jobId}`,
                                      { headers: { Authorization: 'Bearer ' + TOKEN } })).json();
    const iso = (t) => new Date(t).toISOString().replace(/\.\d{3}Z$/, 'Z');
    const shown = await page.$$eval('#job-body table.kv tr', (rows) => Object.fromEntries(
      rows.map((r) => [r.querySelector('th').textContent, r.querySelector('td').textContent])));
    for (const f of ['created', 'started', 'finished'])
      check(apiJob[f] && shown[f] === iso(apiJob[f]),
            `the job page shows ${f} in UTC, ISO 8601 (${shown[f]}; the API says ${apiJob[f]})`);
    check(await page.evaluate(() => new Date(2026, 0, 1, 12).getTimezoneOffset()) === -345,
          'the browser runs in Asia/Kathmandu (else the check above proves nothing)');
    // Links are clicked inside the page (query and click in one step): the views re-render
    // on every refresh, so a handle taken a moment before could be a replaced node.
    const clickIn = (sel) => page.$eval(sel, (a) => { a.click(); return true; })
                                 .catch(() => false);
    if (check(await clickIn('#job-result'), 'the job page links its result')) {
      check(await until(page, () => /^#\/results\/[0-9a-f]{64}$/.test(location.hash), WAIT_MS),
            'the link opens the result page');
      check(await until(page, () => document.querySelector('#metrics [data-metric=beat_class]'),
                        WAIT_MS), 'the result page shows the metrics');
      const stop = await text(page, '#metrics [data-metric=stop_reason]');
      check(stop === 't_end' || stop === 'periodic' || stop === 'no_beat',
            `the stop reason is shown (${stop})`);
      check(await page.$('#casa [data-metric=motility]') !== null,
            'the result page shows the CASA table');
      check(await until(page, () => {
        const names = ['waveform', 'track', 'limit_cycle', 'kymograph'];
        return names.every((n) => {
          const img = document.querySelector(`img[data-plot=${n}]`);
          return img && img.complete && img.naturalWidth > 0 && img.src.startsWith('blob:');
        });
      }, WAIT_MS), 'the four SVG plots are shown as loaded images');
      const plotErrors = await page.$$eval('figure.plot .error', (e) => e.map((x) => x.textContent));
      check(plotErrors.length === 0, 'no plot shows an error' +
            (plotErrors.length ? ': ' + plotErrors.join('; ') : ''));
      await page.screenshot({ path: path.join(outDir, 'result.png'), fullPage: true });
    }
    // A chain and a study submitted through the API: listed with their progress, and their
    // pages (the generic campaign view) show their members and, for the study, its SVG.
    const post = async (p, body) => {
      const r = await fetch(base + p, { method: 'POST', body: JSON.stringify(body),
                                        headers: { 'Content-Type': 'application/json',
                                                   Authorization: 'Bearer ' + TOKEN } });
      return r.status;
    };
    const tiny = { numerics: { Q: 20, head_nf: 2, head_nq: 4 } };
    check(await post('/v1/chains', { scene: Object.assign({ run: { t_end: 1 } }, tiny),
                                     steps: [{ 'params.kappa_c': 1.5 },
                                             { 'params.kappa_c': 2 }] }) === 202,
          'a chain is submitted (202)');
    check(await post('/v1/studies', { scene: tiny, t_end: 0.5,
                                      ladders: { Q: [20, 40], head: [{ head_nf: 2, head_nq: 4 }],
                                                 eps: [], rtol: [] },
                                      reference: { Q: 40, head_nf: 2, head_nq: 4,
                                                   rtol: 1e-4 } }) === 202,
          'a study is submitted (202)');
    await page.click('#nav-lists');
    check(await until(page, () => {
      const ok = (id) => {
        const rows = document.querySelectorAll('#list-' + id + ' tbody tr [data-state]');
        return rows.length > 0 && [...rows].every((s) => s.dataset.state === 'COMPLETE');
      };
      return ok('jobs') && ok('chains') && ok('studies');
    }, RUN_WAIT_MS), 'the lists show the job, the chain and the study COMPLETE');
    check(await page.$$eval('#list-jobs tbody tr', (r) => r.length) >= 6,
          'the job list shows the chain\'s and the study\'s runs as jobs');
    await page.screenshot({ path: path.join(outDir, 'lists.png'), fullPage: true });
    const listed = await page.$eval(`#list-jobs tbody tr[data-id="${jobId}"]`,
                                    (r) => r.children[4].textContent).catch(() => null);
    check(listed === iso(apiJob.created),
          `the jobs list shows created in UTC, ISO 8601 (${listed}; the API says ${apiJob.created})`);
    check(await clickIn('#list-chains tbody tr a'), 'the chain list links the chain');
    check(await until(page, () => document.querySelectorAll('#members tbody tr').length === 2 &&
                                  /Chain #1/.test(document.querySelector('#campaign-title')
                                                          .textContent), WAIT_MS),
          'the chain page lists its two steps');
    await page.goto(base + '/#/studies/1', { waitUntil: 'load' });
    check(await until(page, () => {
      const img = document.querySelector('img[data-plot=work_precision_svg]');
      return img && img.complete && img.naturalWidth > 0 &&
             document.querySelectorAll('#members tbody tr').length === 3;
    }, WAIT_MS), 'the study page lists its three runs and shows its work-precision SVG');
    await page.screenshot({ path: path.join(outDir, 'study.png'), fullPage: true });

    // 5. Nothing went wrong on the page.
    check(problems.length === 0, 'no script error, failed request or CSP violation' +
          (problems.length ? ': ' + problems.join('; ') : ''));
  } finally {
    await browser.close();
    child.kill('SIGTERM');
    await new Promise((r) => (child.exitCode !== null ? r() : child.on('exit', r)));
    fs.rmSync(tmp, { recursive: true, force: true });
  }
}

main().then(() => {
  console.log(failures ? `${failures} check(s) failed` : 'all checks passed');
  console.log(`screenshots in ${outDir}`);
  process.exit(failures ? 1 : 0);
}, (e) => {
  console.error('FAIL: ' + (e && e.stack ? e.stack : e));
  process.exit(1);
});
