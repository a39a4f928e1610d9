/*
 * dashboard.js — the archsimd dashboard (docs/dashboard.md). Plain JS, no framework, nothing
 * from another origin. Everything shown comes from the /v1 JSON endpoints through fetch() and
 * is put into the page as text (textContent, createElement): no value from the API is ever
 * parsed as HTML. Plots are fetched with the token and shown as blob: images.
 *
 * Views (the URL fragment): #/ the lists, #/submit the scene form, #/jobs/ID one job,
 * #/results/KEY one result, #/COLLECTION/ID one study, chain or sweep.
 */
'use strict';

(function () {
  const POLL_MS = 2000;
  const LIST_SHOWN = 50; /* newest items per list */
  const TOKEN_KEY = 'archsim-token';
  const PLOTS = ['waveform', 'track', 'limit_cycle', 'kymograph'];
  const ACTIVE = new Set(['QUEUED', 'RUNNING']);
  const RETRIES = 5; /* of a GET answered 503 with Retry-After */

  /* The collections the lists show, newest first. A new campaign type of the API (a
   * collection with id, state, created and a progress object of X_total and X_done (or done)
   * counts) is one more entry here; its detail page (#/NAME/ID) is the generic campaign view, which shows its
   * members (the array named by `members`) and the SVG files among its links. */
  const LISTS = [
    { name: 'jobs', title: 'Jobs', path: '/v1/jobs', detail: '#/jobs/' },
    { name: 'sweeps', title: 'Sweeps', one: 'Sweep', path: '/v1/sweeps', detail: '#/sweeps/',
      members: 'points', optional: true },
    { name: 'chains', title: 'Chains', one: 'Chain', path: '/v1/chains', detail: '#/chains/',
      members: 'steps' },
    { name: 'studies', title: 'Accuracy studies', one: 'Accuracy study', path: '/v1/studies',
      detail: '#/studies/', members: 'runs' },
  ];

  const $ = (id) => document.getElementById(id);

  /* An element with attributes and children; strings become text nodes. */
  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === undefined || v === null || v === false) continue;
      if (k === 'class') e.className = v;
      else if (k === 'text') e.textContent = String(v);
      else e.setAttribute(k, String(v));
    }
    for (const c of children) {
      if (c === undefined || c === null) continue;
      e.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
    return e;
  }

  function clear(node) {
    while (node.firstChild) node.removeChild(node.firstChild);
    return node;
  }

  const isKey = (s) => typeof s === 'string' && /^[0-9a-f]{64}$/.test(s);
  const isId = (v) => Number.isSafeInteger(v) && v > 0;

  function fmtNum(v, digits) {
    if (v === null || v === undefined) return '—';
    if (typeof v === 'boolean') return v ? 'yes' : 'no';
    if (typeof v !== 'number') return String(v);
    if (Number.isInteger(v)) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(digits || 4);
    return v.toPrecision(digits || 5).replace(/(\.\d*?)0+$/, '$1').replace(/\.$/, '');
  }

  // Times in UTC, ISO 8601 to the second ("2026-12-16T23:30:10Z"), whatever the browser's
  // zone and locale: the same text the API and the daemon's log use, for every viewer.
  function fmtTime(s) {
    if (!s) return '—';
    const d = new Date(s);
    return isNaN(d) ? String(s) : d.toISOString().replace(/\.\d{3}Z$/, 'Z');
  }

  function stateBadge(state) {
    const s = typeof state === 'string' ? state : 'UNKNOWN';
    return el('span', { class: 'state state-' + s.toLowerCase().replace(/[^a-z_]/g, ''),
                        'data-state': s }, s);
  }

  /* ---------------------------------------------------------------------------------------
   * The API: every call carries the token; a non-2xx answer becomes an ApiError with the
   * error body's code, field and message.
   * ------------------------------------------------------------------------------------- */
  class ApiError extends Error {
    constructor(status, code, field, message) {
      super(message);
      this.status = status;
      this.code = code;
      this.field = field;
    }
  }

  function token() {
    return sessionStorage.getItem(TOKEN_KEY) || '';
  }

  async function api(path, opts) {
    const o = Object.assign({ method: 'GET' }, opts || {});
    const headers = Object.assign({}, o.headers || {});
    const t = token();
    if (t) headers.Authorization = 'Bearer ' + t;
    let resp;
    for (let attempt = 0;; ++attempt) {
      try {
        resp = await fetch(path, { method: o.method, headers, body: o.body, cache: 'no-store' });
      } catch (e) {
        throw new ApiError(0, 'network', null, 'the daemon did not answer (' + e.message + ')');
      }
      /* A GET the daemon asks to retry (503 with Retry-After: the large-reply budget, a busy
       * database) is retried a few times after the time it names. */
      const after = Number(resp.headers.get('Retry-After'));
      if (resp.status !== 503 || o.method !== 'GET' || !(after > 0) || attempt >= RETRIES) break;
      await new Promise((r) => setTimeout(r, 1000 * Math.min(after, 10)));
    }
    if (resp.ok) return o.raw ? resp : { status: resp.status, json: await resp.json() };
    let code = 'http_' + resp.status, field = null, message = resp.statusText || 'error';
    try {
      const j = await resp.json();
      if (j && j.error) {
        code = j.error.code || code;
        field = j.error.field === undefined ? null : j.error.field;
        message = j.error.message || message;
      }
    } catch (e) {
      /* not the error shape: keep the status line */
    }
    throw new ApiError(resp.status, code, field, message);
  }

  /* An error as a line of text nodes: "401 unauthorized — field Authorization: message". */
  function errorNode(err) {
    const wrap = el('div', { class: 'error', role: 'alert' });
    if (err instanceof ApiError) {
      wrap.append(el('strong', {}, (err.status ? err.status + ' ' : '') + err.code));
      if (err.field !== null && err.field !== undefined)
        wrap.append(' — field ', el('code', { class: 'error-field' }, err.field), ':');
      wrap.append(' ', el('span', { class: 'error-message' }, err.message));
      if (err.status === 401)
        wrap.append(el('div', { class: 'hint' },
                       'This daemon runs with --token-file: enter its token at the top.'));
    } else {
      wrap.append(el('strong', {}, 'error'), ' ', String(err && err.message ? err.message : err));
    }
    return wrap;
  }

  function banner(err) {
    const b = $('banner');
    if (!err) {
      b.hidden = true;
      return;
    }
    $('banner-title').textContent =
      err instanceof ApiError ? (err.status ? err.status + ' ' : '') + err.code : 'error';
    const hasField = err instanceof ApiError && err.field !== null && err.field !== undefined;
    $('banner-field-wrap').hidden = !hasField;
    $('banner-field').textContent = hasField ? err.field : '';
    $('banner-message').textContent = err.message || String(err);
    b.hidden = false;
  }

  /* ---------------------------------------------------------------------------------------
   * Polling: the current view registers one refresh; a new view ends the old one.
   * ------------------------------------------------------------------------------------- */
  let generation = 0;
  function poll(fn) {
    const g = generation;
    const tick = async () => {
      if (g !== generation) return;
      let again = true;
      try {
        again = (await fn()) !== false;
      } catch (e) {
        again = true; /* fn shows its own errors */
      }
      if (again && g === generation) setTimeout(tick, POLL_MS);
    };
    tick();
  }

  /* ---------------------------------------------------------------------------------------
   * Lists: the newest LIST_SHOWN items. The API pages in id order from a cursor (the last id
   * of the page before), so the first visit walks to the end once; later polls start
   * LIST_SHOWN ids before the largest id seen.
   * ------------------------------------------------------------------------------------- */
  const lastId = {};

  async function fetchNewest(list) {
    let cursor = lastId[list.name] ? Math.max(0, lastId[list.name] - LIST_SHOWN) : 0;
    let items = [];
    for (let pages = 0; pages < 1000; ++pages) {
      const q = '?limit=1000' + (cursor > 0 ? '&cursor=' + cursor : '');
      const r = await api(list.path + q);
      const page = r.json[list.name] || [];
      items = items.concat(page);
      if (items.length > 4 * LIST_SHOWN) items = items.slice(-LIST_SHOWN);
      if (!r.json.next_cursor) break;
      cursor = Number(r.json.next_cursor);
    }
    items = items.slice(-LIST_SHOWN).reverse();
    if (items.length && isId(items[0].id)) lastId[list.name] = items[0].id;
    return items;
  }

  /* Progress of an item: a job's fraction, or a campaign's X_done / X_total. */
  function progressOf(item) {
    const p = item.progress;
    if (item.state === 'COMPLETE') return { value: 1, label: 'done' };
    if (!p || typeof p !== 'object') return null;
    if (typeof p.fraction === 'number') {
      let label = (100 * p.fraction).toFixed(0) + ' %';
      if (typeof p.t === 'number' && typeof p.t_end === 'number')
        label += ' · t ' + fmtNum(p.t, 3) + ' / ' + fmtNum(p.t_end, 3);
      if (typeof p.beats === 'number')
        label += ' · ' + p.beats + (p.beats === 1 ? ' beat' : ' beats');
      return { value: Math.min(1, Math.max(0, p.fraction)), label };
    }
    for (const k of Object.keys(p)) {
      const m = /^(.*)_total$/.exec(k);
      if (!m) continue;
      const done = typeof p[m[1] + '_done'] === 'number' ? p[m[1] + '_done'] : p.done;
      if (typeof p[k] === 'number' && typeof done === 'number') {
        const total = p[k];
        return { value: total > 0 ? done / total : 0, label: done + ' / ' + total + ' ' + m[1] };
      }
    }
    return null;
  }

  function progressNode(item) {
    const pr = progressOf(item);
    if (!pr) return el('span', { class: 'muted' }, '—');
    const bar = el('progress', { max: '1' });
    bar.value = pr.value;
    return el('span', { class: 'progress' }, bar, ' ', pr.label);
  }

  function describe(list, item) {
    if (list.name === 'jobs') return isKey(item.key) ? item.key.slice(0, 12) + '…' : '';
    if (list.name === 'chains' && item.failed_step)
      return 'failed at step ' + item.failed_step.index + ' (' + item.failed_step.label + ')';
    return isKey(item.key) ? item.key.slice(0, 12) + '…' : '';
  }

  function listTable(list, items) {
    const tbody = el('tbody');
    for (const it of items) {
      const id = isId(it.id) ? it.id : null;
      const link = id ? el('a', { href: list.detail + id }, '#' + id) : '?';
      const extra = [];
      if (list.name === 'jobs' && (it.state === 'COMPLETE' || it.state === 'NUMERICAL_ERROR') &&
          isKey(it.key))
        extra.push(el('a', { href: '#/results/' + it.key }, 'result'));
      if (it.error && it.error.code) extra.push(el('span', { class: 'muted' }, it.error.code));
      tbody.append(el('tr', { 'data-id': id },
                      el('td', {}, link), el('td', {}, stateBadge(it.state)),
                      el('td', {}, progressNode(it)), el('td', {}, describe(list, it)),
                      el('td', {}, fmtTime(it.created)), el('td', {}, ...extra)));
    }
    return el('table', { class: 'list' },
              el('thead', {}, el('tr', {}, el('th', {}, 'id'), el('th', {}, 'state'),
                                 el('th', {}, 'progress'), el('th', {}, 'key'),
                                 el('th', {}, 'created (UTC)'), el('th', {}, ''))),
              tbody);
  }

  function showLists() {
    const root = clear($('lists'));
    const boxes = {};
    for (const list of LISTS) {
      const body = el('div', { class: 'list-body' }, el('span', { class: 'muted' }, 'loading…'));
      const sec = el('section', { class: 'list-section', id: 'list-' + list.name },
                     el('h2', {}, list.title), body);
      if (list.optional) sec.hidden = true; /* shown once the daemon answers */
      boxes[list.name] = { sec, body };
      root.append(sec);
    }
    poll(async () => {
      await Promise.all(LISTS.map(async (list) => {
        const box = boxes[list.name];
        try {
          const items = await fetchNewest(list);
          list.seen = true;
          box.sec.hidden = false;
          clear(box.body).append(items.length ? listTable(list, items)
                                              : el('p', { class: 'muted' }, 'none yet'));
        } catch (e) {
          if (list.optional && !list.seen) {
            box.sec.hidden = true; /* not (yet) known to this daemon: 404, or 401 before it */
            return;
          }
          box.sec.hidden = false;
          clear(box.body).append(errorNode(e));
        }
      }));
    });
  }

  /* ---------------------------------------------------------------------------------------
   * The scene form.
   * ------------------------------------------------------------------------------------- */
  function setPath(obj, path, value) {
    const parts = path.split('.');
    let o = obj;
    for (let i = 0; i < parts.length - 1; ++i) {
      if (typeof o[parts[i]] !== 'object' || o[parts[i]] === null) o[parts[i]] = {};
      o = o[parts[i]];
    }
    o[parts[parts.length - 1]] = value;
  }

  function merge(into, from) {
    for (const [k, v] of Object.entries(from)) {
      if (v && typeof v === 'object' && !Array.isArray(v) && into[k] && typeof into[k] === 'object')
        merge(into[k], v);
      else into[k] = v;
    }
    return into;
  }

  /* The form from GET /v1/fields, the engine's field table, once: each named control gets its
   * field's default (the placeholder of a number, the selected option of an enum, the state of
   * a checkbox), its choices and, as its title, its meaning, range and unit. The page itself
   * holds no scene value. */
  let formFill = null; /* the one fill, in flight or done */
  function rangeText(f) {
    if (f.type === 'enum') return f.values.join(', ');
    if (f.type === 'bool') return 'true, false';
    return (f.min_open ? '(' : '[') + f.min + ', ' + f.max + ']';
  }
  function fillForm() {
    if (!formFill) formFill = fillFormOnce().catch((e) => {
      formFill = null; /* tried again on the next visit or submit */
      throw e;
    });
    return formFill;
  }
  async function fillFormOnce() {
    const fields = (await api('/v1/fields')).json.fields;
    const byPath = new Map(fields.map((f) => [f.path, f]));
    for (const input of $('scene-form').querySelectorAll('input[name], select[name]')) {
      const f = byPath.get(input.name);
      if (!f) continue;
      input.title = f.doc + ' Default ' + f.default + '; ' + rangeText(f) +
                    (f.unit ? ' (' + f.unit + ')' : '') + '.';
      if (input.tagName === 'SELECT') {
        clear(input);
        for (const v of f.values) input.append(el('option', { value: v }, v));
        input.value = f.default;
      } else if (input.type === 'checkbox') {
        input.checked = f.default === true;
      } else {
        input.placeholder = String(f.default);
      }
    }
  }

  /* The scene from the form; a field that is not a number throws naming its path. */
  function sceneFromForm(form) {
    const scene = {};
    for (const input of form.querySelectorAll('input[name], select[name]')) {
      const name = input.name;
      if (input.type === 'checkbox') {
        setPath(scene, name, input.checked);
      } else if (input.tagName === 'SELECT') {
        setPath(scene, name, input.value);
      } else {
        const text = input.value.trim();
        if (text === '') continue; /* the default */
        if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(text) || !isFinite(Number(text)))
          throw new ApiError(0, 'form', name, 'must be a number (got "' + text + '")');
        setPath(scene, name, Number(text));
      }
    }
    const extra = form.querySelector('[name=extra]').value.trim();
    if (extra) {
      let x;
      try {
        x = JSON.parse(extra);
      } catch (e) {
        throw new ApiError(0, 'form', 'extra', 'is not JSON: ' + e.message);
      }
      if (!x || typeof x !== 'object' || Array.isArray(x))
        throw new ApiError(0, 'form', 'extra', 'must be a JSON object of scene sections');
      merge(scene, x);
    }
    return scene;
  }

  async function onSubmitScene(ev) {
    ev.preventDefault();
    const status = $('submit-status');
    banner(null);
    let scene;
    try {
      await fillForm(); /* the form holds no value of its own before it */
      scene = sceneFromForm(ev.target);
    } catch (e) {
      banner(e);
      return;
    }
    status.textContent = 'submitting…';
    $('submit-scene').disabled = true;
    try {
      const r = await api('/v1/jobs', { method: 'POST', body: JSON.stringify(scene),
                                        headers: { 'Content-Type': 'application/json' } });
      const j = r.json;
      status.textContent = '';
      if (j.cached && isKey(j.key)) {
        notice = 'cached: this scene is already in the cache';
        location.hash = '#/results/' + j.key;
      } else if (isId(j.id)) {
        notice = j.deduplicated ? 'deduplicated: the same scene was already queued or running'
                                : 'submitted';
        location.hash = '#/jobs/' + j.id;
      }
    } catch (e) {
      status.textContent = '';
      banner(e);
    } finally {
      $('submit-scene').disabled = false;
    }
  }

  /* A one-shot note for the next view (cached, deduplicated). */
  let notice = '';
  function takeNotice(root) {
    if (notice) root.append(el('p', { class: 'notice' }, notice));
    notice = '';
  }

  /* ---------------------------------------------------------------------------------------
   * One job, followed until it ends.
   * ------------------------------------------------------------------------------------- */
  function kv(rows) {
    const t = el('table', { class: 'kv' });
    for (const [k, v, id] of rows)
      t.append(el('tr', {}, el('th', {}, k), el('td', id ? { id } : {}, v)));
    return t;
  }

  function showJob(id) {
    $('job-title').textContent = 'Job #' + id;
    const body = clear($('job-body'));
    takeNotice(body);
    const box = el('div');
    body.append(box);
    poll(async () => {
      let j;
      try {
        j = (await api('/v1/jobs/' + id)).json;
      } catch (e) {
        clear(box).append(errorNode(e));
        return !(e instanceof ApiError && e.status === 404);
      }
      const p = j.progress || {};
      const rows = [
        ['state', stateBadge(j.state), 'job-state'],
        ['progress', progressNode(j)],
        ['key', isKey(j.key) ? el('code', {}, j.key) : '—'],
        ['steps', fmtNum(p.steps)],
        ['wall (s)', fmtNum(p.wall, 3)],
        ['periodicity residual', fmtNum(p.residual)],
        ['attempts', fmtNum(j.attempts)],
        ['created', fmtTime(j.created)],
        ['started', fmtTime(j.started)],
        ['finished', fmtTime(j.finished)],
      ];
      if (j.error)
        rows.push(['error', el('span', { class: 'error' }, j.error.code || '',
                               j.error.field ? ' (' + j.error.field + ')' : '',
                               j.error.message ? ': ' + j.error.message : '')]);
      clear(box).append(kv(rows));
      const actions = el('p', { class: 'actions' });
      if ((j.state === 'COMPLETE' || j.state === 'NUMERICAL_ERROR') && isKey(j.key))
        actions.append(el('a', { href: '#/results/' + j.key, id: 'job-result', class: 'button' },
                          j.state === 'COMPLETE' ? 'View the result' : 'View the partial result'));
      if (ACTIVE.has(j.state)) {
        const b = el('button', { type: 'button', id: 'job-cancel' }, 'Cancel');
        b.addEventListener('click', async () => {
          try {
            await api('/v1/jobs/' + id + ':cancel', { method: 'POST' });
          } catch (e) {
            banner(e);
          }
        });
        actions.append(b);
      }
      box.append(actions);
      return ACTIVE.has(j.state);
    });
  }

  /* ---------------------------------------------------------------------------------------
   * One result: metrics, CASA and the plots.
   * ------------------------------------------------------------------------------------- */
  const METRICS = [
    ['beat_class', 'beat class'], ['beating', 'beating'], ['period', 'period (τd)'],
    ['frequency', 'frequency (1/τd)'], ['vsl_per_beat', 'VSL per beat (L)'],
    ['vap_per_beat', 'VAP per beat (L)'], ['yaw', 'yaw (rad)'],
    ['lateral_amplitude', 'lateral amplitude (L)'], ['amplitude', 'amplitude (rad)'],
    ['wavenumber', 'wavenumber'], ['beats_simulated', 'beats simulated'],
    ['beats_averaged', 'beats averaged'], ['periodicity_residual', 'periodicity residual (rad)'],
    ['period_change', 'period change'], ['stop_reason', 'stop reason'],
    ['t_begin', 'window start (τd)'], ['t_end', 'window end (τd)'],
  ];
  const CASA = [
    ['motility', 'WHO motility'], ['vcl_um_s', 'VCL (µm/s)'], ['vap_um_s', 'VAP (µm/s)'],
    ['vsl_um_s', 'VSL (µm/s)'], ['lin', 'LIN'], ['str', 'STR'], ['wob', 'WOB'],
    ['alh_um', 'ALH (µm)'], ['bcf_hz', 'BCF (Hz)'], ['beat_frequency_hz', 'beat frequency (Hz)'],
    ['vcl', 'VCL per beat (L)'], ['vap', 'VAP per beat (L)'], ['vsl', 'VSL per beat (L)'],
    ['alh', 'ALH (L)'], ['bcf', 'BCF per beat'], ['points', 'track points'],
  ];

  function metricsTable(obj, spec, id) {
    const t = el('table', { class: 'kv', id });
    for (const [k, label] of spec)
      if (k in obj) t.append(el('tr', {}, el('th', {}, label),
                                el('td', { 'data-metric': k }, fmtNum(obj[k]))));
    return t;
  }

  /* An SVG the API serves, fetched with the token, shown as an <img> of a blob: URL (an SVG
   * in an <img> runs no script). */
  const blobUrls = [];
  let plotQueue = Promise.resolve(); /* one plot at a time: each can be a large reply */
  function plotFigure(path, caption) {
    const fig = el('figure', { class: 'plot' }, el('figcaption', {}, caption),
                   el('span', { class: 'muted' }, 'loading…'));
    plotQueue = plotQueue.then(async () => {
      try {
        const resp = await api(path, { raw: true });
        const type = resp.headers.get('Content-Type') || '';
        if (!type.startsWith('image/svg+xml')) throw new Error('not an SVG: ' + type);
        const url = URL.createObjectURL(await resp.blob());
        blobUrls.push(url);
        const img = el('img', { alt: caption, src: url, 'data-plot': caption });
        fig.replaceChild(img, fig.lastChild);
      } catch (e) {
        fig.replaceChild(errorNode(e), fig.lastChild);
      }
    });
    return fig;
  }

  async function showResult(key) {
    $('result-title').textContent = 'Result ' + key.slice(0, 12) + '…';
    const body = clear($('result-body'));
    takeNotice(body);
    let r;
    try {
      r = (await api('/v1/results/' + key)).json;
    } catch (e) {
      body.append(errorNode(e));
      return;
    }
    const sc = r.scene || {};
    const p = r.params || {};
    const eff = sc.effects || {};
    const num = sc.numerics || {};
    body.append(kv([
      ['status', stateBadge(r.status === 'ok' ? 'COMPLETE' : r.status), 'result-status'],
      ['key', el('code', {}, key)],
      ['𝓢, ρ, M, κc', [p.S, p.rho, p.M, p.kappa_c].map((v) => fmtNum(v)).join(', ')],
      ['effects', Object.entries(eff).map(([k, v]) => k + ' ' + v).join(', ')],
      ['numerics', 'accuracy ' + (num.accuracy || '?') + ', Q ' + fmtNum(num.Q) +
                   ', head ' + fmtNum(num.head_nf) + ':' + fmtNum(num.head_nq) +
                   ', rtol ' + fmtNum(num.rtol)],
      ['model version', fmtNum(r.model_version)],
      ['created', fmtTime(r.created)],
    ]));
    if (r.error && typeof r.error === 'object')
      body.append(el('p', { class: 'error' }, 'run error: ', String(r.error.code || ''), ' ',
                     String(r.error.message || '')));
    const m = r.metrics;
    if (m && typeof m === 'object') {
      const cols = el('div', { class: 'columns' },
                      el('div', {}, el('h3', {}, 'Metrics'), metricsTable(m, METRICS, 'metrics')));
      if (m.casa && typeof m.casa === 'object')
        cols.append(el('div', {}, el('h3', {}, 'CASA kinematics'),
                       metricsTable(m.casa, CASA, 'casa')));
      body.append(cols);
    } else {
      body.append(el('p', { class: 'muted' }, 'no metrics'));
    }
    body.append(el('h3', {}, 'Pictures'));
    const plots = el('div', { class: 'plots' });
    for (const name of PLOTS)
      plots.append(plotFigure('/v1/results/' + key + '/plots/' + name + '.svg', name));
    body.append(plots, el('p', {}, downloadButton('/v1/results/' + key + '/waveform',
                                                  'text/csv', 'waveform-' + key.slice(0, 12) +
                                                  '.csv', 'Download the waveform (CSV)')));
  }

  /* A button that fetches path with the token and saves it as a file. */
  function downloadButton(path, accept, filename, label) {
    const b = el('button', { type: 'button' }, label);
    b.addEventListener('click', async () => {
      try {
        const resp = await api(path, { raw: true, headers: { Accept: accept } });
        const url = URL.createObjectURL(await resp.blob());
        const a = el('a', { href: url, download: filename });
        document.body.append(a);
        a.click();
        a.remove();
        setTimeout(() => URL.revokeObjectURL(url), 10000);
      } catch (e) {
        banner(e);
      }
    });
    return b;
  }

  /* ---------------------------------------------------------------------------------------
   * One campaign (study, chain, sweep): state, progress, members, its SVG files.
   * ------------------------------------------------------------------------------------- */
  function memberTable(members) {
    const t = el('table', { class: 'list', id: 'members' });
    t.append(el('thead', {}, el('tr', {}, el('th', {}, '#'), el('th', {}, 'label'),
                                el('th', {}, 'state'), el('th', {}, 'job'),
                                el('th', {}, 'result'), el('th', {}, 'beat class'),
                                el('th', {}, 'period'))));
    const tb = el('tbody');
    members.forEach((m, i) => {
      const res = m.result_status && isKey(m.key)
                    ? el('a', { href: '#/results/' + m.key }, m.result_status) : '—';
      const job = isId(m.job_id) ? el('a', { href: '#/jobs/' + m.job_id }, '#' + m.job_id) : '—';
      const met = m.metrics && typeof m.metrics === 'object' ? m.metrics : {};
      tb.append(el('tr', {}, el('td', {}, fmtNum(m.index !== undefined ? m.index : i)),
                   el('td', {}, m.label || ''), el('td', {}, stateBadge(m.state)),
                   el('td', {}, job), el('td', {}, res), el('td', {}, met.beat_class || '—'),
                   el('td', {}, fmtNum(met.period))));
    });
    t.append(tb);
    return t;
  }

  function showCampaign(list, id) {
    $('campaign-title').textContent = list.one + ' #' + id;
    const body = clear($('campaign-body'));
    takeNotice(body);
    const box = el('div');
    const downloads = el('p', { class: 'actions' });
    const files = el('div', { class: 'plots' });
    body.append(box, downloads, files);
    let filesShown = false;
    poll(async () => {
      let c;
      try {
        c = (await api(list.path + '/' + id)).json;
      } catch (e) {
        clear(box).append(errorNode(e));
        return !(e instanceof ApiError && e.status === 404);
      }
      const rows = [['state', stateBadge(c.state), 'campaign-state'],
                    ['progress', progressNode(c)],
                    ['key', isKey(c.key) ? el('code', {}, c.key) : '—'],
                    ['created', fmtTime(c.created)], ['finished', fmtTime(c.finished)]];
      if (c.failed_step)
        rows.push(['failed step', String(c.failed_step.index) + ' ' + (c.failed_step.label || '') +
                                  ' ' + (c.failed_step.error_code || '')]);
      clear(box).append(kv(rows));
      const p = c.progress || {};
      const members = c[list.members] || p[list.members];
      if (Array.isArray(members)) box.append(el('h3', {}, 'Members'), memberTable(members));
      const ended = !ACTIVE.has(c.state);
      if (ended && !filesShown && c.links && typeof c.links === 'object') {
        filesShown = true;
        for (const [name, href] of Object.entries(c.links))
          if (typeof href === 'string' && href.startsWith(list.path + '/') && href.endsWith('.svg'))
            files.append(plotFigure(href, name));
          else if (typeof href === 'string' && href.startsWith(list.path + '/') &&
                   href.endsWith('.csv'))
            downloads.append(downloadButton(href, 'text/csv', href.slice(href.lastIndexOf('/') + 1),
                                            'Download ' + href.slice(href.lastIndexOf('/') + 1)));
      }
      return !ended;
    });
  }

  /* ---------------------------------------------------------------------------------------
   * The header: the token, the daemon's figures.
   * ------------------------------------------------------------------------------------- */
  async function daemonInfo() {
    const info = $('daemon-info');
    try {
      const h = (await api('/v1/health')).json;
      let text = h.status + ' · workers ' + h.busy + '/' + h.workers + ' busy · queue ' +
                 h.queue_length + '/' + h.queue_max;
      try {
        const v = (await api('/v1/version')).json;
        text += ' · archsim ' + v.version + ' (model ' + v.model_version + ')';
      } catch (e) {
        if (e instanceof ApiError && e.status === 401) text += ' · token needed';
      }
      info.textContent = text;
    } catch (e) {
      info.textContent = e.message;
    }
  }

  /* ---------------------------------------------------------------------------------------
   * Routing.
   * ------------------------------------------------------------------------------------- */
  function route() {
    ++generation;
    while (blobUrls.length) URL.revokeObjectURL(blobUrls.pop());
    for (const v of document.querySelectorAll('.view')) v.hidden = true;
    const h = location.hash.replace(/^#/, '') || '/';
    let m;
    if (h === '/submit') {
      $('view-submit').hidden = false;
      fillForm().catch(banner);
    } else if ((m = /^\/jobs\/(\d{1,15})$/.exec(h))) {
      $('view-job').hidden = false;
      showJob(Number(m[1]));
    } else if ((m = /^\/results\/([0-9a-f]{64})$/.exec(h))) {
      $('view-result').hidden = false;
      showResult(m[1]);
    } else if ((m = /^\/([a-z]+)\/(\d{1,15})$/.exec(h)) &&
               LISTS.some((l) => l.name === m[1] && l.members)) {
      $('view-campaign').hidden = false;
      showCampaign(LISTS.find((l) => l.name === m[1]), Number(m[2]));
    } else {
      $('view-lists').hidden = false;
      showLists();
    }
  }

  function init() {
    $('token').value = token();
    $('token-form').addEventListener('submit', (ev) => {
      ev.preventDefault();
      const t = $('token').value.trim();
      if (t) sessionStorage.setItem(TOKEN_KEY, t);
      else sessionStorage.removeItem(TOKEN_KEY);
      banner(null);
      daemonInfo();
      route();
    });
    $('token-forget').addEventListener('click', () => {
      sessionStorage.removeItem(TOKEN_KEY);
      $('token').value = '';
      daemonInfo();
      route();
    });
    $('banner-close').addEventListener('click', () => banner(null));
    $('scene-form').addEventListener('submit', onSubmitScene);
    window.addEventListener('hashchange', () => {
      banner(null);
      route();
    });
    daemonInfo();
    setInterval(daemonInfo, 5 * POLL_MS);
    route();
  }

  document.addEventListener('DOMContentLoaded', init);
})();
