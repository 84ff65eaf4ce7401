/* tosscatch animation player: drives meshcat's viewer from embedded frames, offline.
 *
 * The page embeds (in #tc-data, JSON):
 *   commands  meshcat command messages (msgpack, base64), replayed once with
 *             viewer.handle_command_bytearray, exactly as meshcat's own static pages do;
 *   nodes     scene-tree paths of the animated nodes;
 *   frames    base64 Float32Array, frame-major: for each frame, for each node,
 *             [px, py, pz, qx, qy, qz, qw, sx, sy, sz, visible];
 *   times     simulated time of each frame [s];
 *   camera    eye, target (world, z up) and vertical field of view [deg].
 * Between frames, positions and scales are interpolated linearly, orientations by slerp.
 * window.tosscatchPlayer exposes the state (time [s], playing, speed) and the controls.
 */
(function () {
  "use strict";
  var STRIDE = 11;
  var data = JSON.parse(document.getElementById("tc-data").textContent);
  var THREE = MeshCat.THREE;
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;

  function bytesFromBase64(text) {
    var bin = atob(text);
    var out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  function splitPath(path) {
    return path.split("/").filter(function (x) { return x.length > 0; });
  }

  data.commands.forEach(function (c) { viewer.handle_command_bytearray(bytesFromBase64(c)); });

  var frames = new Float32Array(bytesFromBase64(data.frames).buffer);
  var times = data.times;
  var F = times.length;
  var nodes = data.nodes.map(function (p) { return viewer.scene_tree.find(splitPath(p)).object; });
  var M = nodes.length;
  if (frames.length !== F * M * STRIDE) {
    throw new Error("tosscatch: frame data has " + frames.length + " values, expected " + F * M * STRIDE);
  }

  // Camera: meshcat's camera sits in three.js world coordinates (y up); ours are z up.
  function toThree(p) { return new THREE.Vector3(p[0], p[2], -p[1]); }
  viewer.camera.fov = data.camera.fov;
  viewer.camera.position.copy(toThree(data.camera.position));
  viewer.controls.target.copy(toThree(data.camera.target));
  viewer.camera.updateProjectionMatrix();
  viewer.controls.update();

  var qa = new THREE.Quaternion();
  var qb = new THREE.Quaternion();
  var t0 = times[0];
  var t1 = times[F - 1];

  function frameAt(t) {  // largest i with times[i] <= t
    if (t <= t0) return 0;
    if (t >= t1) return F - 1;
    var lo = 0, hi = F - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }

  function apply(t) {
    var i = frameAt(t);
    var j = Math.min(i + 1, F - 1);
    var span = times[j] - times[i];
    var a = span > 0 ? Math.min(Math.max((t - times[i]) / span, 0), 1) : 0;
    for (var k = 0; k < M; k++) {
      var o = nodes[k];
      var A = (i * M + k) * STRIDE, B = (j * M + k) * STRIDE;
      o.position.set(
        frames[A] + a * (frames[B] - frames[A]),
        frames[A + 1] + a * (frames[B + 1] - frames[A + 1]),
        frames[A + 2] + a * (frames[B + 2] - frames[A + 2]));
      qa.set(frames[A + 3], frames[A + 4], frames[A + 5], frames[A + 6]);
      qb.set(frames[B + 3], frames[B + 4], frames[B + 5], frames[B + 6]);
      o.quaternion.copy(qa).slerp(qb, a);
      o.scale.set(
        frames[A + 7] + a * (frames[B + 7] - frames[A + 7]),
        frames[A + 8] + a * (frames[B + 8] - frames[A + 8]),
        frames[A + 9] + a * (frames[B + 9] - frames[A + 9]));
      o.visible = (a < 0.5 ? frames[A + 10] : frames[B + 10]) > 0.5;
    }
    viewer.set_dirty();
    return a < 0.5 ? i : j;
  }

  var ui = {
    play: document.getElementById("tc-play"),
    slider: document.getElementById("tc-slider"),
    speed: document.getElementById("tc-speed"),
    loop: document.getElementById("tc-loop"),
    time: document.getElementById("tc-time"),
    phase: document.getElementById("tc-phase")
  };

  var player = {
    time: t0,
    start: t0,
    end: t1,
    duration: t1 - t0,
    frameCount: F,
    frame: 0,
    playing: false,
    speed: data.speed,
    loop: true,
    ready: false,
    seek: function (t) {
      t = Math.min(Math.max(Number(t), t0), t1);
      player.time = t;
      player.frame = apply(t);
      ui.slider.value = String(t);
      ui.time.textContent = "t = " + t.toFixed(3) + " s / " + t1.toFixed(3) + " s";
      if (data.phase && data.phase_names.length) {
        var code = data.phase[player.frame];
        ui.phase.textContent = "phase: " + (data.phase_names[code] || String(code));
      }
      return player.time;
    },
    step: function (wallSeconds) {  // advance by wallSeconds of real time at the current speed
      var t = player.time + wallSeconds * player.speed;
      if (t > t1) {
        if (player.loop && player.duration > 0) {
          t = t0 + ((t - t0) % player.duration);
        } else {
          t = t1;
          player.pause();
        }
      }
      return player.seek(t);
    },
    play: function () {
      if (player.time >= t1 && player.duration > 0) player.seek(t0);
      player.playing = true;
      ui.play.textContent = "Pause";
      ui.play.setAttribute("aria-pressed", "true");
    },
    pause: function () {
      player.playing = false;
      ui.play.textContent = "Play";
      ui.play.setAttribute("aria-pressed", "false");
    },
    toggle: function () { if (player.playing) player.pause(); else player.play(); },
    setSpeed: function (s) {
      s = Number(s);
      if (!(s > 0)) throw new Error("tosscatch: speed must be > 0, got " + s);
      player.speed = s;
      ui.speed.value = String(s);
      return s;
    },
    setLoop: function (on) { player.loop = !!on; ui.loop.checked = player.loop; },
    nodeState: function (path) {
      var o = viewer.scene_tree.find(splitPath(path)).object;
      return {
        position: o.position.toArray(), quaternion: o.quaternion.toArray(),
        scale: o.scale.toArray(), visible: o.visible
      };
    },
    project: function (path, local) {  // CSS pixel of a node-frame point (default: origin)
      var o = viewer.scene_tree.find(splitPath(path)).object;
      o.updateWorldMatrix(true, false);
      var p = local ? new THREE.Vector3(local[0], local[1], local[2]) : new THREE.Vector3();
      o.localToWorld(p);
      p.project(viewer.camera);
      var rect = viewer.renderer.domElement.getBoundingClientRect();
      return {
        x: rect.left + (p.x + 1) / 2 * rect.width,
        y: rect.top + (1 - p.y) / 2 * rect.height,
        inside: Math.abs(p.x) <= 1 && Math.abs(p.y) <= 1 && Math.abs(p.z) <= 1
      };
    },
    render: function () { viewer.render(); }
  };
  window.tosscatchPlayer = player;

  ui.slider.min = String(t0);
  ui.slider.max = String(t1);
  ui.slider.step = "any";
  ui.play.addEventListener("click", function () { player.toggle(); });
  ui.slider.addEventListener("input", function () { player.seek(ui.slider.value); });
  ui.speed.addEventListener("change", function () { player.setSpeed(ui.speed.value); });
  ui.loop.addEventListener("change", function () { player.setLoop(ui.loop.checked); });
  document.addEventListener("keydown", function (ev) {
    if (ev.code === "Space" && ev.target === document.body) { ev.preventDefault(); player.toggle(); }
  });

  var last = null;
  function tick(now) {
    if (player.playing && last !== null) {
      player.step(Math.min((now - last) / 1000, 0.1));  // cap jumps after a hidden tab
    }
    last = now;
    window.requestAnimationFrame(tick);
  }
  player.setSpeed(data.speed);
  player.seek(t0);
  if (data.autoplay) player.play(); else player.pause();
  window.requestAnimationFrame(tick);
  player.ready = true;
})();
