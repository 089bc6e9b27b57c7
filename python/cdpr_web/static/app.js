// The attendant's page: live status over a WebSocket, login and confirmed actions.
"use strict";
(function () {
  var $ = function (id) { return document.getElementById(id); };
  var csrf = null;
  var lastMessage = 0;
  var view = { curve: [], floor: null, trail: [], trailSeq: 0, map: null, mapImage: null, b: null };
  var ACTION_QUESTIONS = {
    pause: "Pause the printer?",
    resume: "Resume printing?",
    stop: "Stop the printer? It then waits for Resume.",
    refilled: "Is the drum full of powder again?",
    recover: "Recover the winches (reset the drives, then enable them)?"
  };

  function text(id, value) { $(id).textContent = value; }
  function num(value, digits, unit) {
    return value === null || value === undefined ? "\u2013" : value.toFixed(digits) + unit;
  }

  function clock(epoch) {
    if (epoch === null || epoch === undefined) return "";
    var d = new Date(epoch * 1000);
    var now = new Date();
    var hm = d.toLocaleTimeString([], { hour: "2-digit", minute: "2-digit" });
    if (d.toDateString() === now.toDateString()) return hm;
    return d.toLocaleDateString([], { weekday: "short", day: "numeric", month: "short" }) + " " + hm;
  }

  // --- status ---------------------------------------------------------------------------
  function showStatus(s) {
    var banner = $("banner");
    banner.className = "level-" + s.banner.level;
    text("headline", s.banner.headline);
    text("detail", s.banner.detail);
    if (s.progress) {
      var p = s.progress;
      $("layer-bar").value = p.layer_percent || 0;
      $("print-bar").value = p.print_percent || 0;
      text("layer-pct", num(p.layer_percent, 0, " %"));
      text("print-pct", num(p.print_percent, 1, " %"));
      text("end", p.end_epoch ? clock(p.end_epoch) + " (" + p.end_words + ")" : p.end_words);
      text("powder", num(p.powder_kg, 1, " kg"));
      text("refill", p.refill_epoch && p.refill_words !== "now"
        ? p.refill_words + ", about " + clock(p.refill_epoch) : p.refill_words);
    }
    var barrier = $("barrier");
    barrier.textContent = s.barrier.text;
    barrier.className = "barrier-" + s.barrier.state;
    showListOnce("health", s.health, function (h) {
      return [dot(h.level), span("part", h.part + ": "), span("", h.text)];
    });
    showListOnce("stops", s.stops.length ? s.stops : null, function (e) {
      return [span("part", clock(e.time) + " "), span("", e.reason),
        span("muted", " \u2014 " + e.ended + (e.text ? " (" + e.text + ")" : ""))];
    });
    showActions(s.actions);
    view.b = s.b;
    addTrail(s.trail, s.trail_seq);
    drawSoon();
  }

  // The lists and the drawing change slowly: rebuilt only when their data changed, the top
  // view redrawn at most once a second (a phone's battery, the browsers of the tests).
  var shown = {};
  function showListOnce(id, items, render) {
    var key = JSON.stringify(items);
    if (shown[id] === key) return;
    shown[id] = key;
    showList(id, items, render);
  }
  var lastDraw = 0, drawTimer = null;
  function drawSoon() {
    if (drawTimer) return;
    drawTimer = setTimeout(function () { drawTimer = null; lastDraw = Date.now(); draw(); },
      Math.max(0, 1000 - (Date.now() - lastDraw)));
  }

  function span(cls, value) {
    var e = document.createElement("span");
    if (cls) e.className = cls;
    e.textContent = value;
    return e;
  }
  function dot(level) { return span("dot dot-" + level, ""); }

  function showList(id, items, render) {
    var list = $(id);
    list.textContent = "";
    if (!items) { var none = document.createElement("li"); none.textContent = "none"; list.appendChild(none); return; }
    items.forEach(function (item) {
      var li = document.createElement("li");
      render(item).forEach(function (child) { li.appendChild(child); });
      list.appendChild(li);
    });
  }

  function showActions(actions) {
    document.querySelectorAll("[data-action]").forEach(function (button) {
      var a = actions[button.dataset.action];
      if (!a) return;
      button.disabled = !a.offered;
      button.title = a.offered ? "" : a.why;
      if (button.dataset.action === "recover") button.hidden = !a.offered;
    });
  }

  // --- top view -------------------------------------------------------------------------
  function addTrail(points, seq) {
    var first = seq - points.length + 1;
    for (var i = 0; i < points.length; i++) {
      if (first + i > view.trailSeq) view.trail.push(points[i]);
    }
    view.trailSeq = Math.max(view.trailSeq, seq);
    if (view.trail.length > 2000) view.trail.splice(0, view.trail.length - 2000);
  }

  function showMap(m) {
    view.map = m;
    view.mapImage = null;
    if (!m.data) return;
    var bytes = atob(m.data);
    var c = document.createElement("canvas");
    c.width = m.nx; c.height = m.ny;
    var g = c.getContext("2d");
    var img = g.createImageData(m.nx, m.ny);
    for (var j = 0; j < m.ny; j++) {
      for (var i = 0; i < m.nx; i++) {
        var code = bytes.charCodeAt(j * m.nx + i);
        var k = 4 * ((m.ny - 1 - j) * m.nx + i);  // rows from y0 upwards: north at the top
        if (code === 0) { img.data[k + 3] = 0; continue; }
        var t = (code - 1) / 254;
        img.data[k] = 215 - 90 * t; img.data[k + 1] = 190 - 100 * t; img.data[k + 2] = 140 - 90 * t;
        img.data[k + 3] = 255;
      }
    }
    g.putImageData(img, 0, 0);
    view.mapImage = c;
    draw();
  }

  function draw() {
    var canvas = $("topview");
    if (!view.floor) return;
    var f = view.floor;  // x0, x1, y0, y1
    var ratio = window.devicePixelRatio || 1;
    var width = canvas.clientWidth || 360;
    var height = Math.round(width * (f[3] - f[2]) / (f[1] - f[0]));
    if (canvas.width !== Math.round(width * ratio) || canvas.height !== Math.round(height * ratio)) {
      canvas.width = Math.round(width * ratio); canvas.height = Math.round(height * ratio);
    }
    var g = canvas.getContext("2d");
    var scale = canvas.width / (f[1] - f[0]);
    var px = function (x) { return (x - f[0]) * scale; };
    var py = function (y) { return (f[3] - y) * scale; };
    g.clearRect(0, 0, canvas.width, canvas.height);
    if (view.mapImage) {
      var m = view.map;
      g.imageSmoothingEnabled = false;
      g.drawImage(view.mapImage, px(m.x0), py(m.y0 + m.ny * m.cell), m.nx * m.cell * scale, m.ny * m.cell * scale);
    }
    if (view.curve.length) {
      g.strokeStyle = "#8aa1bd"; g.lineWidth = 2 * ratio; g.beginPath();
      view.curve.forEach(function (p, i) { if (i) g.lineTo(px(p[0]), py(p[1])); else g.moveTo(px(p[0]), py(p[1])); });
      g.closePath(); g.stroke();
    }
    g.lineWidth = 3 * ratio;
    for (var i = 1; i < view.trail.length; i++) {
      var a = view.trail[i - 1], b = view.trail[i];
      if (Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) > 0.3) continue;  // a gap in the trail
      var d = Math.abs(b[2]);
      g.strokeStyle = d < 0.01 ? "#1d9a4a" : d < 0.03 ? "#e0a000" : "#d0302a";
      g.beginPath(); g.moveTo(px(a[0]), py(a[1])); g.lineTo(px(b[0]), py(b[1])); g.stroke();
    }
    if (view.b) {
      g.fillStyle = "#1c1f23"; g.beginPath();
      g.arc(px(view.b[0]), py(view.b[1]), 6 * ratio, 0, 2 * Math.PI); g.fill();
    }
  }

  // --- live data ------------------------------------------------------------------------
  var socket = null, retry = 500;
  function connect() {
    var opened = false;
    socket = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
    socket.onopen = function () { opened = true; retry = 500; text("connection", ""); };
    socket.onmessage = function (event) {
      lastMessage = Date.now();
      var m = JSON.parse(event.data);
      if (m.type === "status") showStatus(m);
      else if (m.type === "map") showMap(m);
      else if (m.type === "plan") {
        view.curve = m.curve; view.floor = m.floor; view.trail = []; view.trailSeq = 0;
        addTrail(m.trail, m.trail_seq); draw();
      }
    };
    socket.onclose = function () {
      if (!opened && !csrf) {
        $("banner").className = "level-unknown";
        text("headline", "Log in to see the printer");
        text("detail", "");
      }
      setTimeout(connect, retry);
      retry = Math.min(5000, retry * 2);
    };
  }

  setInterval(function () {
    var age = (Date.now() - lastMessage) / 1000;
    if (lastMessage && age > 3) {
      $("banner").className = "level-unknown";
      text("connection", "No connection to the printer for " + age.toFixed(0) + " s: this view is out of date.");
    }
  }, 1000);

  // --- login and actions ----------------------------------------------------------------
  function post(path, body) {
    var headers = { "Content-Type": "application/json" };
    if (csrf) headers["X-CSRF-Token"] = csrf;
    return fetch(path, { method: "POST", headers: headers, body: JSON.stringify(body), credentials: "same-origin" })
      .then(function (r) { return r.json().then(function (j) { j.status = r.status; return j; }); });
  }

  function loggedIn(user, token) {
    csrf = token;
    $("login-form").hidden = !!user;
    $("action-panel").hidden = !user;
    text("who", user || "");
    if (!user) csrf = null;
    if (socket && socket.readyState !== WebSocket.OPEN) { socket.close(); }
  }

  $("login-form").addEventListener("submit", function (event) {
    event.preventDefault();
    text("login-msg", "Checking\u2026");
    post("/api/login", { user: $("user").value, password: $("password").value }).then(function (r) {
      $("password").value = "";
      if (r.status === 200) { text("login-msg", ""); loggedIn(r.user, r.csrf); }
      else text("login-msg", "Refused: " + r.message);
    }).catch(function () { text("login-msg", "No answer from the printer."); });
  });

  $("logout").addEventListener("click", function () {
    post("/api/logout", {}).then(function () { loggedIn(null, null); });
  });

  var pending = null;
  document.querySelectorAll("[data-action]").forEach(function (button) {
    button.addEventListener("click", function () {
      pending = button.dataset.action;
      text("confirm-text", ACTION_QUESTIONS[pending]);
      text("confirm-ok", "Yes: " + button.textContent.toLowerCase());
      $("confirm").showModal();
    });
  });

  $("confirm").addEventListener("close", function () {
    var action = pending;
    pending = null;
    if ($("confirm").returnValue !== "ok" || !action) return;
    var answer = $("action-answer");
    var label = document.querySelector("[data-action=" + action + "]").textContent;
    answer.className = "";
    answer.textContent = label + ": sent\u2026";
    post("/api/action/" + action, { confirmed: true }).then(function (r) {
      answer.className = r.success ? "answer-ok" : "answer-bad";
      answer.textContent = label + (r.success ? ": done. " : ": refused. ") + "The printer says \u201c" +
        r.message + "\u201d";
      if (r.status === 401) loggedIn(null, null);
    }).catch(function () {
      answer.className = "answer-bad";
      answer.textContent = "No answer from the printer: it may or may not have done it.";
    });
  });

  fetch("/api/session", { credentials: "same-origin" }).then(function (r) {
    return r.status === 200 ? r.json() : null;
  }).then(function (s) { if (s) loggedIn(s.user, s.csrf); }).catch(function () {}).then(connect);
  window.addEventListener("resize", draw);
})();
