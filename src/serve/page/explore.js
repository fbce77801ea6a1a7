// tvvr explore's page: views rendered on demand by the run's nodes. It sends each view change
// over the WebSocket and shows the frames that come back, acknowledging each once drawn (the
// server has at most two frames of this page's views on their way, rendering, encoding or sent
// and not yet drawn, and renders the newest waiting view when one is drawn); play steps through
// the series as fast as the frames come; kept views become the camera path and the tvvr render
// command line.
'use strict';

const token = new URLSearchParams(location.search).get('token');
const q = token ? '?token=' + encodeURIComponent(token) : '';
const withToken = (path) => path + q;
const $ = (id) => document.getElementById(id);

const state = {
  info: null, view: null, ws: null, playing: false, waitingFor: 0, sent: 0,
  frames: 0, blobUrl: null, arrivals: [], sentAt: new Map(), drag: null,
};

async function getJson(path) {
  const r = await fetch(withToken(path), { cache: 'no-store' });
  if (!r.ok) throw new Error(path + ': ' + r.status + ' ' + (await r.text()));
  return r.json();
}

function timeText(step) {
  const t = state.info.times[step];
  return state.info.physical_times ? 't = ' + Number(t).toPrecision(6) + ' (step ' + step + ')' : 'step ' + step;
}

function showView() {
  const v = state.view;
  $('slider').value = v.step;
  $('time').textContent = timeText(v.step) + ' of ' + state.info.steps;
  $('tf').value = v.tf;
  $('opacity').value = v.opacity_scale;
  $('opacity-value').textContent = Number(v.opacity_scale).toFixed(2);
  $('data-range').checked = v.range == null;
  $('lo').disabled = $('hi').disabled = v.range == null;
  if (v.range) { $('lo').value = v.range[0]; $('hi').value = v.range[1]; }
  const rows = [['azimuth', v.azimuth.toFixed(1) + '°'], ['elevation', v.elevation.toFixed(1) + '°'],
                ['zoom', v.zoom.toFixed(3)], ['roll', v.roll.toFixed(1) + '°'], ['image', v.width + ' x ' + v.height]];
  $('camera').innerHTML = rows.map(([k, x]) => '<tr><td>' + k + '</td><td>' + x + '</td></tr>').join('');
}

// Sends the view as it is now (latest-wins on the server: a drag's changes coalesce there).
function send(change) {
  Object.assign(state.view, change);
  showView();
  if (!state.ws || state.ws.readyState !== 1) return;
  const msg = Object.assign({ type: 'view' }, state.view);
  state.ws.send(JSON.stringify(msg));
  state.sent += 1;
  state.sentAt.set(state.sent, performance.now());
  if (state.sentAt.size > 256) state.sentAt.delete(state.sentAt.keys().next().value);
}

function rate() {
  const now = performance.now();
  state.arrivals = state.arrivals.filter((t) => now - t < 2000);
  const n = state.arrivals.length;
  $('rate').textContent = (n > 1 ? ((n - 1) * 1000 / (state.arrivals[n - 1] - state.arrivals[0])).toFixed(1) : '-') + ' frames/s';
}

// Tells the server the frame is drawn (or could not be): the frame leaves the server's window
// of two, so the newest view waiting there goes to the nodes; no stale frame queues meanwhile.
function ack(head) {
  if (state.ws && state.ws.readyState === 1) state.ws.send(JSON.stringify({ type: 'got', ticket: head.ticket }));
}

function onFrame(head, blob) {
  const img = $('frame');
  const url = URL.createObjectURL(blob);
  img.onerror = () => { URL.revokeObjectURL(url); ack(head); };
  img.onload = () => {
    ack(head);
    if (state.blobUrl) URL.revokeObjectURL(state.blobUrl);
    state.blobUrl = url;
    state.frames += 1;
    img.dataset.frames = String(state.frames);
    img.dataset.ticket = String(head.ticket);
    if (head.view) {
      img.dataset.step = String(head.view.step);
      img.dataset.azimuth = String(head.view.azimuth);
      img.dataset.tf = head.view.tf;
    }
    state.arrivals.push(performance.now());
    rate();
    const sent = state.sentAt.get(state.sent);
    if (sent !== undefined) $('latency').textContent = 'newest view asked ' + (performance.now() - sent).toFixed(0) + ' ms ago';
    if (state.playing) advance();
  };
  img.src = url;
}

// Play: the next step once the frame of the last one is shown, so the pace is the pipeline's.
function advance() {
  let next = state.view.step + 1;
  if (next >= state.info.steps) {
    if (!$('loop').checked) { setPlaying(false); return; }
    next = 0;
  }
  send({ step: next });
}

function setPlaying(on) {
  state.playing = on;
  $('play').textContent = on ? 'pause' : 'play';
  document.body.dataset.playing = on ? '1' : '0';
  if (on) advance();
}

function connect() {
  const ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + withToken('/ws'));
  ws.binaryType = 'blob';
  let head = null;
  // Ticket 0 acknowledges no frame: it says that this page acknowledges, so the server counts
  // its frames in flight from the first one on.
  ws.onopen = () => {
    state.ws = ws;
    $('state').textContent = 'connected';
    ws.send(JSON.stringify({ type: 'got', ticket: 0 }));
    send({});
  };
  ws.onmessage = (e) => {
    if (typeof e.data === 'string') {
      const m = JSON.parse(e.data);
      if (m.type === 'view') head = m;
      else if (m.type === 'error') $('state').textContent = 'refused: ' + m.error;
      return;
    }
    if (head) onFrame(head, e.data);
    head = null;
  };
  ws.onclose = () => { state.ws = null; $('state').textContent = 'disconnected'; setTimeout(connect, 1000); };
}

async function refreshKeyframes() {
  const info = await getJson('/api/explore');
  $('kept').textContent = info.keyframes + ' kept';
  $('command').textContent = info.command;
  const file = new Blob(['#!/bin/sh\n# the movie of the views kept in tvvr explore; camera_path.json beside it\n' + info.command + '\n'],
                        { type: 'text/plain' });
  const a = $('command-file');
  if (a.dataset.url) URL.revokeObjectURL(a.dataset.url);
  a.dataset.url = URL.createObjectURL(file);
  a.href = a.dataset.url;
  $('path').href = withToken('/api/camera-path');
  document.body.dataset.keyframes = String(info.keyframes);
}

function wire() {
  const img = $('frame');
  img.addEventListener('pointerdown', (e) => {
    state.drag = { x: e.clientX, y: e.clientY, azimuth: state.view.azimuth, elevation: state.view.elevation };
    img.setPointerCapture(e.pointerId);
    img.classList.add('dragging');
  });
  img.addEventListener('pointermove', (e) => {
    if (!state.drag) return;
    const d = state.drag;
    const elevation = Math.max(-89, Math.min(89, d.elevation + (e.clientY - d.y) * 0.5));
    send({ azimuth: d.azimuth - (e.clientX - d.x) * 0.5, elevation });
  });
  const end = () => { state.drag = null; img.classList.remove('dragging'); };
  img.addEventListener('pointerup', end);
  img.addEventListener('pointercancel', end);
  img.addEventListener('wheel', (e) => {
    e.preventDefault();
    send({ zoom: Math.max(0.05, Math.min(50, state.view.zoom * Math.pow(1.1, -e.deltaY / 100))) });
  }, { passive: false });
  $('slider').addEventListener('input', () => send({ step: Number($('slider').value) }));
  $('play').addEventListener('click', () => setPlaying(!state.playing));
  $('tf').addEventListener('change', () => send({ tf: $('tf').value }));
  $('opacity').addEventListener('input', () => send({ opacity_scale: Number($('opacity').value) }));
  const range = () => {
    if ($('data-range').checked) return send({ range: null });
    const lo = Number($('lo').value), hi = Number($('hi').value);
    if (isFinite(lo) && isFinite(hi) && lo < hi) send({ range: [lo, hi] });
  };
  $('data-range').addEventListener('change', () => {
    $('lo').disabled = $('hi').disabled = $('data-range').checked;
    if (!$('data-range').checked && $('lo').value === '') {
      $('lo').value = state.info.data_range[0];
      $('hi').value = state.info.data_range[1];
    }
    range();
  });
  $('lo').addEventListener('change', range);
  $('hi').addEventListener('change', range);
  $('keep').addEventListener('click', async () => {
    await fetch(withToken('/api/keyframes'), { method: 'POST', body: JSON.stringify(state.view) });
    await refreshKeyframes();
  });
  $('clear').addEventListener('click', async () => {
    await fetch(withToken('/api/keyframes'), { method: 'DELETE' });
    await refreshKeyframes();
  });
}

async function start() {
  state.info = await getJson('/api/explore');
  state.view = state.info.view;
  $('series').textContent = state.info.series + ', ' + state.info.steps + ' steps';
  $('slider').max = String(state.info.steps - 1);
  $('tf').innerHTML = '';
  for (const name of state.info.tfs) {
    const o = document.createElement('option');
    o.value = o.textContent = name;
    $('tf').appendChild(o);
  }
  showView();
  wire();
  await refreshKeyframes();
  connect();
}

start().catch((e) => { $('state').textContent = String(e); });
