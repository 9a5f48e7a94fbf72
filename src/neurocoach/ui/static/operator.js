// neurocoach live, the operator page: polls /api/status (4 Hz) and /api/traces (5 Hz) and
// draws them. A view only: if this page fails or closes, the session runs on.
"use strict";

const $ = (id) => document.getElementById(id);
const fmt = (v, d = 1) => (v === null || v === undefined ? "-" : Number(v).toFixed(d));

function sized(canvas) {
  // draw at the canvas's displayed width, in device pixels
  const ratio = window.devicePixelRatio || 1;
  const w = Math.max(100, Math.floor(canvas.clientWidth * ratio));
  const h = Math.floor(Number(canvas.getAttribute("height")) * ratio);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  ctx.clearRect(0, 0, w, h);
  return [ctx, w / ratio, h / ratio];
}

function drawTraces(t) {
  const canvas = $("traces");
  const [ctx, w, h] = sized(canvas);
  const n = t.uv.length;
  canvas.dataset.streamTime = t.stream_time_s === null ? "" : String(t.stream_time_s);
  if (!n) { ctx.fillStyle = "#8b949e"; ctx.fillText("waiting for samples...", 10, 20); return; }
  const rowH = h / n, left = 44;
  ctx.font = "11px system-ui";
  for (let c = 0; c < n; c++) {
    const y = t.uv[c], mid = rowH * (c + 0.5);
    let lo = Infinity, hi = -Infinity;
    for (const v of y) { if (v < lo) lo = v; if (v > hi) hi = v; }
    const half = Math.max((hi - lo) / 2, 1e-3), centre = (hi + lo) / 2;
    ctx.fillStyle = "#8b949e";
    ctx.fillText(t.names[c], 2, mid + 4);
    ctx.strokeStyle = c % 2 ? "#58a6ff" : "#79c0ff";
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let i = 0; i < y.length; i++) {
      const x = left + (w - left) * i / Math.max(1, y.length - 1);
      const yy = mid - (y[i] - centre) / half * rowH * 0.45;
      if (i) ctx.lineTo(x, yy); else ctx.moveTo(x, yy);
    }
    ctx.stroke();
  }
}

function drawHistogram(lat) {
  const [ctx, w, h] = sized($("histogram"));
  const values = lat.recent || [], deadline = lat.deadline;
  // the latencies' own range; the deadline drawn where it falls, or named off scale
  const top = Math.max(1, ...values.map((v) => v * 1.25), deadline <= 4 * Math.max(1, ...values)
    ? deadline * 1.1 : 0);
  const bins = 40, counts = new Array(bins).fill(0);
  for (const v of values) counts[Math.min(bins - 1, Math.floor(v / top * bins))]++;
  const peak = Math.max(1, ...counts), bw = (w - 20) / bins;
  ctx.fillStyle = "#58a6ff";
  counts.forEach((k, i) => { const bh = (h - 18) * k / peak;
                             ctx.fillRect(10 + i * bw, h - 14 - bh, bw - 1, bh); });
  ctx.fillStyle = "#8b949e"; ctx.font = "10px system-ui";
  ctx.fillText("0", 8, h - 2); ctx.fillText(`${top.toFixed(1)} ms`, w - 48, h - 2);
  ctx.fillStyle = "#f85149";
  if (deadline <= top) {
    const xd = 10 + (w - 20) * deadline / top;
    ctx.strokeStyle = "#f85149"; ctx.beginPath(); ctx.moveTo(xd, 0); ctx.lineTo(xd, h - 14);
    ctx.stroke();
    ctx.fillText("deadline", Math.min(xd + 3, w - 50), 10);
  } else {
    ctx.fillText(`deadline ${deadline.toFixed(0)} ms, off scale →`, w - 150, 10);
  }
}

function protocolWindows(s) {
  // the cue a trial starts at, and its windows [label, start s, end s] from the protocol
  const p = s.protocol || {};
  if (s.paradigm === "seed000") {
    const f = p.fixation_s, m = p.mpe_s, e = p.errp_window_s;
    return ["fixation", [["fixation", 0, f], ["MPE (ERD/ERS)", f, f + m],
            ["flight (ErrP)", f + m, f + m + e], ["decide", f + m + e, f + m + e + p.deadline_s]]];
  }
  return ["move", [["epoch", p.epoch_tmin_s, p.epoch_tmax_s],
          ["decide", p.epoch_tmax_s, p.epoch_tmax_s + p.deadline_s],
          ["next move", p.epoch_tmax_s + p.deadline_s, p.move_interval_s]]];
}

function drawProtocol(s) {
  const [ctx, w, h] = sized($("protocol"));
  const [first, windows] = protocolWindows(s);
  const speed = (s.protocol && s.protocol.speed) || 1;
  const cue = [...(s.cues || [])].reverse().find((e) => e.text === first || e.kind === first);
  const end = windows[windows.length - 1][2], start = Math.min(0, windows[0][1]);
  const x = (t) => 8 + (w - 16) * (t - start) / (end - start);
  const colours = ["#30363d", "#1f6feb", "#8957e5", "#d29922"];
  ctx.font = "11px system-ui";
  windows.forEach(([label, a, b], i) => {
    ctx.fillStyle = colours[i % colours.length]; ctx.fillRect(x(a), 8, x(b) - x(a) - 2, 22);
    ctx.fillStyle = "#e6e9ec"; ctx.fillText(label, x(a) + 4, 23);
  });
  if (cue) {
    const since = cue.ago_ms / 1000 * speed; // protocol seconds since the cue
    if (since >= start && since <= end) {
      ctx.strokeStyle = "#3fb950"; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(x(since), 2); ctx.lineTo(x(since), 36); ctx.stroke();
    }
    ctx.fillStyle = "#8b949e";
    ctx.fillText(`last ${first}: ${(cue.ago_ms / 1000).toFixed(1)} s ago (x${speed} real time)`,
                 8, 52);
  }
}

function drawLearner(learner) {
  const [ctx, w, h] = sized($("learner"));
  const note = $("learner-note");
  if (!learner || !learner.calibrated) {
    $("learner-title").textContent = "What the learner has learnt";
    note.textContent = "calibrating: the learner starts after the decoder is fitted";
    return;
  }
  ctx.font = "11px system-ui";
  if (learner.kind === "sapm") {
    // seed 000: the SAPM's best action's probability per state, distances x (tilt, pan)
    $("learner-title").textContent = "SAPM: the best action's probability per state";
    const d = learner.states.distances, tilt = learner.states.tilts, pan = learner.states.pans;
    const cols = tilt * pan, cw = (w - 60) / cols, ch = (h - 24) / d;
    for (let s = 0; s < learner.n_states; s++) {
      const row = Math.floor(s / cols), col = s % cols, p = learner.best_probability[s];
      ctx.fillStyle = `hsl(${210 - 170 * p}, 70%, ${20 + 40 * p}%)`;
      ctx.fillRect(50 + col * cw, row * ch, cw - 2, ch - 2);
      ctx.fillStyle = "#e6e9ec";
      ctx.fillText(p.toFixed(2), 54 + col * cw, row * ch + ch / 2 + 4);
    }
    for (let r = 0; r < d; r++) { ctx.fillStyle = "#8b949e";
                                  ctx.fillText(`dist ${r + 1}`, 2, r * ch + ch / 2 + 4); }
    ctx.fillText("states: tilt x pan within each distance", 50, h - 6);
    const updates = learner.n_updates.reduce((a, b) => a + b, 0);
    note.textContent = `${updates} updates; colour: probability of the state's best action`;
    return;
  }
  // seed 001: per basket, Q-values (or mean reward) and moves
  $("learner-title").textContent = `${learner.kind}: what each basket earned`;
  const n = learner.n_baskets, bw = (w - 20) / n;
  const values = learner.q_values || learner.mean_reward.map((v) => v ?? 0);
  for (let b = 0; b < n; b++) {
    const v = values[b], bh = (h - 40) / 2 * Math.max(-1, Math.min(1, v));
    ctx.fillStyle = b === learner.committed_basket ? "#3fb950" : (v >= 0 ? "#58a6ff" : "#f85149");
    ctx.fillRect(10 + b * bw + 4, (h - 30) / 2 - Math.max(bh, 0), bw - 8, Math.abs(bh));
    ctx.fillStyle = "#e6e9ec";
    ctx.fillText(`basket ${b + 1}`, 10 + b * bw + 8, h - 16);
    ctx.fillStyle = "#8b949e";
    const moves = learner.moves[b];
    ctx.fillText(`${moves} move${moves === 1 ? "" : "s"}`, 10 + b * bw + 8, h - 3);
  }
  note.textContent = learner.committed_basket === undefined || learner.committed_basket === null
    ? "no basket committed yet" : `committed to basket ${learner.committed_basket + 1}`;
}

function drawChannels(channels) {
  const body = $("channels").tBodies[0];
  body.innerHTML = "";
  for (const c of channels || []) {
    const tr = body.insertRow();
    tr.insertCell().textContent = c.name;
    tr.insertCell().textContent = fmt(c.rms_uv);
    const rate = tr.insertCell();
    rate.textContent = `${fmt(c.rate_hz, 0)} / ${fmt(c.nominal_hz, 0)}`;
    const slow = c.rate_hz !== null && Math.abs(c.rate_hz - c.nominal_hz) > 0.05 * c.nominal_hz;
    rate.className = slow ? "bad" : "";
    const flags = tr.insertCell();
    if (!c.flags.length) { flags.innerHTML = '<span class="ok">ok</span>'; }
    for (const f of c.flags) {
      const span = document.createElement("span"); span.className = "flag";
      span.textContent = f; flags.appendChild(span);
    }
  }
}

function drawTimeline(trials) {
  const body = $("timeline").tBodies[0];
  body.innerHTML = "";
  for (const r of [...(trials || [])].reverse()) {
    const tr = body.insertRow();
    tr.className = r.excluded ? "excluded" : "";
    tr.dataset.trial = r.trial;
    for (const v of [r.trial, r.phase, r.decision ?? "-", fmt(r.reward, 2), fmt(r.latency_ms, 2),
                     r.excluded ? r.reason : (r.deadline_met === false ? "late" : "")]) {
      tr.insertCell().textContent = v;
    }
  }
}

function drawFaults(faults) {
  const list = $("faults");
  list.innerHTML = "";
  for (const f of [...(faults || [])].reverse()) {
    const li = document.createElement("li");
    li.textContent = `trial ${f.trial}: ${f.kind}: ${f.detail} (${f.action})`;
    list.appendChild(li);
  }
}

function drawStatus(s) {
  if (!s || !s.paradigm) return;
  window.neurocoachStatus = s; // the last status drawn
  $("paradigm").textContent = s.paradigm;
  $("phase").textContent = s.phase;
  $("trial").textContent = `${s.trial} / ${s.n_trials}`;
  $("run-state").textContent = s.stopped ? "stopped" : (s.paused ? "paused" : "running");
  $("run-state").className = "state " + (s.stopped ? "bad" : (s.paused ? "dim" : "ok"));
  const lat = s.latency_ms;
  $("lat-last").textContent = fmt(lat.last, 2);
  $("lat-p50").textContent = fmt(lat.p50, 2);
  $("lat-p99").textContent = fmt(lat.p99, 2);
  $("lat-deadline").textContent = fmt(lat.deadline, 0);
  drawHistogram(lat);
  drawProtocol(s);
  drawLearner(s.learner);
  drawChannels(s.channels);
  drawTimeline(s.trials);
  drawFaults(s.faults);
}

async function poll(url, draw, period) {
  for (;;) {
    try {
      const answer = await fetch(url, { cache: "no-store" });
      if (answer.ok) draw(await answer.json());
    } catch (err) {
      $("run-state").textContent = "no answer from the session";
      $("run-state").className = "state bad";
    }
    await new Promise((r) => setTimeout(r, period));
  }
}

for (const action of ["pause", "resume", "stop"]) {
  $(action).addEventListener("click", async () => {
    if (action === "stop" && !confirm("Stop the session? The robot halts now.")) return;
    await fetch(`/api/${action}`, { method: "POST" });
  });
}
poll("/api/status", drawStatus, 250);
poll("/api/traces", drawTraces, 200);
