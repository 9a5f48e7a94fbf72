// neurocoach live, the participant's screen. Seed 000: the fixation cross, the go cue and
// the audio feedback after each throw; seed 001: the five baskets and the robot's move.
// Each cue is drawn when the protocol wants it (its due time, on the session's clock) and
// reported to /api/drawn with the time from its frame to the report, so the session
// stamps it on the neurocoach-screen LSL stream as shown. No controls.
"use strict";

const canvas = document.getElementById("screen");
const ctx = canvas.getContext("2d");
let paradigm = null, scene = null, view = { kind: "blank" }, after = -1, audio = null;
let homeTimer = null;
window.neurocoachDrawn = []; // what was drawn (tests read it)
window.neurocoachTones = []; // the tones played

document.getElementById("start").addEventListener("click", () => {
  document.getElementById("start").remove();
  audio = new (window.AudioContext || window.webkitAudioContext)();
  if (document.documentElement.requestFullscreen) document.documentElement.requestFullscreen();
});

function tone(hz, ms) {
  // the seed's audio feedback: a high tone for a hit, a low one for a miss
  if (!audio) return;
  window.neurocoachTones.push(hz);
  const osc = audio.createOscillator(), gain = audio.createGain();
  osc.frequency.value = hz; gain.gain.value = 0.2;
  osc.connect(gain).connect(audio.destination);
  osc.start(); osc.stop(audio.currentTime + ms / 1000);
}

function resize() {
  const r = window.devicePixelRatio || 1;
  canvas.width = Math.floor(window.innerWidth * r);
  canvas.height = Math.floor(window.innerHeight * r);
  ctx.setTransform(r, 0, 0, r, 0, 0);
  draw();
}

function drawSeed000(w, h) {
  const s = Math.min(w, h) / 10;
  if (view.kind === "fixation") {
    ctx.fillStyle = "#fff";
    ctx.fillRect(w / 2 - s, h / 2 - s / 8, 2 * s, s / 4);
    ctx.fillRect(w / 2 - s / 8, h / 2 - s, s / 4, 2 * s);
  } else if (view.kind === "go") {
    ctx.fillStyle = "#3fb950";
    ctx.beginPath(); ctx.arc(w / 2, h / 2, s, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#000"; ctx.font = `bold ${s * 0.7}px system-ui`; ctx.textAlign = "center";
    ctx.fillText("THROW", w / 2, h / 2 + s * 0.25);
  } else if (view.kind === "feedback") {
    const colour = { hit: "#3fb950", miss: "#f85149", none: "#8b949e" }[view.value] || "#fff";
    ctx.fillStyle = colour; ctx.font = `bold ${s}px system-ui`; ctx.textAlign = "center";
    ctx.fillText({ hit: "hit", miss: "miss", none: "-" }[view.value] || view.value,
                 w / 2, h / 2 + s / 3);
  }
}

function drawSeed001(w, h) {
  if (!scene) return;
  // the Baskets-v0 scene from above: the robot at the bottom centre, baskets in a row
  const scale = Math.min(w / 1.4, h / 1.0), ox = w / 2, oy = h * 0.85;
  const px = ([x, y]) => [ox + x * scale, oy - y * scale];
  scene.baskets_xy_m.forEach((xy, i) => {
    const [x, y] = px(xy);
    ctx.strokeStyle = "#d29922"; ctx.lineWidth = 4;
    ctx.beginPath(); ctx.arc(x, y, scene.basket_radius_m * scale, 0, 2 * Math.PI); ctx.stroke();
    ctx.fillStyle = "#8b949e"; ctx.font = "16px system-ui"; ctx.textAlign = "center";
    ctx.fillText(String(i + 1), x, y + scene.basket_radius_m * scale + 22);
  });
  const target = view.kind === "move" ? scene.baskets_xy_m[view.value]
    : [0, scene.start_extension_m];
  const [bx, by] = px([0, 0]), [gx, gy] = px(target);
  ctx.strokeStyle = "#58a6ff"; ctx.lineWidth = 14; ctx.lineCap = "round";
  ctx.beginPath(); ctx.moveTo(bx, by); ctx.lineTo(gx, gy); ctx.stroke();
  ctx.fillStyle = "#e6e9ec";
  ctx.beginPath(); ctx.arc(gx, gy, 12, 0, 2 * Math.PI); ctx.fill();
  ctx.fillStyle = "#30363d"; ctx.fillRect(bx - 30, by, 60, 24);
}

function draw() {
  const w = window.innerWidth, h = window.innerHeight;
  ctx.fillStyle = "#000"; ctx.fillRect(0, 0, w, h);
  if (view.kind === "end") {
    ctx.fillStyle = "#8b949e"; ctx.font = "28px system-ui"; ctx.textAlign = "center";
    ctx.fillText("The session is complete. Thank you!", w / 2, h / 2);
  } else if (paradigm === "seed000") {
    drawSeed000(w, h);
  } else if (paradigm === "seed001") {
    drawSeed001(w, h);
  }
}

function show(event) {
  // what each event draws; state cues are the operator's, not the participant's
  const text = event.text;
  if (event.kind === "end") view = { kind: "end" };
  else if (event.kind === "move") view = { kind: "move", value: Number(text) };
  else if (event.kind === "halt") view = { kind: "blank" };
  else if (text === "fixation" || text === "go") view = { kind: text };
  else if (text.startsWith("feedback/")) {
    view = { kind: "feedback", value: text.slice(9) };
    if (view.value === "hit") tone(880, 200); else if (view.value === "miss") tone(220, 300);
  } else return false;
  draw();
  return true;
}

function at(event) {
  if (!show(event)) return;
  const shown = performance.now();
  window.neurocoachDrawn.push({ id: event.id, text: event.text });
  requestAnimationFrame(() => {
    const frame = performance.now();
    fetch("/api/drawn", {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ id: event.id, text: event.text,
                             delay_ms: Math.max(0, performance.now() - frame) }),
    }).catch(() => {});
    if (event.kind === "move") { // back to the start before the next move
      clearTimeout(homeTimer);
      homeTimer = setTimeout(() => { view = { kind: "home" }; draw(); },
                             Math.max(200, 1000 - (frame - shown)));
    }
  });
}

async function poll() {
  for (;;) {
    const asked = performance.now();
    try {
      const answer = await fetch(`/api/screen?after=${after}`, { cache: "no-store" });
      if (answer.ok) {
        const data = await answer.json();
        if (paradigm !== data.paradigm) {
          paradigm = data.paradigm;
          if (paradigm === "seed001") scene = await (await fetch("/api/scene")).json();
          draw();
        }
        // due_in_ms was counted when the server answered: about half the round trip ago
        const elapsed = (performance.now() - asked) / 2, first = after < 0;
        for (const event of data.events) {
          after = Math.max(after, event.id);
          // opened mid-session: what was due before the page came is not drawn late
          if (first && event.due_in_ms < -elapsed) continue;
          setTimeout(() => at(event), Math.max(0, event.due_in_ms - elapsed));
        }
      }
    } catch (err) { /* the session ended or is restarting: keep asking */ }
    await new Promise((r) => setTimeout(r, 40));
  }
}

window.addEventListener("resize", resize);
resize();
poll();
