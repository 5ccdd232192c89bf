// rbdgen player: a canvas-2D perspective renderer (painter's algorithm) of
// the motion in the page's data element. World axes: z up, ground at D.ground.
// URL parameters: t=SECONDS (start time), paused=1 (start paused),
// az, el (camera angles, degrees), dist (camera distance, m).
(function () {
  "use strict";
  const status = document.getElementById("status");
  function fail(msg) {
    status.dataset.status = "error: " + msg;
    status.textContent = "error: " + msg;
  }
  window.addEventListener("error", (e) => fail(String(e.message)));
  try {
    main();
  } catch (e) {
    fail(String((e && e.stack) || e));
  }

  function main() {
    const D = JSON.parse(document.getElementById("data").textContent);
    const N = D.times.length;
    const NB = D.bodies.length;
    const T0 = D.times[0];
    const T1 = D.times[N - 1];
    const S = D.scale;
    const canvas = document.getElementById("view");
    const ctx = canvas.getContext("2d");
    const shadowCanvas = document.createElement("canvas");
    const sctx = shadowCanvas.getContext("2d");
    const slider = document.getElementById("slider");
    const playBtn = document.getElementById("play");
    const speedSel = document.getElementById("speed");
    const forcesBox = document.getElementById("forces");
    const followBox = document.getElementById("follow");
    const timeEl = document.getElementById("time");
    const phaseEl = document.getElementById("phase");
    document.title = D.title + " \u2014 rbdgen player";

    const P = new URLSearchParams(location.search);
    const num = (k, d) => {
      const v = parseFloat(P.get(k));
      return Number.isFinite(v) ? v : d;
    };
    let t = Math.min(Math.max(num("t", T0), T0), T1);
    let playing = P.get("paused") !== "1" && T1 > T0;
    const cam = {
      az: (num("az", -62) * Math.PI) / 180,
      el: (num("el", 18) * Math.PI) / 180,
      dist: num("dist", 2.0 * S),
      target: [0, 0, 0],
    };
    const LIGHT = norm([-0.35, -0.55, 0.76]);
    const PHASE_COLORS = ["#4e79a7", "#f28e2b", "#59a14f", "#b07aa1", "#edc948", "#76b7b2", "#ff9da7", "#9c755f"];

    slider.min = T0;
    slider.max = T1;
    slider.step = "any";
    slider.value = t;

    // ---------- small vector helpers ----------
    function norm(a) {
      const l = Math.hypot(a[0], a[1], a[2]) || 1;
      return [a[0] / l, a[1] / l, a[2] / l];
    }
    function sub(a, b) {
      return [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    }
    function dot(a, b) {
      return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    }
    function cross(a, b) {
      return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    }
    // m: rotation rows (9) then origin (3)
    function apply(m, p) {
      return [
        m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[9],
        m[3] * p[0] + m[4] * p[1] + m[5] * p[2] + m[10],
        m[6] * p[0] + m[7] * p[1] + m[8] * p[2] + m[11],
      ];
    }
    function rotate(m, v) {
      return [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
      ];
    }
    function compose(a, b) {
      const m = new Array(12);
      for (let i = 0; i < 3; i++) {
        for (let j = 0; j < 3; j++) {
          m[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
        m[9 + i] = a[3 * i] * b[9] + a[3 * i + 1] * b[10] + a[3 * i + 2] * b[11] + a[9 + i];
      }
      return m;
    }
    function shade(hex, k) {
      const n = parseInt(hex.slice(1), 16);
      const c = [(n >> 16) & 255, (n >> 8) & 255, n & 255].map((x) => Math.round(Math.min(255, x * k)));
      return "rgb(" + c[0] + "," + c[1] + "," + c[2] + ")";
    }

    // ---------- time ----------
    // the last frame at or before `time` (after an impact: the post-impact one)
    function frameAt(time) {
      let lo = 0;
      let hi = N - 1;
      while (lo < hi) {
        const mid = (lo + hi + 1) >> 1;
        if (D.times[mid] <= time) lo = mid;
        else hi = mid - 1;
      }
      return lo;
    }
    function poseAt(time) {
      const k = frameAt(time);
      const a = D.poses[k];
      if (k + 1 >= N || D.times[k + 1] <= D.times[k]) return { k, pose: a };
      const s = Math.min(1, Math.max(0, (time - D.times[k]) / (D.times[k + 1] - D.times[k])));
      const b = D.poses[k + 1];
      const pose = new Array(a.length);
      for (let i = 0; i < a.length; i++) pose[i] = a[i] + s * (b[i] - a[i]);
      return { k, pose };
    }
    function bodyPose(pose, i) {
      return pose.slice(12 * i, 12 * i + 12);
    }

    // ---------- camera ----------
    let W = 0;
    let H = 0;
    let focal = 1;
    let eye = [0, 0, 0];
    let right = [1, 0, 0];
    let up = [0, 0, 1];
    let fwd = [0, 1, 0];
    const NEAR = 0.02;
    function setCamera() {
      const ce = Math.cos(cam.el);
      const dir = [ce * Math.cos(cam.az), ce * Math.sin(cam.az), Math.sin(cam.el)];
      eye = [cam.target[0] + cam.dist * dir[0], cam.target[1] + cam.dist * dir[1], cam.target[2] + cam.dist * dir[2]];
      fwd = norm(sub(cam.target, eye));
      right = norm(cross(fwd, [0, 0, 1]));
      up = cross(right, fwd);
      focal = H / (2 * Math.tan((38 * Math.PI) / 360));
    }
    function toCam(p) {
      const d = sub(p, eye);
      return [dot(d, right), dot(d, up), dot(d, fwd)];
    }
    function proj(c) {
      return [W / 2 + (focal * c[0]) / c[2], H / 2 - (focal * c[1]) / c[2]];
    }
    // a polygon (camera coordinates) clipped to z >= NEAR, projected
    function clipPoly(cs) {
      const out = [];
      for (let i = 0; i < cs.length; i++) {
        const a = cs[i];
        const b = cs[(i + 1) % cs.length];
        const ina = a[2] >= NEAR;
        const inb = b[2] >= NEAR;
        if (ina) out.push(a);
        if (ina !== inb) {
          const s = (NEAR - a[2]) / (b[2] - a[2]);
          out.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), NEAR]);
        }
      }
      return out.map(proj);
    }
    function clipSeg(a, b) {
      if (a[2] < NEAR && b[2] < NEAR) return null;
      if (a[2] < NEAR || b[2] < NEAR) {
        const s = (NEAR - a[2]) / (b[2] - a[2]);
        const c = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), NEAR];
        if (a[2] < NEAR) a = c;
        else b = c;
      }
      return [proj(a), proj(b)];
    }
    function fillPoly(g, pts) {
      if (pts.length < 3) return false;
      g.beginPath();
      g.moveTo(pts[0][0], pts[0][1]);
      for (let i = 1; i < pts.length; i++) g.lineTo(pts[i][0], pts[i][1]);
      g.closePath();
      g.fill();
      return true;
    }

    // ---------- scene ----------
    // faces of a box / cylinder in its shape frame: [corners, outward normal];
    // a box's sides are cut into near-square tiles, so that the painter's
    // order (by tile centre) holds next to the joints at their edges
    function boxFaces(h) {
      const f = [];
      const small = Math.max(Math.min(h[0], h[1], h[2]), 1e-6);
      for (let ax = 0; ax < 3; ax++) {
        for (const sgn of [-1, 1]) {
          const u = (ax + 1) % 3;
          const v = (ax + 2) % 3;
          const nu = Math.min(8, Math.max(1, Math.round(h[u] / small)));
          const nv = Math.min(8, Math.max(1, Math.round(h[v] / small)));
          const n = [0, 0, 0];
          n[ax] = sgn;
          for (let i = 0; i < nu; i++) {
            for (let j = 0; j < nv; j++) {
              const corners = [];
              for (const [a, b] of [[i, j], [i + 1, j], [i + 1, j + 1], [i, j + 1]]) {
                const p = [0, 0, 0];
                p[ax] = sgn * h[ax];
                p[u] = (2 * a / nu - 1) * h[u];
                p[v] = (2 * b / nv - 1) * h[v];
                corners.push(p);
              }
              f.push([corners, n, nu * nv > 1]);
            }
          }
        }
      }
      return f;
    }
    function cylFaces(r, l) {
      const f = [];
      const K = 16;
      const ring = (z) => Array.from({ length: K }, (_, i) => [r * Math.cos((2 * Math.PI * i) / K), r * Math.sin((2 * Math.PI * i) / K), z]);
      const top = ring(l);
      const bot = ring(-l);
      for (let i = 0; i < K; i++) {
        const j = (i + 1) % K;
        const a = (2 * Math.PI * (i + 0.5)) / K;
        f.push([[bot[i], bot[j], top[j], top[i]], [Math.cos(a), Math.sin(a), 0]]);
      }
      f.push([top, [0, 0, 1]]);
      f.push([bot.slice().reverse(), [0, 0, -1]]);
      return f;
    }
    const meshes = D.bodies.map((b) =>
      b.shapes.map((s) => (s.k === "box" ? boxFaces(s.h) : s.k === "cyl" ? cylFaces(s.r, s.l) : null))
    );

    function draw() {
      const { k, pose } = poseAt(t);
      if (followBox.checked && NB > 0) {
        const m = bodyPose(pose, 0);
        cam.target = [m[9], m[10], D.ground + 0.45 * (m[11] - D.ground) + 0.1 * S];
      }
      setCamera();
      const sky = ctx.createLinearGradient(0, 0, 0, H);
      sky.addColorStop(0, "#dfe7f1");
      sky.addColorStop(1, "#f7f8fa");
      ctx.fillStyle = sky;
      ctx.fillRect(0, 0, W, H);
      drawGround();
      const items = [];
      const shadows = [];
      for (let i = 0; i < NB; i++) {
        const m = bodyPose(pose, i);
        const body = D.bodies[i];
        body.shapes.forEach((s, j) => addShape(items, shadows, m, s, meshes[i][j], s.col || body.color));
      }
      drawShadows(shadows);
      items.sort((a, b) => b.z - a.z);
      for (const it of items) it.draw();
      if (forcesBox.checked) drawForces(D.forces[k]);
      drawOverlay(k);
      const ph = D.phases[D.phase[k]] || "";
      timeEl.textContent = "t = " + t.toFixed(3) + " s / " + T1.toFixed(3);
      phaseEl.textContent = ph + (D.impact[k] ? " (impact)" : "");
      slider.value = t;
      status.dataset.t = t.toFixed(4);
      status.dataset.frame = String(k);
      status.dataset.phase = ph;
      if (!status.dataset.status.startsWith("error")) {
        status.dataset.status = "ok";
        status.textContent = "ok";
      }
    }

    function drawGround() {
      const g = D.ground;
      const step = S < 1.5 ? 0.1 : S < 6 ? 0.5 : 1;
      const R = Math.ceil((6 * Math.max(S, 0.5) + 2 * cam.dist) / step) * step;
      const cx = Math.round(cam.target[0] / step) * step;
      const cy = Math.round(cam.target[1] / step) * step;
      const quad = [[cx - R, cy - R, g], [cx + R, cy - R, g], [cx + R, cy + R, g], [cx - R, cy + R, g]];
      ctx.fillStyle = "#d5d9d0";
      fillPoly(ctx, clipPoly(quad.map(toCam)));
      const n = Math.round(R / step);
      for (let i = -n; i <= n; i++) {
        const major = Math.round((cx + i * step) / step) % 10 === 0;
        const majorY = Math.round((cy + i * step) / step) % 10 === 0;
        line([cx + i * step, cy - R, g], [cx + i * step, cy + R, g], major ? "#9ea497" : "#bfc4b9", major ? 1.4 : 0.8);
        line([cx - R, cy + i * step, g], [cx + R, cy + i * step, g], majorY ? "#9ea497" : "#bfc4b9", majorY ? 1.4 : 0.8);
      }
    }
    function line(a, b, color, width) {
      const s = clipSeg(toCam(a), toCam(b));
      if (!s) return;
      ctx.strokeStyle = color;
      ctx.lineWidth = width;
      ctx.beginPath();
      ctx.moveTo(s[0][0], s[0][1]);
      ctx.lineTo(s[1][0], s[1][1]);
      ctx.stroke();
    }

    function addShape(items, shadows, m, s, faces, color) {
      if (s.k === "capsule") {
        const a = apply(m, s.a);
        const b = apply(m, s.b);
        shadows.push({ k: "seg", a, b, r: s.r });
        const ca = toCam(a);
        const cb = toCam(b);
        if (ca[2] < NEAR || cb[2] < NEAR) return;
        const axis = norm(sub(b, a));
        const lit = Math.sqrt(Math.max(0, 1 - dot(axis, LIGHT) ** 2));
        items.push({
          z: (ca[2] + cb[2]) / 2,
          draw() {
            const pa = proj(ca);
            const pb = proj(cb);
            const w = (2 * focal * s.r) / ((ca[2] + cb[2]) / 2);
            ctx.lineCap = "round";
            ctx.strokeStyle = shade(color, 0.62);
            ctx.lineWidth = w + 1.5;
            stroke(pa, pb);
            ctx.strokeStyle = shade(color, 0.7 + 0.35 * lit);
            ctx.lineWidth = w;
            stroke(pa, pb);
            ctx.strokeStyle = "rgba(255,255,255,0.28)";
            ctx.lineWidth = w * 0.3;
            const o = -0.2 * w;
            stroke([pa[0] + 0.3 * o, pa[1] + o], [pb[0] + 0.3 * o, pb[1] + o]);
          },
        });
      } else if (s.k === "sphere") {
        const c = apply(m, s.c);
        shadows.push({ k: "ball", c, r: s.r });
        const cc = toCam(c);
        if (cc[2] < NEAR) return;
        items.push({
          z: cc[2] - 0.25 * s.r,
          draw() {
            const p = proj(cc);
            const r = (focal * s.r) / cc[2];
            const g = ctx.createRadialGradient(p[0] - 0.35 * r, p[1] - 0.4 * r, 0.1 * r, p[0], p[1], r);
            g.addColorStop(0, shade(color, 1.35));
            g.addColorStop(1, shade(color, 0.55));
            ctx.fillStyle = g;
            ctx.beginPath();
            ctx.arc(p[0], p[1], r, 0, 2 * Math.PI);
            ctx.fill();
          },
        });
      } else if (faces) {
        const mm = compose(m, s.m);
        const poly = [];
        for (const [corners, n, tile] of faces) {
          const wc = corners.map((p) => apply(mm, p));
          const wn = rotate(mm, n);
          poly.push(wc);
          const cen = wc.reduce((acc, p) => [acc[0] + p[0] / wc.length, acc[1] + p[1] / wc.length, acc[2] + p[2] / wc.length], [0, 0, 0]);
          if (dot(wn, sub(eye, cen)) <= 0) continue;
          const cs = wc.map(toCam);
          const lit = Math.max(0, dot(wn, LIGHT));
          const fill = shade(color, 0.5 + 0.65 * lit);
          items.push({
            z: cs.reduce((acc, c) => acc + c[2], 0) / cs.length,
            draw() {
              ctx.fillStyle = fill;
              // tiles: their own colour as the outline closes the seams
              ctx.strokeStyle = tile ? fill : shade(color, 0.45);
              ctx.lineWidth = tile ? 0.8 : 0.7;
              if (fillPoly(ctx, clipPoly(cs))) ctx.stroke();
            },
          });
        }
        shadows.push({ k: "poly", faces: poly });
      }
    }
    function stroke(a, b) {
      ctx.beginPath();
      ctx.moveTo(a[0], a[1]);
      ctx.lineTo(b[0], b[1]);
      ctx.stroke();
    }

    // shadows: everything flattened onto the ground in one layer, then
    // blended once (overlaps do not darken twice)
    function drawShadows(list) {
      sctx.setTransform(1, 0, 0, 1, 0, 0);
      sctx.clearRect(0, 0, shadowCanvas.width, shadowCanvas.height);
      sctx.setTransform(devicePixelRatio, 0, 0, devicePixelRatio, 0, 0);
      sctx.fillStyle = sctx.strokeStyle = "#000";
      sctx.lineCap = "round";
      const g = D.ground + 1e-4;
      const flatten = (p) => {
        const h = Math.max(0, p[2] - g);
        return [p[0] - (LIGHT[0] / LIGHT[2]) * h, p[1] - (LIGHT[1] / LIGHT[2]) * h, g];
      };
      for (const s of list) {
        if (s.k === "seg") {
          const seg = clipSeg(toCam(flatten(s.a)), toCam(flatten(s.b)));
          if (!seg) continue;
          const z = (toCam(flatten(s.a))[2] + toCam(flatten(s.b))[2]) / 2;
          sctx.lineWidth = Math.max(1, (2 * focal * s.r) / Math.max(z, NEAR));
          sctx.beginPath();
          sctx.moveTo(seg[0][0], seg[0][1]);
          sctx.lineTo(seg[1][0], seg[1][1]);
          sctx.stroke();
        } else if (s.k === "ball") {
          const c = toCam(flatten(s.c));
          if (c[2] < NEAR) continue;
          const p = proj(c);
          const r = (focal * s.r) / c[2];
          sctx.beginPath();
          sctx.ellipse(p[0], p[1], r, r * Math.max(0.2, Math.sin(cam.el)), 0, 0, 2 * Math.PI);
          sctx.fill();
        } else {
          for (const f of s.faces) fillPoly(sctx, clipPoly(f.map((p) => toCam(flatten(p)))));
        }
      }
      ctx.save();
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.globalAlpha = 0.18;
      ctx.drawImage(shadowCanvas, 0, 0);
      ctx.restore();
    }

    function drawForces(list) {
      if (!list) return;
      // the body weight is 0.35 robot sizes long; beyond it the length grows
      // with the logarithm (the label gives the magnitude)
      const W0 = Math.max(D.weight, 1e-9);
      for (const f of list) {
        const p = [f[1], f[2], f[3]];
        const v = [f[4], f[5], f[6]];
        const mag = Math.hypot(v[0], v[1], v[2]);
        const r = mag / W0;
        const len = 0.35 * S * (r <= 1 ? r : 1 + Math.log(r));
        if (len < 1e-4) continue;
        const per = len / mag;
        const q = [p[0] + per * v[0], p[1] + per * v[1], p[2] + per * v[2]];
        const s = clipSeg(toCam(p), toCam(q));
        if (!s) continue;
        const [a, b] = s;
        const px = Math.hypot(b[0] - a[0], b[1] - a[1]);
        ctx.strokeStyle = ctx.fillStyle = "#1f9d55";
        ctx.lineWidth = 3;
        ctx.lineCap = "round";
        stroke(a, b);
        if (px > 4) {
          const ux = (b[0] - a[0]) / px;
          const uy = (b[1] - a[1]) / px;
          const hl = Math.min(12, 0.4 * px);
          ctx.beginPath();
          ctx.moveTo(b[0] + ux * 2, b[1] + uy * 2);
          ctx.lineTo(b[0] - ux * hl - uy * hl * 0.5, b[1] - uy * hl + ux * hl * 0.5);
          ctx.lineTo(b[0] - ux * hl + uy * hl * 0.5, b[1] - uy * hl - ux * hl * 0.5);
          ctx.closePath();
          ctx.fill();
        }
        ctx.font = "600 11px system-ui, sans-serif";
        ctx.lineWidth = 3;
        ctx.strokeStyle = "rgba(255,255,255,0.85)";
        ctx.strokeText(mag.toFixed(0) + " N", b[0] + 6, b[1] - 4);
        ctx.fillStyle = "#17643a";
        ctx.fillText(mag.toFixed(0) + " N", b[0] + 6, b[1] - 4);
      }
    }

    // title, time and phase; the phase timeline with the cursor
    function drawOverlay(k) {
      ctx.fillStyle = "#1d2430";
      ctx.font = "600 16px system-ui, sans-serif";
      ctx.fillText(D.title, 14, 24);
      ctx.font = "13px system-ui, sans-serif";
      const ph = D.phases[D.phase[k]] || "";
      ctx.fillText("t = " + t.toFixed(3) + " s   phase: " + ph + (D.impact[k] ? " (touchdown impact)" : ""), 14, 44);
      ctx.fillStyle = "#5b6676";
      ctx.fillText("drag: orbit   wheel: zoom   space: play/pause   green: contact forces (log length above the body weight)", 14, 62);
      const x0 = 14;
      const x1 = W - 14;
      const y = H - 84;
      const span = Math.max(T1 - T0, 1e-9);
      const X = (tt) => x0 + ((tt - T0) / span) * (x1 - x0);
      let start = 0;
      for (let i = 1; i <= N; i++) {
        if (i === N || D.phase[i] !== D.phase[start]) {
          const a = X(D.times[start]);
          const b = X(D.times[Math.min(i, N - 1)]);
          ctx.fillStyle = PHASE_COLORS[D.phase[start] % PHASE_COLORS.length];
          ctx.globalAlpha = 0.75;
          ctx.fillRect(a, y, Math.max(1, b - a), 14);
          ctx.globalAlpha = 1;
          const name = D.phases[D.phase[start]];
          ctx.font = "11px system-ui, sans-serif";
          if (ctx.measureText(name).width + 6 < b - a) {
            ctx.fillStyle = "#fff";
            ctx.fillText(name, a + 3, y + 11);
          }
          start = i;
        }
      }
      ctx.fillStyle = "#1d2430";
      ctx.fillRect(X(t) - 1.5, y - 4, 3, 22);
    }

    // ---------- layout and interaction ----------
    function resize() {
      const dpr = window.devicePixelRatio || 1;
      W = window.innerWidth;
      H = Math.max(100, window.innerHeight - 46);
      for (const c of [canvas, shadowCanvas]) {
        c.width = Math.round(W * dpr);
        c.height = Math.round(H * dpr);
      }
      canvas.style.width = W + "px";
      canvas.style.height = H + "px";
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    }
    window.addEventListener("resize", () => {
      resize();
      draw();
    });
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => {
      drag = [e.clientX, e.clientY];
      canvas.classList.add("drag");
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      cam.az -= (e.clientX - drag[0]) * 0.008;
      cam.el = Math.min(1.55, Math.max(-0.05, cam.el + (e.clientY - drag[1]) * 0.008));
      drag = [e.clientX, e.clientY];
      if (!playing) draw();
    });
    const endDrag = () => {
      drag = null;
      canvas.classList.remove("drag");
    };
    canvas.addEventListener("pointerup", endDrag);
    canvas.addEventListener("pointercancel", endDrag);
    canvas.addEventListener(
      "wheel",
      (e) => {
        e.preventDefault();
        cam.dist = Math.min(30 * S, Math.max(0.2 * S, cam.dist * Math.exp(e.deltaY * 0.0012)));
        if (!playing) draw();
      },
      { passive: false }
    );
    slider.addEventListener("input", () => {
      t = parseFloat(slider.value);
      if (!playing) draw();
    });
    const setPlaying = (p) => {
      playing = p && T1 > T0;
      playBtn.textContent = playing ? "Pause" : "Play";
      last = null;
    };
    playBtn.addEventListener("click", () => {
      if (!playing && t >= T1) t = T0;
      setPlaying(!playing);
      draw();
    });
    forcesBox.addEventListener("change", () => draw());
    followBox.addEventListener("change", () => draw());
    window.addEventListener("keydown", (e) => {
      if (e.key === " " && e.target === document.body) {
        e.preventDefault();
        playBtn.click();
      }
    });
    let last = null;
    function tick(now) {
      if (playing) {
        if (last !== null) {
          t += ((now - last) / 1000) * parseFloat(speedSel.value);
          if (t > T1) t = T0 + ((t - T0) % Math.max(T1 - T0, 1e-9));
        }
        last = now;
        draw();
      }
      requestAnimationFrame(tick);
    }

    resize();
    setPlaying(playing);
    draw();
    requestAnimationFrame(tick);
  }
})();
