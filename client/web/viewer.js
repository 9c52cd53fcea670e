// client/web/viewer.js: draws the newest frame from the viewer (GET /frame, long poll), shows
// the status line, and steers through POST /request (orbit/zoom by mouse, mode, colour-by).
"use strict";

const canvas = document.getElementById("frame");
const context = canvas.getContext("2d");
const statusLine = document.getElementById("status");
const message = document.getElementById("message");
const selects = {mode: document.getElementById("mode"),
                 color_by: document.getElementById("color_by"),
                 colormap: document.getElementById("colormap")};
const ORBIT_DEG_PER_PIXEL = 0.4;
const ZOOM_PER_WHEEL_UNIT = 0.0015;  // a wheel notch (100 units) zooms by about 16 %
let serial = 0;                       // the last frame drawn, as the viewer counts them

function sleep(ms) { return new Promise(resolve => setTimeout(resolve, ms)); }

function show(text, ok) {
  message.textContent = text;
  message.className = ok ? "ok" : "error";
}

// One request through the viewer; resolves to the server's reply (error, code, message...).
async function request(body) {
  try {
    const r = await fetch("/request", {method: "POST",
                                       headers: {"Content-Type": "application/json"},
                                       body: JSON.stringify(body)});
    return await r.json();
  } catch (e) {
    return {error: -1, code: "unreachable", message: "the viewer does not answer"};
  }
}

function report(reply, what) {
  if (reply.error === 0) show(what + ": ok", true);
  else show(what + ": error " + reply.error + " " + reply.code +
            (reply.message ? " — " + reply.message : ""), false);
}

// Steering: changes made while a "set" is in flight are merged into the next one, so a drag
// never queues more than one request behind the viewer.
const queued = {orbit: [0, 0], zoom: 1, params: {}};
let inFlight = false;

function steer(params) {
  Object.assign(queued.params, params);
  flush();
}

async function flush() {
  if (inFlight) return;
  const params = Object.assign({}, queued.params);
  if (queued.orbit[0] !== 0 || queued.orbit[1] !== 0) params.orbit = queued.orbit;
  if (queued.zoom !== 1) params.zoom = Math.min(100, Math.max(0.01, queued.zoom));
  if (Object.keys(params).length === 0) return;
  queued.orbit = [0, 0]; queued.zoom = 1; queued.params = {};
  inFlight = true;
  const reply = await request({type: "set", params: params});
  inFlight = false;
  report(reply, "set " + Object.keys(params).join(", "));
  flush();
}

let drag = null;
canvas.addEventListener("pointerdown", e => {
  drag = {x: e.clientX, y: e.clientY};
  canvas.setPointerCapture(e.pointerId);
  canvas.classList.add("dragging");
});
canvas.addEventListener("pointermove", e => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag = {x: e.clientX, y: e.clientY};
  const az = queued.orbit[0] - dx * ORBIT_DEG_PER_PIXEL;
  const el = queued.orbit[1] + dy * ORBIT_DEG_PER_PIXEL;
  queued.orbit = [Math.max(-360, Math.min(360, az)), Math.max(-180, Math.min(180, el))];
  flush();
});
function endDrag() { drag = null; canvas.classList.remove("dragging"); }
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
canvas.addEventListener("wheel", e => {
  e.preventDefault();
  queued.zoom *= Math.exp(-e.deltaY * ZOOM_PER_WHEEL_UNIT);
  flush();
}, {passive: false});

for (const [key, select] of Object.entries(selects))
  select.addEventListener("change", () => steer({[key]: select.value}));
document.getElementById("auto_camera").addEventListener("click", () => steer({camera: "auto"}));
document.getElementById("release").addEventListener("click", async () =>
  report(await request({type: "release"}), "release"));
document.getElementById("snapshot").addEventListener("click", async () => {
  const reply = await request({type: "snapshot"});
  report(reply, "snapshot");
  if (reply.error === 0 && reply.snapshot) {
    const a = document.createElement("a");
    a.href = reply.snapshot;
    a.download = "";
    document.body.appendChild(a);
    a.click();
    a.remove();
  }
});

// The colour-by choices and the current values come from the server's "list" reply.
async function fillControls() {
  const reply = await request({type: "list"});
  if (reply.error !== 0) { report(reply, "list"); return false; }
  const colorBy = selects.color_by;
  for (const name of reply.attributes || []) {
    if ([...colorBy.options].some(o => o.value === name)) continue;
    colorBy.add(new Option(name, name));
  }
  for (const p of reply.params || [])
    if (selects[p.name] && p.value !== undefined) selects[p.name].value = p.value || "none";
  return true;
}

function statusText(s) {
  if (!s.joined) {
    const silent = s.silent_s === null ? "no answer yet" : "silent for " + s.silent_s + " s";
    return s.endpoint + ": joining (" + silent + ")";
  }
  const parts = ["step " + s.step, "frame " + s.frame_id, s.fps.toFixed(1) + " fps"];
  if (s.latency_ms !== null) parts.push("latency " + Math.round(s.latency_ms) + " ms");
  if (s.width) parts.push(s.width + "×" + s.height + " " + s.encoding);
  if (s.dropped) parts.push(s.dropped + " dropped");
  parts.push((s.steering ? "steering" : "watching") + " as client " + s.client);
  return parts.join(" · ");
}

async function draw(response) {
  const header = JSON.parse(response.headers.get("X-Fluidray-Frame"));
  const status = JSON.parse(response.headers.get("X-Fluidray-Status"));
  const bytes = await response.arrayBuffer();
  // A reduced frame (sent first after a steering change) is drawn scaled up into the canvas
  // of the full-size frames; the full one follows.
  const scaled = header.reduced === true && serial > 0;
  if (!scaled && (canvas.width !== header.width || canvas.height !== header.height)) {
    canvas.width = header.width;
    canvas.height = header.height;
  }
  let bitmap;
  if (header.encoding === "raw") {
    const pixels = new Uint8ClampedArray(bytes);
    if (pixels.length !== 4 * header.width * header.height) throw new Error("raw frame size");
    const image = new ImageData(pixels, header.width, header.height);
    if (!scaled) context.putImageData(image, 0, 0);
    else bitmap = await createImageBitmap(image);
  } else {
    const type = header.encoding === "png" ? "image/png" : "image/jpeg";
    bitmap = await createImageBitmap(new Blob([bytes], {type: type}));
  }
  if (bitmap) {
    context.drawImage(bitmap, 0, 0, canvas.width, canvas.height);
    bitmap.close();
  }
  serial = Number(response.headers.get("X-Fluidray-Serial"));
  document.getElementById("waiting").hidden = true;
  statusLine.textContent = statusText(status);
  for (const [key, select] of Object.entries(selects))
    if (document.activeElement !== select && header[key] !== undefined)
      select.value = header[key] || "none";
}

// Endless by design: each pass waits on the viewer (at most 2 s) or backs off for 1 s.
async function frameLoop() {
  let filled = false;
  for (;;) {
    try {
      if (!filled) filled = await fillControls();
      const response = await fetch("/frame?after=" + serial, {cache: "no-store"});
      if (response.status === 200) {
        await draw(response);
        // At most one frame per display refresh; a hidden tab stops asking.
        await new Promise(resolve => requestAnimationFrame(resolve));
      } else {
        if (response.status === 204)
          statusLine.textContent = statusText(await (await fetch("/status")).json());
        else
          await sleep(1000);
      }
    } catch (e) {
      statusLine.textContent = "the viewer does not answer (" + e.message + ")";
      await sleep(1000);
    }
  }
}

frameLoop();
