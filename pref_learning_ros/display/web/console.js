// The operator console: draws the learner's current query from /events, sends answers to
// /answer. Plain browser JavaScript, no build step, no network beyond this console's origin.
'use strict';

const SVG = 'http://www.w3.org/2000/svg';
const TOKEN = new URLSearchParams(location.search).get('token') || '';
const STRIP = 6;                       // positions marked along a timed path
const LABEL_PX = 13;                   // zone names on the map, in screen pixels
const MIN_LABEL_PX = 10.5;             // ... shrunk to fit their zone, never below this
const metrics = { latencies: [], drawn: [], sent: [], learner: [] };
window.consoleMetrics = metrics;
let doc = {};
let drawnKey = null;
// the query whose answer is on its way (null: none); an answer to the next query is not held
// back by it: the learner often asks the next one before the console has its acknowledgement
let busyQid = null;
let sendSeq = 0;
let pxUnit = 1;                         // one screen pixel in map units (set per drawing)
let refusedWhileGone = false;
let undoFor = null;                     // the undo the confirmation asks about

function el(name, attrs, parent) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function colour(key) { return (doc.colours || {})[key] || '#000'; }

function pxToUnits(svg, vw, vh, px) {
  // the map scales its view box to fit (meet): one screen pixel is this many map units
  const r = svg.getBoundingClientRect();
  const scale = Math.min(r.width / vw, r.height / vh) || 1;
  return px / scale;
}

function boundsOf(scene, tracks) {
  let b = scene && scene.bounds ? scene.bounds.slice() : null;
  for (const t of tracks) {
    for (const [x, y] of t) {
      if (!b) b = [x, y, x, y];
      b = [Math.min(b[0], x), Math.min(b[1], y), Math.max(b[2], x), Math.max(b[3], y)];
    }
  }
  return b || [0, 0, 1, 1];
}

function polyline(svg, poses, cls, stroke, width, shift) {
  const pts = poses.map(([x, y]) => `${x + shift},${-(y + shift)}`).join(' ');
  return el('polyline', { points: pts, class: cls, fill: 'none', stroke: stroke,
    'stroke-width': width, 'stroke-linejoin': 'round', 'stroke-linecap': 'round' }, svg);
}

function label(svg, x, y, text, size, cls) {
  const t = el('text', { x: x, y: -y, 'font-size': size, class: cls || 'label',
    'text-anchor': 'middle', 'dominant-baseline': 'middle' }, svg);
  t.textContent = text;
  return t;
}

function drawStatic(svg, scene, zones, unit) {
  for (const [x0, y0, x1, y1] of scene.obstacles || []) {
    el('rect', { x: x0, y: -y1, width: x1 - x0, height: y1 - y0, fill: '#495057',
      stroke: '#495057', 'stroke-width': unit * 0.4, class: 'obstacle' }, svg);
  }
  for (const z of scene.zones || []) {
    const [x0, y0, x1, y1] = z.rect;
    const hot = zones.includes(z.name);
    el('rect', { x: x0, y: -y1, width: x1 - x0, height: y1 - y0, class: hot ? 'zone hot' : 'zone',
      fill: hot ? '#ffe066' : 'none', 'fill-opacity': 0.8, stroke: hot ? '#e67700' : '#dee2e6',
      'stroke-width': unit * (hot ? 0.5 : 0.2), 'data-zone': z.name }, svg);

  }
  const lanes = scene.lanes || [];
  if (lanes.length) {
    const w = scene.lane_width || 0.17;
    const [, y0, , y1] = scene.bounds;
    const lo = Math.min(...lanes) - w / 2;
    el('rect', { x: lo, y: -y1, width: Math.max(...lanes) - Math.min(...lanes) + w,
      height: y1 - y0, fill: '#dee2e6' }, svg);
    for (const x of lanes) {
      el('line', { x1: x, x2: x, y1: -y0, y2: -y1, stroke: 'white', 'stroke-width': unit * 0.5,
        'stroke-dasharray': `${unit * 3} ${unit * 3}` }, svg);
    }
  }
}

function drawZoneNames(svg, scene, zones, textSize) {
  // on top of the paths, with a white halo: readable wherever a path crosses
  for (const z of scene.zones || []) {
    if (!zones.includes(z.name)) continue;
    const [x0, y0, x1, y1] = z.rect;
    const name = z.label || z.name;
    const cut = name.endsWith(')') ? name.indexOf(' (') : -1;
    const lines = cut > 0 ? [name.slice(0, cut), name.slice(cut + 1)] : [name];
    const t = label(svg, (x0 + x1) / 2, (y0 + y1) / 2, '', textSize, 'zone-name');
    t.dataset.zone = z.name;
    lines.forEach((line, k) => {
      const span = el('tspan', { x: (x0 + x1) / 2, dy: k ? '1.05em' : `${-0.52 * (lines.length - 1)}em` }, t);
      span.textContent = line;
    });
    // shrink a name wider than its zone, down to MIN_LABEL_PX on screen
    const room = (x1 - x0) * 1.1;
    const width = t.getBBox().width;
    if (width > room) {
      const size = Math.max(textSize * MIN_LABEL_PX / LABEL_PX, textSize * room / width);
      t.setAttribute('font-size', size);
    }
    const box = t.getBBox();                          // keep it inside the drawing
    const [vx, , vw] = svg.getAttribute('viewBox').split(' ').map(Number);
    const shift = Math.max(0, vx - box.x) - Math.max(0, box.x + box.width - (vx + vw));
    if (shift) for (const span of t.children) span.setAttribute('x', (x0 + x1) / 2 + shift);
  }
}

function drawMarkers(svg, scene, unit) {
  if (scene.start) {
    const [x, y] = scene.start;
    el('rect', { x: x - 2 * unit, y: -y - 2 * unit, width: 4 * unit, height: 4 * unit,
      fill: 'black', class: 'start' }, svg);
    label(svg, x, y - 5 * unit, 'start', Math.max(unit * 3.5, 12 * pxUnit));
  }
  if (scene.goal) {
    const [x, y] = scene.goal;
    el('circle', { cx: x, cy: -y, r: 2.6 * unit, fill: 'black', class: 'goal' }, svg);
    label(svg, x, y + 5 * unit, 'goal', Math.max(unit * 3.5, 12 * pxUnit));
  }
}

function drawStrip(svg, tracks, times, unit) {
  // the same time index on every track: where each car is at t = ...
  const n = times.length;
  const idx = [...new Set(Array.from({ length: STRIP }, (_, k) => Math.round(k * (n - 1) / (STRIP - 1))))];
  for (const [key, poses] of Object.entries(tracks)) {
    for (const k of idx) {
      if (k >= poses.length) continue;
      el('circle', { cx: poses[k][0], cy: -poses[k][1], r: unit * 1.4, fill: colour(key),
        stroke: 'white', 'stroke-width': unit * 0.3, class: `strip strip-${key}` }, svg);
    }
  }
  const first = Object.values(tracks)[0];
  for (const k of idx) {
    if (k < first.length) {
      const t = el('text', { x: first[k][0] + unit * 3, y: -first[k][1], 'font-size': Math.max(unit * 3, 11 * pxUnit),
        class: 'label' }, svg);
      t.textContent = `t=${times[k].toFixed(1)}s`;
    }
  }
}

function animate(svg, tracks, unit) {
  // one car per track moving along its poses, looping: the Driver query as it happens
  const cars = Object.entries(tracks).map(([key, poses]) => [poses,
    el('circle', { r: unit * 2, fill: colour(key), class: `car car-${key}` }, svg)]);
  const start = performance.now();
  function step(now) {
    if (!svg.isConnected || svg.dataset.key !== drawnKey) return;
    for (const [poses, c] of cars) {
      const k = Math.floor((Math.max(0, now - start) / 100) % (poses.length + 10));
      const p = poses[Math.max(0, Math.min(k, poses.length - 1))];
      if (!p) continue;
      c.setAttribute('cx', p[0]);
      c.setAttribute('cy', -p[1]);
    }
    requestAnimationFrame(step);
  }
  requestAnimationFrame(step);
}

function drawMap(paths, zones, times) {
  const svg = document.getElementById('map');
  const scene = doc.scene || {};
  const tracks = Object.values(paths).map((p) => p.poses);
  if (scene.other) tracks.push(scene.other.poses);
  const b = boundsOf(scene, tracks);
  const w = b[2] - b[0], h = b[3] - b[1];
  const unit = Math.max(w, h) / 200;
  svg.replaceChildren();
  svg.setAttribute('viewBox', `${b[0] - 4 * unit} ${-b[3] - 4 * unit} ${w + 8 * unit} ${h + 8 * unit}`);
  svg.dataset.key = drawnKey;
  pxUnit = pxToUnits(svg, w + 8 * unit, h + 8 * unit, 1);
  drawStatic(svg, { ...scene, bounds: b }, zones, unit);   // the road runs the full view
  const shown = new Set([...Object.keys(paths), ...(scene.other ? ['other'] : [])]);
  for (const k of ['A', 'B', 'learned', 'other']) {
    document.querySelector(`#legend .key-${k}`).hidden = !shown.has(k);
  }
  const shiftStep = (scene.cell || 0) * 0.12;
  const keys = Object.keys(paths);
  const timed = {};
  if (scene.other) {
    polyline(svg, scene.other.poses, 'path path-other', colour('other'), unit * 0.8, 0)
      .setAttribute('stroke-dasharray', `${unit * 2} ${unit * 2}`);
    timed.other = scene.other.poses;
  }
  keys.forEach((key, k) => {
    const shift = (k - (keys.length - 1) / 2) * shiftStep;
    const line = polyline(svg, paths[key].poses, `path path-${key}`, colour(key), unit * 1.6, shift);
    line.dataset.path = key;
    timed[key] = paths[key].poses;
  });
  drawMarkers(svg, scene, unit);
  drawZoneNames(svg, scene, zones, LABEL_PX * pxUnit);
  if (scene.other && times && times.length > 1) {       // a timed situation: Driver
    const ordered = {};
    for (const key of keys) ordered[key] = timed[key];
    if (timed.other) ordered.other = timed.other;
    drawStrip(svg, ordered, times, unit);
    animate(svg, ordered, unit);
  }
}

function drawRegret() {
  const svg = document.getElementById('regret');
  const pts = doc.regret || [];
  svg.replaceChildren();
  const W = 320, H = 150, left = 56, right = 10, top = 10, bottom = 32;
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  const budget = (doc.status && doc.status.max_iterations) || (doc.query && doc.query.max_iterations) || 1;
  const nmax = Math.max(budget, ...pts.map((p) => p[0]), 1);
  const vmax = Math.max(...pts.map((p) => p[1]), 1e-9);
  const X = (k) => left + (W - left - right) * k / nmax;
  const Y = (v) => H - bottom - (H - top - bottom) * v / vmax;
  const axis = (x1, y1, x2, y2) => el('line', { x1, y1, x2, y2, stroke: '#495057' }, svg);
  const text = (x, y, t, anchor, cls) => {
    const e = el('text', { x, y, 'text-anchor': anchor, class: cls || 'axis' }, svg);
    e.textContent = t;
    return e;
  };
  axis(left, H - bottom, W - right, H - bottom);
  axis(left, top, left, H - bottom);
  const step = Math.max(1, Math.ceil(nmax / 10));
  for (let k = 0; k <= nmax; k += step) {
    axis(X(k), H - bottom, X(k), H - bottom + 4);
    text(X(k), H - bottom + 15, String(k), 'middle');
  }
  for (const v of [0, vmax / 2, vmax]) {
    axis(left - 4, Y(v), left, Y(v));
    text(left - 6, Y(v) + 4, pts.length ? Number(v.toPrecision(2)).toString() : (v ? '' : '0'), 'end');
  }
  text((left + W - right) / 2, H - 3, 'answers given', 'middle');
  const ylab = text(11, (top + H - bottom) / 2, 'open regret', 'middle');
  ylab.setAttribute('transform', `rotate(-90 11 ${(top + H - bottom) / 2})`);
  if (pts.length) {
    el('polyline', { points: pts.map(([k, v]) => `${X(k)},${Y(v)}`).join(' '), fill: 'none',
      stroke: colour('learned'), 'stroke-width': 2, class: 'regret-line' }, svg);
    for (const [k, v] of pts) el('circle', { cx: X(k), cy: Y(v), r: 3, fill: colour('learned'), class: 'regret-point' }, svg);
  }
}

function learnerGone(d) {
  return !!(d.learner && d.learner.alive === false);
}

function setMessage(text, ok) {
  const msg = document.getElementById('message');
  msg.textContent = text;
  msg.className = ok ? 'ok' : '';
}

function showControls(d) {
  const q = d.query;
  const gone = learnerGone(d);
  const ask = !!q && !d.done && !gone;
  const same = !!(q && q.equal_answers);
  for (const k of ['A', 'B', 'same']) {
    // while the learner is gone a click is refused with a message, so they stay clickable
    const b = document.getElementById(`btn-${k}`);
    b.disabled = (!ask && !gone) || (busyQid !== null && !!q && busyQid === q.id);
    b.classList.toggle('off', gone);
  }
  document.getElementById('btn-same').hidden = !same;
  document.getElementById('keys-same').hidden = !same;
  const canUndo = d.undo_id != null && !gone;
  document.getElementById('btn-undo').disabled = !canUndo || busyQid !== null;
  if (d.undo_id !== undoFor) confirmUndo(false);   // the answer it named is no longer the last
  document.getElementById('undo-question').textContent =
    `Undo your answer to query ${d.undo_id}? The learner asks it again.`;
  if (!gone && refusedWhileGone) {
    refusedWhileGone = false;
    setMessage('The learner is back: answer the query shown.', true);
  }
  const banner = document.getElementById('gone');
  banner.hidden = !gone;
  const why = gone ? (d.learner.reason || 'the learner is not running') : '';
  banner.textContent = gone ? `${why[0].toUpperCase()}${why.slice(1)}. ` +
    'Answers are not taken now; this page carries on by itself when it is back.' : '';
  const said = gone ? 'gone' : (d.learner && d.learner.alive ? 'alive' : 'unknown');
  if (document.body.dataset.learner !== said) metrics.learner.push([said, Date.now()]);
  document.body.dataset.learner = said;
}

function show(d) {
  doc = d;
  const q = d.query;
  const status = d.status || {};
  const progress = document.getElementById('progress');
  const done = document.getElementById('done');
  showControls(d);
  done.hidden = !d.done;
  let key;
  // the learned path is the plan of the final estimate (not a late one of an earlier answer)
  const learned = d.done && d.learned && d.learned.iteration === d.done.iterations ? d.learned : null;
  if (d.done) {
    key = `done-${d.done.iterations}-${learned ? 'learned' : 'waiting'}`;
    progress.textContent = `done: ${d.done.iterations} answers`;
    document.getElementById('title').textContent = 'Done: the learned path';
    done.textContent = `Done after ${d.done.iterations} answers (${d.done.reason}).` +
      (learned ? ' The green path is what the robot now prefers.' : ' Waiting for the learned path…');
    document.getElementById('wording').textContent = '';
  } else if (q) {
    key = `q-${q.id}-${q.stamp}`;
    progress.textContent = `question ${q.iteration + 1} of ${q.max_iterations}`;
    document.getElementById('title').textContent = `Query ${q.id}: which path is better?`;
    document.getElementById('wording').textContent = q.wording;
  } else {
    key = `wait-${status.state}`;
    progress.textContent = `waiting for the learner (${status.state || 'not started'})`;
    document.getElementById('wording').textContent = '';
  }
  if (key !== drawnKey) {
    drawnKey = key;
    drawCurrent();
    document.body.dataset.view = key;
    if (q && !d.done) {
      // publish -> drawn: the learner's stamp to the frame after the drawing (same clock)
      // (only queries published while the page was listening: not one it loaded late)
      requestAnimationFrame(() => setTimeout(() => {
        metrics.drawn.push(q.id);
        if (metrics.openedAt && q.stamp * 1000 >= metrics.openedAt) {
          metrics.latencies.push(Date.now() - q.stamp * 1000);
        }
      }, 0));
      document.body.dataset.query = String(q.id);
    } else {
      document.body.dataset.query = d.done ? 'done' : 'none';
    }
  }
  drawRegret();
}

function drawCurrent() {
  const d = doc;
  const q = d.query;
  const learned = d.done && d.learned && d.learned.iteration === d.done.iterations ? d.learned : null;
  if (d.done) drawMap(learned ? { learned: learned } : {}, [], learned ? learned.times : null);
  else if (q) drawMap({ A: q.A, B: q.B }, q.zones || [], q.A.times);
  else drawMap({}, [], null);
}

const WORDS = { A: 'A is better', B: 'B is better', same: 'about the same', undo: 'undo' };

async function answer(word) {
  const d = doc;
  if (learnerGone(d)) {
    refusedWhileGone = true;
    setMessage(`Not sent: ${d.learner.reason || 'the learner is not running'}. Answer again when it is back.`);
    return;
  }
  const qid = word === 'undo' ? d.undo_id : (d.query && !d.done ? d.query.id : null);
  if (qid == null) return;
  if (busyQid !== null && (busyQid === qid || word === 'undo')) {
    setMessage(`Still sending the answer to query ${busyQid}: wait for it to be taken.`, true);
    return;
  }
  const seq = ++sendSeq;
  busyQid = qid;
  showControls(d);
  setMessage(`Sending "${WORDS[word]}" for query ${qid}…`, true);
  try {
    const r = await fetch('answer', { method: 'POST',
      headers: { 'Content-Type': 'application/json', 'X-Console-Token': TOKEN },
      body: JSON.stringify({ query_id: qid, answer: word }) });
    const body = await r.json();
    if (r.ok) metrics.sent.push(body.sent);
    if (seq === sendSeq) {        // a later answer's message is not overwritten by this one's
      if (r.ok) setMessage(`Taken: "${WORDS[word]}" for query ${qid}.`, true);
      else setMessage(`Not taken: ${body.error}`);
    } else if (!r.ok) {
      setMessage(`Not taken: ${body.error} (query ${qid})`);
    }
  } catch (e) {
    setMessage(`Not sent: the console cannot be reached (${e.message || e}). It reconnects by itself; answer again then.`);
    watchReconnect();
  } finally {
    if (busyQid === qid) busyQid = null;
    showControls(doc);
  }
}

let reconnectTimer = null;
function reconnected() {
  clearInterval(reconnectTimer);
  reconnectTimer = null;
  if (document.getElementById('message').textContent.includes('cannot be reached')) {
    setMessage('Reconnected to the console.', true);
  }
}

function watchReconnect() {
  // ask the console once a second until it answers, then clear the "cannot be reached"
  if (reconnectTimer) return;
  reconnectTimer = setInterval(async () => {
    try {
      const r = await fetch('state', { headers: { 'X-Console-Token': TOKEN } });
      if (r.ok) reconnected();
    } catch (e) { /* still out of reach */ }
  }, 1000);
}

function confirmUndo(open) {
  undoFor = open ? doc.undo_id : null;
  document.getElementById('undo-confirm').hidden = !open;
  document.getElementById('btn-undo').hidden = open;
}

document.getElementById('btn-A').addEventListener('click', () => answer('A'));
document.getElementById('btn-B').addEventListener('click', () => answer('B'));
document.getElementById('btn-same').addEventListener('click', () => answer('same'));
document.getElementById('btn-undo').addEventListener('click', () => confirmUndo(true));
document.getElementById('btn-undo-no').addEventListener('click', () => confirmUndo(false));
document.getElementById('btn-undo-yes').addEventListener('click', () => { confirmUndo(false); answer('undo'); });
document.addEventListener('keydown', (e) => {
  if (e.ctrlKey || e.metaKey || e.altKey || e.repeat) return;
  const k = e.key.toLowerCase();
  const confirming = !document.getElementById('undo-confirm').hidden;
  if (confirming && (k === 'y' || k === 'n' || k === 'escape')) {
    e.preventDefault();
    confirmUndo(false);
    if (k === 'y') answer('undo');
    return;
  }
  if (k === 'u' && !document.getElementById('btn-undo').disabled) {
    e.preventDefault();
    confirmUndo(true);
    return;
  }
  const word = { a: 'A', b: 'B', s: 'same', '=': 'same' }[k];
  if (!word || (word === 'same' && document.getElementById('btn-same').hidden)) return;
  e.preventDefault();
  answer(word);
});

let resizeTimer = null;
window.addEventListener('resize', () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => { if (drawnKey !== null) drawCurrent(); }, 150);
});

function connect() {
  const conn = document.getElementById('connection');
  const es = new EventSource('events' + (TOKEN ? `?token=${encodeURIComponent(TOKEN)}` : ''));
  es.addEventListener('state', (e) => show(JSON.parse(e.data)));
  es.onopen = () => {
    conn.textContent = 'connected to the console';
    metrics.openedAt = metrics.openedAt || Date.now();
    reconnected();
  };
  es.onerror = () => {
    conn.textContent = 'connection to the console lost: reconnecting…';
    document.body.dataset.console = 'lost';
  };
  es.addEventListener('open', () => { document.body.dataset.console = 'connected'; });
}
connect();
