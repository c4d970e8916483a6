// stickslip explore: the page. Maps are drawn on a canvas from the server's float32 arrays, one
// pixel a cell, scaled without smoothing (a 1000 x 1000 atlas is one image, not a million
// elements). Every request carries the token the server printed.
"use strict";

const TOKEN = document.querySelector('meta[name="stickslip-token"]').content;
const MARGIN = { left: 58, right: 8, top: 8, bottom: 38 };
const NAN_COLOUR = [191, 191, 191];
const panels = [];
let atlases = [];
let activeCell = null;        // {panel, index, job}

async function api(path, params = {}, body = null) {
  const url = new URL(path, location.origin);
  for (const [k, v] of Object.entries(params)) {
    if (v !== null && v !== undefined) url.searchParams.set(k, v);
  }
  const init = { headers: { "X-Stickslip-Token": TOKEN } };
  if (body !== null) {
    init.method = "POST";
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const r = await fetch(url, init);
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || r.statusText);
  return j;
}

function withToken(path, params) {
  const url = new URL(path, location.origin);
  for (const [k, v] of Object.entries(params)) url.searchParams.set(k, v);
  url.searchParams.set("token", TOKEN);
  return url.pathname + url.search;
}

function floats(b64) {
  const s = atob(b64);
  const u = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new Float32Array(u.buffer);
}

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v;
    else if (k === "background") e.style.background = v;     // CSSOM: the policy refuses style attributes
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function hexRgb(h) {
  return [parseInt(h.slice(1, 3), 16), parseInt(h.slice(3, 5), 16), parseInt(h.slice(5, 7), 16)];
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined || Number.isNaN(v)) return "n/a";
  if (v === 0) return "0";
  const a = Math.abs(v);
  return (a >= 1e4 || a < 1e-3) ? v.toExponential(digits - 1) : Number(v.toPrecision(digits)).toString();
}

// lambda1 with as many digits as its standard error supports
function withError(v, se) {
  if (v === null || Number.isNaN(v)) return "n/a";
  if (se === null || se === undefined || Number.isNaN(se) || se <= 0) return fmt(v);
  const d = Math.max(0, 1 - Math.floor(Math.log10(se)));
  return `${v.toFixed(Math.min(d, 10))} \u00b1 ${se.toPrecision(2)}`;
}

function setStatus(text) { document.getElementById("status").textContent = text; }

// -- colours of a layer

function colourOf(key) {
  if (key.kind === "categories") {
    const table = key.colours.map(hexRgb);
    return (v) => (Number.isNaN(v) || v < 0 || v >= table.length) ? NAN_COLOUR : table[v | 0];
  }
  const lut = key.colours.map(hexRgb);
  const n = lut.length - 1;
  return (v) => {
    if (Number.isNaN(v)) return NAN_COLOUR;
    let t = v < key.vcenter ? 0.5 * (v - key.vmin) / (key.vcenter - key.vmin)
                            : 0.5 + 0.5 * (v - key.vcenter) / (key.vmax - key.vcenter);
    t = Math.min(1, Math.max(0, t));
    return lut[Math.round(t * n)];
  };
}

function legend(key, values) {
  const box = el("div", { class: "legend" });
  if (key.kind === "categories") {
    const present = new Set();
    for (const v of values) if (!Number.isNaN(v)) present.add(v | 0);
    for (const c of [...present].sort((a, b) => a - b)) {
      box.append(el("span", {}, el("span", { class: "sw", background: key.colours[c] }),
                    key.names[c] ?? String(c)));
    }
  } else {
    const bar = el("canvas", { width: 160, height: 10 });
    const ctx = bar.getContext("2d");
    for (let x = 0; x < 160; x++) {
      ctx.fillStyle = key.colours[Math.round(x / 159 * (key.colours.length - 1))];
      ctx.fillRect(x, 0, 1, 10);
    }
    box.append(el("span", {}, `\u03bb\u2081 ${fmt(key.vmin, 2)}`), bar, el("span", {}, `${fmt(key.vmax, 2)} (0 at centre)`));
  }
  return box;
}

// -- a map panel: one atlas (or the difference of two) over one or two swept dimensions

class MapPanel {
  constructor(meta, options = {}) {
    this.meta = meta;
    this.diff = options.difference || null;
    this.swept = meta.swept;
    this.nx = this.swept[0].values.length;
    this.ny = this.swept.length === 2 ? this.swept[1].values.length : 1;
    this.branch = meta.branches.length ? meta.branches[0] : null;
    this.layerName = this.diff ? "agreement" : (meta.layers.includes("lambda1") ? "lambda1" : meta.layers[0]);
    const w = options.width || 480;
    this.w = w;
    this.h = this.swept.length === 2 ? Math.round(Math.min(480, Math.max(240, w * this.ny / this.nx))) : 260;
    this.strip = this.swept.length === 1 ? 16 : 0;
    this.build();
  }

  build() {
    const m = this.meta;
    const title = this.diff ? `${this.diff[0].label} against ${this.diff[1].label}: where they differ`
                            : `${m.label}: ${m.title}`;
    this.root = el("div", { class: "panel", "data-key": this.diff ? `${this.diff[0].key}-${this.diff[1].key}` : m.key });
    this.root.append(el("h2", {}, title));
    const fixed = Object.entries(m.fixed).map(([k, v]) => `${k}=${fmt(v)}`).join(", ");
    const about = [m.model === m.system ? m.system : `${m.model}; ${m.system}`];
    if (fixed) about.push(fixed);
    if (m.continuation) about.push(`${m.continuation} continued branch(es): stable solid, unstable dashed`);
    this.root.append(el("div", { class: "sub" }, about.join("; ")));
    const controls = el("div", { class: "controls" });
    if (!this.diff) {
      const sel = el("select", { "data-role": "layer" });
      for (const name of m.layers) sel.append(el("option", { value: name }, name));
      sel.value = this.layerName;
      sel.addEventListener("change", () => { this.layerName = sel.value; this.draw(); });
      controls.append(el("label", {}, "map ", sel));
      if (m.branches.length) {
        const bs = el("select", { "data-role": "branch" });
        for (const b of m.branches) bs.append(el("option", { value: b }, b));
        bs.addEventListener("change", async () => { this.branch = bs.value; await this.load(); this.draw(); });
        controls.append(el("label", {}, "branch ", bs));
      }
    }
    this.root.append(controls);
    const W = this.w + MARGIN.left + MARGIN.right, H = this.h + this.strip + MARGIN.top + MARGIN.bottom;
    this.root.style.width = `${W}px`;           // titles wrap at the map's width
    this.canvas = el("canvas", { width: W, height: H, class: "map" });
    this.overlay = el("canvas", { width: W, height: H, class: "overlay" });
    this.root.append(el("div", { class: "stack" }, this.canvas, this.overlay));
    this.legendBox = el("div");
    this.root.append(this.legendBox);
    this.overlay.addEventListener("mousemove", (e) => this.onMove(e));
    this.overlay.addEventListener("mouseleave", () => { hideTooltip(); for (const p of panels) p.clearCursor(); });
    this.overlay.addEventListener("mousedown", (e) => this.onDown(e));
    this.overlay.addEventListener("mouseup", (e) => this.onUp(e));
  }

  async load() {
    if (this.diff) {
      const d = await api("/api/difference", { a: this.diff[0].key, b: this.diff[1].key });
      this.layers = { agreement: { values: floats(d.data), key: d.key } };
    } else {
      const h = await api("/api/hover", { atlas: this.meta.key, branch: this.branch });
      this.layers = {};
      for (const [name, l] of Object.entries(h)) this.layers[name] = { values: floats(l.data), key: l.key };
      if (this.swept.length === 1 && this.meta.has_poincare) {
        const names = this.meta.state_names;
        const coord = names[this.meta.poincare_pair[0]];
        // every branch drawn (up blue, down red, as the rendered diagrams); the selector picks the strip's
        this.bif = { coordinate: coord, sets: [] };
        for (const branch of (this.meta.branches.length ? this.meta.branches : [null])) {
          const b = await api("/api/bifurcation", { atlas: this.meta.key, coordinate: coord, branch });
          this.bif.sets.push({ x: floats(b.x), y: floats(b.y), branch });
        }
        if (this.meta.continuation) {
          this.curves = (await api("/api/continuation", { atlas: this.meta.key, coordinate: coord })).curves;
        }
      }
    }
  }

  // plot coordinates of cell index (fractional) and back
  px(i) { return MARGIN.left + (i + 0.5) / this.nx * this.w; }
  py(j) { return MARGIN.top + this.h - (j + 0.5) / this.ny * this.h; }

  draw() {
    const layer = this.layers[this.layerName];
    const ctx = this.canvas.getContext("2d");
    ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    const colour = colourOf(layer.key);
    const nx = this.nx, ny = this.ny;
    const img = new ImageData(nx, ny);
    for (let j = 0; j < ny; j++) {
      for (let i = 0; i < nx; i++) {
        const c = colour(layer.values[j * nx + i]);
        const o = ((ny - 1 - j) * nx + i) * 4;
        img.data[o] = c[0]; img.data[o + 1] = c[1]; img.data[o + 2] = c[2]; img.data[o + 3] = 255;
      }
    }
    const off = el("canvas", { width: nx, height: ny });
    off.getContext("2d").putImageData(img, 0, 0);
    ctx.imageSmoothingEnabled = false;
    if (this.swept.length === 2) {
      ctx.drawImage(off, MARGIN.left, MARGIN.top, this.w, this.h);
    } else {
      ctx.drawImage(off, MARGIN.left, MARGIN.top + this.h, this.w, this.strip);
      this.drawCurve(ctx);
    }
    this.drawAxes(ctx);
    this.legendBox.replaceChildren(legend(layer.key, layer.values));
  }

  drawCurve(ctx) {
    // a 1-D atlas: the bifurcation diagram (stored section points) or lambda1 against the parameter
    let sets;
    if (this.bif) sets = this.bif.sets;
    else if (this.layers.lambda1) sets = [{ x: Float32Array.from(this.swept[0].values), y: this.layers.lambda1.values }];
    else return;
    let lo = Infinity, hi = -Infinity, n = 0;
    for (const set of sets) {
      for (const v of set.y) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); n++; }
    }
    for (const c of this.curves || []) {
      for (const row of c.y) for (const v of row) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
    if (!Number.isFinite(lo)) return;
    if (hi === lo) { hi += 0.5; lo -= 0.5; }
    const pad = 0.04 * (hi - lo);
    this.yRange = [lo - pad, hi + pad];
    const values = this.swept[0].values;
    const idx = (x) => {            // fractional index of a parameter value (the grid is ascending)
      let k = 0;
      while (k < values.length - 2 && values[k + 1] < x) k++;
      const a = values[k], b = values[k + 1] ?? a;
      return b === a ? k : k + (x - a) / (b - a);
    };
    const Y = (v) => MARGIN.top + this.h * (1 - (v - this.yRange[0]) / (this.yRange[1] - this.yRange[0]));
    this.drawBranches(ctx, idx, Y);
    const colours = { up: "rgba(31, 119, 180, 0.6)", down: "rgba(214, 39, 40, 0.6)" };
    const r = n < 5000 ? 1.6 : 0.65;           // dots: visible when few, a cloud when many
    for (const set of sets) {
      ctx.fillStyle = colours[set.branch] || "rgba(20, 20, 20, 0.55)";
      let last = NaN, li = 0;
      for (let k = 0; k < set.x.length; k++) {
        if (!Number.isFinite(set.y[k])) continue;
        if (set.x[k] !== last) { last = set.x[k]; li = idx(set.x[k]); }
        const X = this.px(li), Y = MARGIN.top + this.h * (1 - (set.y[k] - this.yRange[0]) / (this.yRange[1] - this.yRange[0]));
        ctx.fillRect(X - r, Y - r, 2 * r, 2 * r);
      }
    }
  }

  // continued branches (stickslip continue): stable solid, unstable dashed, one line per crossing
  drawBranches(ctx, idx, Y) {
    const palette = ["#111", "#2ca02c", "#9467bd", "#8c564b", "#bcbd22"];
    ctx.save();
    ctx.beginPath();
    ctx.rect(MARGIN.left, MARGIN.top, this.w, this.h);
    ctx.clip();                          // a branch may run past the atlas's grid
    (this.curves || []).forEach((c, b) => {
      ctx.strokeStyle = palette[b % palette.length];
      ctx.lineWidth = 1.4;
      for (const row of c.y) {
        for (let k = 1; k < c.x.length; k++) {
          if (row[k - 1] === null || row[k] === null || c.x[k] === null || c.x[k - 1] === null) continue;
          ctx.setLineDash(c.stable[k] && c.stable[k - 1] ? [] : [5, 4]);
          ctx.beginPath();
          ctx.moveTo(this.px(idx(c.x[k - 1])), Y(row[k - 1]));
          ctx.lineTo(this.px(idx(c.x[k])), Y(row[k]));
          ctx.stroke();
        }
      }
      ctx.setLineDash([]);
    });
    ctx.restore();
  }

  drawAxes(ctx) {
    ctx.strokeStyle = "#444"; ctx.fillStyle = "#222"; ctx.font = "11px system-ui, sans-serif";
    ctx.strokeRect(MARGIN.left, MARGIN.top, this.w, this.h + this.strip);
    const tick = (axis, n) => {
      const vals = this.swept[axis].values;
      const k = Math.min(6, vals.length);
      const out = [];
      for (let t = 0; t < k; t++) out.push(Math.round(t * (vals.length - 1) / Math.max(1, k - 1)));
      return out;
    };
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    const yAxis = MARGIN.top + this.h + this.strip;
    for (const i of tick(0)) {
      const X = this.px(i);
      ctx.beginPath(); ctx.moveTo(X, yAxis); ctx.lineTo(X, yAxis + 4); ctx.stroke();
      ctx.fillText(fmt(this.swept[0].values[i], 3), X, yAxis + 5);
    }
    ctx.fillText(this.swept[0].name + (this.swept[0].log ? " (log)" : ""), MARGIN.left + this.w / 2, yAxis + 20);
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    if (this.swept.length === 2) {
      for (const j of tick(1)) {
        const Y = this.py(j);
        ctx.beginPath(); ctx.moveTo(MARGIN.left - 4, Y); ctx.lineTo(MARGIN.left, Y); ctx.stroke();
        ctx.fillText(fmt(this.swept[1].values[j], 3), MARGIN.left - 6, Y);
      }
      this.axisTitle(ctx, this.swept[1].name + (this.swept[1].log ? " (log)" : ""));
    } else if (this.yRange) {
      for (let t = 0; t <= 4; t++) {
        const v = this.yRange[0] + t / 4 * (this.yRange[1] - this.yRange[0]);
        const Y = MARGIN.top + this.h * (1 - t / 4);
        ctx.fillText(fmt(v, 3), MARGIN.left - 6, Y);
      }
      this.axisTitle(ctx, this.bif ? this.bif.coordinate : "\u03bb\u2081");
    }
  }

  axisTitle(ctx, text) {
    ctx.save();
    ctx.translate(12, MARGIN.top + this.h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = "center";
    ctx.fillText(text, 0, 0);
    ctx.restore();
  }

  indexAt(e) {
    const r = this.overlay.getBoundingClientRect();
    const x = e.clientX - r.left, y = e.clientY - r.top;
    const i = Math.floor((x - MARGIN.left) / this.w * this.nx);
    let j = 0;
    if (this.swept.length === 2) j = Math.floor((MARGIN.top + this.h - y) / this.h * this.ny);
    else if (y < MARGIN.top || y > MARGIN.top + this.h + this.strip) return null;
    if (i < 0 || i >= this.nx || j < 0 || j >= this.ny) return null;
    return this.swept.length === 2 ? [i, j] : [i];
  }

  values(index) { return Object.fromEntries(this.swept.map((s, k) => [s.name, s.values[index[k]]])); }

  cellText(index) {
    const flat = index.length === 2 ? index[1] * this.nx + index[0] : index[0];
    const lines = [this.swept.map((s, k) => `${s.name} = ${fmt(s.values[index[k]], 6)}`).join(", ")];
    const L = this.layers;
    if (this.diff) {
      const v = L.agreement.values[flat];
      lines.push(`cells: ${L.agreement.key.names[v | 0] ?? "n/a"}`);
      return lines.join("\n");
    }
    if (L.regime) {
      const r = L.regime.key.names[L.regime.values[flat] | 0];
      const p = L.period ? L.period.values[flat] : 0;
      lines.push(`regime ${r}` + (p > 0 ? `, period ${p}` : ""));
    }
    if (L.lambda1) {
      const se = L.lambda1_stderr ? L.lambda1_stderr.values[flat] : NaN;
      lines.push(`\u03bb\u2081 = ${withError(L.lambda1.values[flat], se)}`);
    }
    if (L.status) lines.push(`status ${L.status.key.names[L.status.values[flat] | 0]}`);
    return lines.join("\n");
  }

  onMove(e) {
    const index = this.indexAt(e);
    if (this.dragFrom && index) { this.dragTo = index; this.drawOverlay(); }
    if (!index) { hideTooltip(); return; }
    showTooltip(e, this.cellText(index));
    const at = this.values(index);
    for (const p of panels) {
      if (p === this) { p.cursor = index; p.drawOverlay(); } else p.cursorAt(at);
    }
  }

  cursorAt(at) {
    if (!this.swept.every((s) => s.name in at)) { this.clearCursor(); return; }
    this.cursor = this.swept.map((s) => {
      let best = 0;
      for (let k = 1; k < s.values.length; k++) {
        if (Math.abs(s.values[k] - at[s.name]) < Math.abs(s.values[best] - at[s.name])) best = k;
      }
      return best;
    });
    this.drawOverlay();
  }

  clearCursor() { this.cursor = null; this.drawOverlay(); }

  drawOverlay() {
    this.root.dataset.cursor = this.cursor ? this.cursor.join(",") : "";    // read by the tests
    const ctx = this.overlay.getContext("2d");
    ctx.clearRect(0, 0, this.overlay.width, this.overlay.height);
    const sel = activeCell && activeCell.panel === this ? activeCell.index : null;
    ctx.lineWidth = 1;
    for (const [index, colour] of [[this.cursor, "rgba(0,0,0,0.7)"], [sel, "#e6007e"]]) {
      if (!index) continue;
      const X = this.px(index[0]);
      ctx.strokeStyle = colour;
      ctx.beginPath(); ctx.moveTo(X, MARGIN.top); ctx.lineTo(X, MARGIN.top + this.h + this.strip); ctx.stroke();
      if (index.length === 2) {
        const Y = this.py(index[1]);
        ctx.beginPath(); ctx.moveTo(MARGIN.left, Y); ctx.lineTo(MARGIN.left + this.w, Y); ctx.stroke();
      }
    }
    if (this.dragFrom && this.dragTo) {
      const [a, b] = this.boxIndices();
      ctx.strokeStyle = "#e6007e"; ctx.lineWidth = 2; ctx.setLineDash([5, 3]);
      const x0 = this.px(a[0] - 0.5), x1 = this.px(b[0] + 0.5);
      const y0 = this.swept.length === 2 ? this.py(b[1] + 0.5) : MARGIN.top;
      const y1 = this.swept.length === 2 ? this.py(a[1] - 0.5) : MARGIN.top + this.h + this.strip;
      ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
      ctx.setLineDash([]);
    }
  }

  boxIndices() {
    const a = this.dragFrom.map((v, k) => Math.min(v, this.dragTo[k]));
    const b = this.dragFrom.map((v, k) => Math.max(v, this.dragTo[k]));
    return [a, b];
  }

  onDown(e) {
    const index = this.indexAt(e);
    if (!index || this.diff) { this.dragFrom = null; return; }
    this.dragFrom = index; this.dragTo = index;
    e.preventDefault();
  }

  onUp(e) {
    const index = this.indexAt(e);
    const from = this.dragFrom;
    this.dragFrom = null;
    if (this.diff) { if (index) showCell(panelOf(this.diff[0].key), index); return; }
    if (!from || !index) { this.drawOverlay(); return; }
    const moved = from.some((v, k) => v !== index[k]);
    if (!moved) { showCell(this, index); return; }
    this.dragFrom = from; this.dragTo = index;
    const [a, b] = this.boxIndices();
    this.dragFrom = null;
    this.boxSel = [a, b];
    this.drawOverlay();
    showBox(this, a, b);
  }
}

function panelOf(key) { return panels.find((p) => !p.diff && p.meta.key === key); }

function showTooltip(e, text) {
  const t = document.getElementById("tooltip");
  t.textContent = text;
  t.hidden = false;
  t.style.left = `${e.clientX + 14}px`;
  t.style.top = `${e.clientY + 12}px`;
}

function hideTooltip() { document.getElementById("tooltip").hidden = true; }

// -- one cell: stored at once, then recomputed

function row(name, value) { return el("tr", {}, el("td", {}, name), el("td", {}, value)); }

function drawPoints(canvas, points, pair, names) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height, m = 34;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  ctx.strokeStyle = "#444"; ctx.strokeRect(m, 6, W - m - 6, H - m - 6);
  ctx.fillStyle = "#222"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
  ctx.fillText(names[pair[0]], m + (W - m) / 2, H - 8);
  ctx.save(); ctx.translate(10, H / 2); ctx.rotate(-Math.PI / 2); ctx.fillText(names[pair[1]], 0, 0); ctx.restore();
  if (!points.length) { ctx.fillText("no section points stored", W / 2, H / 2); return; }
  const xs = points.map((p) => p[pair[0]]), ys = points.map((p) => p[pair[1]]);
  const span = (v) => { let lo = Math.min(...v), hi = Math.max(...v); if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; } return [lo, hi]; };
  const [x0, x1] = span(xs), [y0, y1] = span(ys);
  ctx.fillStyle = "#d62728";
  for (let k = 0; k < xs.length; k++) {
    const X = m + 6 + (xs[k] - x0) / (x1 - x0) * (W - m - 18);
    const Y = H - m - 6 - (ys[k] - y0) / (y1 - y0) * (H - m - 18);
    ctx.fillRect(X - 1.5, Y - 1.5, 3, 3);
  }
  ctx.fillStyle = "#222"; ctx.textAlign = "left";
  ctx.fillText(`${fmt(x0, 3)} .. ${fmt(x1, 3)}`, m + 4, H - m + 12);
  ctx.textAlign = "right"; ctx.fillText(`${fmt(y0, 3)} .. ${fmt(y1, 3)}`, W - 8, 18);
}

async function showCell(panel, index) {
  if (!panel) return;
  activeCell = { panel, index, job: null };
  for (const p of panels) p.drawOverlay();
  const side = document.getElementById("cell");
  const m = panel.meta;
  side.replaceChildren(el("div", { class: "panel" }, el("h2", {}, `${m.label}: ${panel.swept.map((s, k) => `${s.name} = ${fmt(s.values[index[k]], 6)}`).join(", ")}`),
                                 el("p", {}, "reading the stored cell\u2026")));
  let c;
  try {
    c = await api("/api/cell", { atlas: m.key, index: index.join(","), branch: panel.branch });
  } catch (err) { side.querySelector("p").textContent = `error: ${err.message}`; return; }
  if (activeCell.index !== index) return;
  const t = el("table", { id: "stored" });
  t.append(row("regime", c.regime + (c.period ? `, period ${c.period}` : "")));
  if ("lambda_max" in c) t.append(row("\u03bb\u2081", withError(c.lambda_max, c.lambda_max_stderr)));
  if (c.spectrum) t.append(row("spectrum", c.spectrum.map((v, k) => withError(v, c.spectrum_stderr[k])).join(", ")));
  if ("kaplan_yorke" in c) t.append(row("Kaplan-Yorke", fmt(c.kaplan_yorke)));
  if (c.cycle_time !== null) t.append(row("cycle", `T = ${fmt(c.cycle_time, 8)}, |Floquet| ${c.floquet.map((v) => fmt(v, 3)).join(", ")}`));
  if (c.stick_fraction) t.append(row("stick fraction", c.stick_fraction.map((v) => fmt(v, 3)).join(", ")));
  t.append(row("status", c.status + (c.message ? ` (${c.message})` : "")));
  t.append(row("crossings", String(c.n_crossings)));
  t.append(row("x_start", c.x_start.map((v) => fmt(v, 6)).join(", ")));
  t.append(row("parameters", Object.entries(c.params).map(([k, v]) => `${k}=${fmt(v, 6)}`).join(", ")));
  const box = side.firstChild;
  box.replaceChildren(box.firstChild, el("div", { class: "sub" }, "stored in the atlas"), t);
  if (c.poincare) {
    const cv = el("canvas", { width: 400, height: 230, id: "stored-poincare" });
    const span = c.poincare_t.length ? `, t = ${fmt(c.poincare_t[0], 5)} .. ${fmt(c.poincare_t[1], 5)}` : "";
    box.append(el("div", { class: "sub" }, `section points stored: ${c.poincare.length} of ${c.n_crossings} crossings${span}`), cv);
    drawPoints(cv, c.poincare, m.poincare_pair, m.state_names);
  }
  const status = el("p", { id: "recompute-status" }, "recomputing from the stored scene\u2026");
  const cancel = el("button", { id: "cancel" }, "cancel");
  const figures = el("div", { id: "figures" });
  box.append(el("div", { class: "sub" }, "recomputed"), status, cancel, figures);
  let job;
  try {
    job = await api("/api/recompute", {}, { atlas: m.key, index, branch: panel.branch });
  } catch (err) { status.textContent = `error: ${err.message}`; return; }
  activeCell.job = job.id;
  cancel.addEventListener("click", async () => { await api("/api/cancel", {}, { id: job.id }); });
  while (activeCell && activeCell.job === job.id) {
    job = await api("/api/job", { id: job.id });
    if (job.state === "queued" || job.state === "running") {
      status.textContent = `recomputing from the stored scene\u2026 ${job.state}, ${job.elapsed_s.toFixed(1)} s`;
      await new Promise((r) => setTimeout(r, 400));
      continue;
    }
    cancel.remove();
    if (job.state === "cancelled") { status.textContent = "cancelled"; return; }
    const res = job.result;
    if (!res.ok) { status.textContent = `the recomputation failed: ${res.error}`; return; }
    if (res.same) {
      status.className = "same";
      status.textContent = `recomputed: bitwise the stored result (every variable but the wall time), ${job.elapsed_s.toFixed(1)} s`;
    } else {
      status.className = "differs";
      status.textContent = `recomputed: differs from the stored result in ${res.differences.map((d) => d.name).join(", ")}`;
      const dt = el("table", { id: "differences" });
      for (const d of res.differences) dt.append(row(d.name, `stored ${JSON.stringify(d.stored)}, recomputed ${JSON.stringify(d.recomputed)}` + (d.max_abs !== undefined ? `, max |diff| ${fmt(d.max_abs)}` : "")));
      figures.append(dt);
    }
    for (const name of res.figures) {
      figures.append(el("img", { alt: name, "data-figure": name, src: withToken("/api/figure", { job: job.id, name }) }));
    }
    return;
  }
}

// -- a box: a finer scene

function showBox(panel, a, b) {
  const side = document.getElementById("box");
  const m = panel.meta;
  const box = {}, num = {};
  const form = el("div", { class: "panel", id: "box-form" }, el("h2", {}, `A finer scene over a box of ${m.label}`));
  const t = el("table");
  panel.swept.forEach((s, k) => {
    box[s.name] = [s.values[a[k]], s.values[b[k]]];
    const input = el("input", { type: "number", min: 2, max: 1000, value: Math.min(201, Math.max(11, 4 * (b[k] - a[k] + 1))), "data-dim": s.name, size: 5 });
    num[s.name] = input;
    t.append(row(s.name, el("span", {}, `${fmt(box[s.name][0], 6)} .. ${fmt(box[s.name][1], 6)}, points `, input)));
  });
  const run = el("input", { type: "checkbox", id: "box-run" });
  const write = el("button", { id: "box-write" }, "write the scene");
  const out = el("div", { id: "box-result" });
  form.append(t, el("label", {}, run, " and compute it now (one process, in the background)"), write, out);
  side.replaceChildren(form);
  write.addEventListener("click", async () => {
    const counts = Object.fromEntries(Object.entries(num).map(([k, i]) => [k, parseInt(i.value, 10)]));
    let r;
    try {
      r = await api("/api/box", {}, { atlas: m.key, box, num: counts, run: run.checked });
    } catch (err) { out.replaceChildren(el("p", { class: "differs" }, `refused: ${err.message}`)); return; }
    out.replaceChildren(el("p", {}, `wrote ${r.scene} (${r.n_points} points). Compute it with`),
                        el("pre", { id: "box-commands" }, r.commands.join("\n") + `\n# or on 2 ranks: ${r.mpi}`));
    if (!r.job) return;
    const st = el("p", { id: "box-status" }, "computing\u2026");
    out.append(st);
    let job = r.job;
    while (job.state === "queued" || job.state === "running") {
      await new Promise((res) => setTimeout(res, 700));
      job = await api("/api/job", { id: job.id });
      st.textContent = `computing\u2026 ${job.state}, ${job.elapsed_s.toFixed(0)} s`;
    }
    if (job.state === "done") { st.textContent = "the atlas exists: reloading"; setTimeout(() => location.reload(), 500); }
    else st.textContent = `the sweep ${job.state}: ${job.result ? job.result.error : ""}`;
  });
}

// -- start

async function main() {
  const t0 = performance.now();
  let info;
  try { info = await api("/api/atlases"); } catch (err) { setStatus(`error: ${err.message}`); return; }
  atlases = info.atlases;
  const maps = document.getElementById("maps");
  const width = atlases.length + info.pairs.length > 1 ? 360 : 480;     // two side by side
  for (const meta of atlases) panels.push(new MapPanel(meta, { width }));
  for (const [a, b] of info.pairs) {
    const ma = atlases.find((x) => x.key === a), mb = atlases.find((x) => x.key === b);
    panels.push(new MapPanel(ma, { difference: [ma, mb], width }));
  }
  for (const p of panels) maps.append(p.root);
  await Promise.all(panels.map((p) => p.load()));
  for (const p of panels) p.draw();
  const cells = atlases.reduce((s, m) => s + m.n_cells, 0);
  setStatus(`${atlases.length} atlas(es), ${cells} cells; ready in ${((performance.now() - t0) / 1000).toFixed(2)} s; scenes go to ${info.scenes_dir}`);
  document.body.dataset.ready = "1";
}

main();
