// The live view's page: the newest frame (pushed over a WebSocket, polled when that fails), a
// slider over the frames done, the run's settings, progress and the pipeline's timeline.
'use strict';

const token = new URLSearchParams(location.search).get('token');
const q = token ? '?token=' + encodeURIComponent(token) : '';
const withToken = (path, extra) => path + (q ? q + (extra ? '&' + extra : '') : (extra ? '?' + extra : ''));
const $ = (id) => document.getElementById(id);

// Columns of a row, as in the metrics CSV (/api/frames names them).
const C = { step: 0, group: 1, read_start: 2, read_end: 3, distributed: 4, init_end: 5,
            raycast_end: 6, composite_end: 7, assembled: 8, written: 9, appears: 10, decode_end: 11 };
// decode (a compressed store's bricks, on the nodes) is null where nothing was decoded: it is
// then left out and init starts at distributed.
const STAGES = [
  ['read', C.read_start, C.read_end, '#8c7ae6'],
  ['distribute', C.read_end, C.distributed, '#e1b12c'],
  ['decode', C.distributed, C.decode_end, '#fbc531'],
  ['init', (r) => (r[C.decode_end] != null ? r[C.decode_end] : r[C.distributed]), C.init_end, '#44bd32'],
  ['ray cast', C.init_end, C.raycast_end, '#0097e6'],
  ['composite', C.raycast_end, C.composite_end, '#e84118'],
  ['deliver', C.composite_end, C.appears, '#c8d6e5'],
];

const state = { playing: false, playTimer: 0, run: null, rows: [], steps: [], latest: -1, finished: false, shown: -1, blobUrl: null, polling: null, ws: null };

async function getJson(path, extra) {
  const r = await fetch(withToken(path, extra), { cache: 'no-store' });
  if (!r.ok) throw new Error(path + ': ' + r.status);
  return r.json();
}

function addRows(from, rows) {
  if (from > state.rows.length) return false;  // a gap: the caller refetches
  for (let i = 0; i < rows.length; ++i) {
    const k = from + i;
    if (k < state.rows.length) state.rows[k] = rows[i]; else state.rows.push(rows[i]);
  }
  state.steps = state.rows.map((r) => r[C.step]);
  return true;
}

function fmt(s) { return s == null || !isFinite(s) ? '-' : s < 10 ? s.toFixed(3) + ' s' : s.toFixed(1) + ' s'; }

function figures() {
  const a = state.rows.map((r) => r[C.appears]).filter((t) => t != null).sort((x, y) => x - y);
  const n = a.length;
  const gaps = [];
  for (let i = 1; i < n; ++i) gaps.push(a[i] - a[i - 1]);
  return {
    appears: a, gaps,
    startup: n ? a[0] : null,
    last: n ? a[n - 1] : null,
    interframe: n > 1 ? (a[n - 1] - a[0]) / (n - 1) : null,
    gapMax: gaps.length ? Math.max(...gaps) : null,
  };
}

function showProgress() {
  const total = state.run ? state.run.frames_total : 0;
  const done = state.rows.length;
  $('counter').textContent = done + ' / ' + total;
  $('bar').style.width = (total ? (100 * done) / total : 0) + '%';
  const f = figures();
  let eta = 'ETA -';
  if (state.finished) eta = 'finished';
  else if (f.interframe != null && total > done) eta = 'ETA ' + fmt(f.interframe * (total - done));
  $('eta').textContent = eta;
  $('state').textContent = state.finished ? 'run finished' : state.ws && state.ws.readyState === 1 ? 'live (WebSocket)' : state.polling ? 'live (polling)' : 'connecting';
  const stats = [['start-up latency', fmt(f.startup)], ['mean inter-frame delay', fmt(f.interframe)],
                 ['longest gap', fmt(f.gapMax)], ['last frame at', fmt(f.last)]];
  $('stats').innerHTML = stats.map(([k, v]) => '<tr><td>' + k + '</td><td>' + v + '</td></tr>').join('');
  const slider = $('slider');
  slider.max = Math.max(0, state.steps.length - 1);
  slider.disabled = state.steps.length === 0;
  $('play').disabled = state.steps.length === 0;
  if ($('follow').checked) slider.value = slider.max;
  drawTimeline(f);
  drawGaps(f);
}

function showImage(url, step) {
  const img = $('frame');
  img.onload = () => {
    img.dataset.step = String(step);
    $('shown').textContent = 'step ' + step;
    if (state.playing) schedulePlay();
  };
  img.src = url;
  state.shown = step;
}

function showBlob(blob, step) {
  if (!$('follow').checked) return;
  const url = URL.createObjectURL(blob);
  if (state.blobUrl) URL.revokeObjectURL(state.blobUrl);
  state.blobUrl = url;
  showImage(url, step);
}

function showStep(step) { showImage(withToken('/frames/' + step + '.png'), step); }

function sizeCanvas(c) {
  const w = Math.max(300, Math.min(1200, c.clientWidth || 1200));
  if (c.width !== w) c.width = w;
}

// One lane for the host's reads and one per group; each frame's stages as bars, the frames'
// appearances as ticks, the start-up latency as a line.
function drawTimeline(f) {
  const c = $('timeline');
  sizeCanvas(c);
  const rows = state.rows.filter((r) => r.length > C.appears);
  // As many lanes as the run has groups, or more when a row names a higher group (-L auto).
  let groups = state.run ? state.run.groups : 1;
  for (const r of rows) groups = Math.max(groups, r[C.group] + 1);
  const lanes = groups + 1;
  const laneH = 26, top = 18, left = 80;
  c.height = top + lanes * laneH + 30;
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  let tmax = 0;
  for (const r of rows) tmax = Math.max(tmax, r[C.appears] || 0, r[C.assembled] || 0);
  if (tmax <= 0) tmax = 1;
  const x = (t) => left + ((c.width - left - 10) * t) / tmax;
  g.font = '11px system-ui, sans-serif';
  g.fillStyle = '#9ab';
  g.fillText('host reads', 4, top + laneH / 2 + 4);
  for (let i = 0; i < groups; ++i) g.fillText('group ' + i, 4, top + (i + 1) * laneH + laneH / 2 + 4);
  let bars = 0;
  for (const r of rows) {
    for (const [name, a, b, colour] of STAGES) {
      const t0 = typeof a === 'function' ? a(r) : r[a], t1 = r[b];
      if (t0 == null || t1 == null || t1 < t0) continue;
      const lane = name === 'read' ? 0 : 1 + r[C.group];
      g.fillStyle = colour;
      g.fillRect(x(t0), top + lane * laneH + 3, Math.max(1, x(t1) - x(t0)), laneH - 6);
      ++bars;
    }
  }
  // Appearances along the bottom, start-up latency as a line.
  const yb = top + lanes * laneH;
  g.fillStyle = '#dde';
  for (const t of f.appears) g.fillRect(x(t) - 0.5, yb + 2, 1, 8);
  if (f.startup != null) {
    g.strokeStyle = '#ff9f43';
    g.beginPath();
    g.moveTo(x(f.startup), top);
    g.lineTo(x(f.startup), yb + 12);
    g.stroke();
    g.fillStyle = '#ff9f43';
    g.fillText('start-up ' + fmt(f.startup), Math.min(x(f.startup) + 3, c.width - 90), yb + 24);
  }
  g.fillStyle = '#9ab';
  g.fillText(fmt(tmax), c.width - 50, yb + 24);
  c.dataset.bars = String(bars);
}

// The gap before each frame that appeared (the paper's bursts show as tall bars).
function drawGaps(f) {
  const c = $('gaps');
  sizeCanvas(c);
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const n = f.gaps.length;
  if (!n) { c.dataset.bars = '0'; return; }
  const gmax = Math.max(...f.gaps) || 1;
  const w = (c.width - 20) / n;
  g.fillStyle = '#5ab0ff';
  for (let i = 0; i < n; ++i) {
    const h = ((c.height - 24) * f.gaps[i]) / gmax;
    g.fillRect(10 + i * w, c.height - 12 - h, Math.max(1, w - 1), h);
  }
  if (f.interframe != null) {
    const y = c.height - 12 - ((c.height - 24) * f.interframe) / gmax;
    g.strokeStyle = '#ff9f43';
    g.beginPath(); g.moveTo(10, y); g.lineTo(c.width - 10, y); g.stroke();
    g.fillStyle = '#ff9f43';
    g.font = '11px system-ui, sans-serif';
    g.fillText('mean ' + fmt(f.interframe) + ', longest ' + fmt(f.gapMax), 12, 12);
  }
  c.dataset.bars = String(n);
}

async function refetchRows() {
  const j = await getJson('/api/frames', 'from=' + state.rows.length);
  addRows(j.from, j.rows);
  state.finished = j.finished;
  return j;
}

// Polling: the fallback when no WebSocket can be had.
function startPolling() {
  if (state.polling || state.finished) return;
  const tick = async () => {
    try {
      const j = await refetchRows();
      if (j.latest >= 0 && j.latest !== state.latest) {
        state.latest = j.latest;
        if ($('follow').checked) showImage(withToken('/frames/latest.png', 't=' + Date.now()), j.latest);
      }
      showProgress();
      if (state.finished) { clearInterval(state.polling); state.polling = null; showProgress(); }
    } catch (e) { /* the server went away: keep what is shown */ }
  };
  state.polling = setInterval(tick, 1000);
  tick();
}

function connect() {
  let ws;
  try {
    ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws' + q);
  } catch (e) { startPolling(); return; }
  state.ws = ws;
  ws.binaryType = 'blob';
  let pending = -1;  // the step of the PNG that follows
  ws.onmessage = (ev) => {
    if (typeof ev.data !== 'string') {
      if (pending >= 0) { state.latest = pending; showBlob(ev.data, pending); pending = -1; }
      return;
    }
    const m = JSON.parse(ev.data);
    if (m.type === 'rows') {
      if (!addRows(m.from, m.rows)) refetchRows().then(showProgress);
      showProgress();
    } else if (m.type === 'frame') {
      pending = m.step;
    } else if (m.type === 'finished') {
      state.finished = true;
      showProgress();
    }
  };
  ws.onopen = () => showProgress();
  ws.onerror = () => {};
  ws.onclose = () => { state.ws = null; if (!state.finished) startPolling(); else showProgress(); };
}

// Play over the frames done: the next one once the shown one has loaded, at most 10 a second
// (the pace the server pushes at), looping; the newest frame stops being followed meanwhile.
function schedulePlay() {
  clearTimeout(state.playTimer);
  state.playTimer = setTimeout(() => {
    if (!state.playing || state.steps.length === 0) return;
    const slider = $('slider');
    const i = (Number(slider.value) + 1) % state.steps.length;
    slider.value = i;
    showStep(state.steps[i]);
  }, 100);
}
$('play').addEventListener('click', () => {
  state.playing = !state.playing;
  $('play').textContent = state.playing ? 'pause' : 'play';
  if (state.playing) { $('follow').checked = false; schedulePlay(); }
});

$('slider').addEventListener('input', () => {
  const i = Number($('slider').value);
  const follow = i === state.steps.length - 1;
  $('follow').checked = follow;
  if (i < state.steps.length) showStep(state.steps[i]);
});
$('follow').addEventListener('change', () => {
  if ($('follow').checked && state.latest >= 0) showStep(state.latest);
  showProgress();
});

async function start() {
  try {
    state.run = await getJson('/api/run');
  } catch (e) {
    $('state').textContent = 'cannot reach the server (' + e.message + ')';
    return;
  }
  $('settings').innerHTML = state.run.settings.map(([k, v]) =>
    '<tr><td>' + k + '</td><td>' + String(v).replace(/[&<>]/g, (ch) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;' })[ch]) + '</td></tr>').join('');
  for (const [n, , , col] of STAGES) {
    const span = document.createElement('span'), swatch = document.createElement('i');
    swatch.style.background = col;  // CSSOM, which the page's Content-Security-Policy allows
    span.append(swatch, n);
    $('legend').append(span);
  }
  $('link').textContent = location.host;
  await refetchRows().catch(() => {});
  state.latest = state.run.latest;
  if (state.latest >= 0) showStep(state.latest);
  showProgress();
  if (state.finished || state.run.finished) { state.finished = true; showProgress(); return; }
  if ('WebSocket' in window) connect(); else startPolling();
}
start();
