"""The attendant's web server (aiohttp): the page, its live data over a WebSocket, the login and
the actions. ROS-free: the printer is a PrinterView (what to show) and a backend with
`async perform(action) -> (success, message)` (the node calls the controller's and the winch
driver's services).

  GET  /                 the page (and /app.js, /style.css: nothing from elsewhere)
  GET  /ws               WebSocket: "plan", "map" and "status" messages (JSON)
  GET  /api/snapshot     the latest status message (JSON)
  GET  /api/session      {"user", "csrf"} of the session, 401 without one
  POST /api/login        {"user", "password"} -> session cookie and {"user", "csrf"}
  POST /api/logout       (session and CSRF)
  POST /api/action/NAME  {"confirmed": true} with the X-CSRF-Token header; NAME one of
                         pause, resume, stop, refilled, recover -> {"success", "message"}

No session: 401; a bad or missing CSRF token or a foreign Origin: 403; a malformed request:
400; recover while it is not allowed: 409; too many failed logins: 429. None changes anything."""
import asyncio
import json
import logging
import math
import os
import ssl
import time

from aiohttp import WSMsgType, web

from . import auth, model

STATIC_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
STATIC_FILES = {"/": ("index.html", "text/html"), "/app.js": ("app.js", "application/javascript"),
                "/style.css": ("style.css", "text/css")}
COOKIE = "cdpr_session"
CSRF_HEADER = "X-CSRF-Token"
log = logging.getLogger("attendant_web")

_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; style-src 'self'; "
                               "script-src 'self'; connect-src 'self'; frame-ancestors 'none'; "
                               "base-uri 'none'; form-action 'self'",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


def _finite(value):
    """The value with every NaN or infinity as None (JSON has neither; a page's JSON.parse fails)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def dumps(value):
    return json.dumps(_finite(value), separators=(",", ":"), ensure_ascii=False)


class Server:
    def __init__(self, view, backend, users, action_log, public_view=False, https=False,
                 push_period_s=0.25, tick_s=0.05, clock=time.time, limiter=None, sessions=None,
                 poll=None):
        self.view = view
        self.poll = poll  # called every tick before the view is read (the node decodes its topics)
        self.backend = backend
        self.users = users
        self.action_log = action_log
        self.public_view = public_view
        self.https = https
        self.push_period_s = push_period_s
        self.tick_s = tick_s
        self.clock = clock
        self.limiter = limiter or auth.LoginLimiter()
        self.sessions = sessions or auth.Sessions()
        self.clients = set()
        self.action_lock = asyncio.Lock()
        self.pages = {path: (open(os.path.join(STATIC_DIR, name), "rb").read(), kind)
                      for path, (name, kind) in STATIC_FILES.items()}

    # --- helpers ----------------------------------------------------------------------
    def _session(self, request):
        return self.sessions.get(request.cookies.get(COOKIE), self.clock())

    @staticmethod
    def _foreign_origin(request):
        """True when the request comes from a page of another site (Origin given, not ours)."""
        origin = request.headers.get("Origin")
        if origin is None:
            return False
        scheme, _, rest = origin.partition("://")
        return rest != request.host or scheme not in ("http", "https")

    @staticmethod
    def _error(status, message):
        return web.json_response({"success": False, "message": message}, status=status)

    async def _json_body(self, request):
        if request.content_type != "application/json":
            raise ValueError("the body must be application/json")
        try:
            body = json.loads(await request.text())
        except (ValueError, UnicodeDecodeError):
            raise ValueError("the body is not JSON")
        if not isinstance(body, dict):
            raise ValueError("the body must be a JSON object")
        return body

    @web.middleware
    async def _headers(self, request, handler):
        response = await handler(request)
        for key, value in _HEADERS.items():
            response.headers.setdefault(key, value)
        if self.https:
            response.headers.setdefault("Strict-Transport-Security", "max-age=31536000")
        return response

    def app(self):
        app = web.Application(middlewares=[self._headers], client_max_size=16 * 1024)
        for path in self.pages:
            app.router.add_get(path, self.page)
        app.router.add_get("/ws", self.websocket)
        app.router.add_get("/api/snapshot", self.snapshot)
        app.router.add_get("/api/session", self.session_info)
        app.router.add_post("/api/login", self.login)
        app.router.add_post("/api/logout", self.logout)
        app.router.add_post("/api/action/{name}", self.action)
        app.on_startup.append(self._start_pushing)
        app.on_shutdown.append(self._stop_pushing)
        return app

    # --- the page and its data --------------------------------------------------------
    async def page(self, request):
        body, kind = self.pages[request.path]
        return web.Response(body=body, content_type=kind, headers={"Cache-Control": "no-cache"})

    def _may_watch(self, request):
        return self.public_view or self._session(request) is not None

    async def snapshot(self, request):
        if not self._may_watch(request):
            return self._error(401, "log in to see the printer")
        return web.json_response(self.view.snapshot(self.clock()), dumps=dumps)

    async def websocket(self, request):
        if self._foreign_origin(request):
            return self._error(403, "foreign origin")
        if not self._may_watch(request):
            return self._error(401, "log in to see the printer")
        ws = web.WebSocketResponse(heartbeat=10.0, compress=False, max_msg_size=4096)
        await ws.prepare(request)
        try:
            await ws.send_str(dumps(self.view.plan_message()))
            await ws.send_str(dumps(self.view.map_message()))
            await ws.send_str(dumps(self.view.snapshot(self.clock(), trail_since=1 << 62)))
        except (ConnectionError, RuntimeError):
            return ws
        self.clients.add(ws)
        try:
            async for message in ws:  # the page sends nothing; this only notices the close
                if message.type == WSMsgType.ERROR:
                    break
        finally:
            self.clients.discard(ws)
        return ws

    async def _send_all(self, text):
        async def send(ws):
            try:
                await asyncio.wait_for(ws.send_str(text), 2.0)
            except (asyncio.TimeoutError, ConnectionError, RuntimeError):
                self.clients.discard(ws)  # too slow or gone: it reconnects and starts afresh
                await ws.close()
        if self.clients:
            await asyncio.gather(*(send(ws) for ws in list(self.clients)))

    async def _push(self):
        """Every tick: a change of phase, stop, layer, barrier or driver safety goes out at once,
        the rest every push period; the height map when it changed (at most once a second)."""
        last_key, last_push, last_seq = None, 0.0, 0
        last_map, last_map_push = -1, 0.0
        while True:
            await asyncio.sleep(self.tick_s)
            try:
                if self.poll is not None:
                    self.poll()
                if not self.clients:
                    continue  # nobody watches: only the view is kept up to date
                now = self.clock()
                key = self.view.change_key()
                if key != last_key or now - last_push >= self.push_period_s:
                    snap = self.view.snapshot(now, trail_since=last_seq)
                    last_key, last_push, last_seq = key, now, snap["trail_seq"]
                    await self._send_all(dumps(snap))
                version = self.view.height_map.version
                if version != last_map and now - last_map_push >= 1.0:
                    last_map, last_map_push = version, now
                    await self._send_all(dumps(self.view.map_message()))
            except asyncio.CancelledError:
                raise
            except Exception:  # a bad value must not end the page's updates
                log.exception("attendant_web: push failed")

    async def _start_pushing(self, app):
        app["push"] = asyncio.ensure_future(self._push())

    async def _stop_pushing(self, app):
        app["push"].cancel()
        for ws in list(self.clients):
            await ws.close()

    # --- login ------------------------------------------------------------------------
    async def session_info(self, request):
        session = self._session(request)
        if session is None:
            return self._error(401, "not logged in")
        return web.json_response({"user": session["user"], "csrf": session["csrf"]})

    async def login(self, request):
        if self._foreign_origin(request):
            return self._error(403, "foreign origin")
        try:
            body = await self._json_body(request)
        except ValueError as error:
            return self._error(400, str(error))
        user, password = body.get("user"), body.get("password")
        if not (isinstance(user, str) and isinstance(password, str)) or not user or len(user) > 64 \
                or len(password) > 256:
            return self._error(400, "give a user name and a password")
        address = request.remote or ""
        now = self.clock()
        wait = self.limiter.retry_after(address, user, now)
        if wait > 0:
            return web.json_response({"success": False, "message": "too many failed logins: try again in %.0f s" % wait},
                                     status=429, headers={"Retry-After": str(int(wait) + 1)})
        ok = await asyncio.get_running_loop().run_in_executor(None, self.users.check, user, password)
        if not ok:
            self.limiter.failed(address, user, self.clock())
            self.action_log.record(self.clock(), user, "login", False, "wrong user name or password", address)
            return self._error(401, "wrong user name or password")
        self.limiter.succeeded(address, user)
        token = self.sessions.create(user, self.clock())
        session = self.sessions.get(token, self.clock())
        self.action_log.record(self.clock(), user, "login", True, "logged in", address)
        response = web.json_response({"success": True, "user": user, "csrf": session["csrf"]})
        response.set_cookie(COOKIE, token, httponly=True, samesite="Strict", secure=self.https,
                            path="/", max_age=int(self.sessions.idle_s))
        return response

    def _authorise(self, request):
        """(session, None) or (None, the refusal)."""
        if self._foreign_origin(request):
            return None, self._error(403, "foreign origin")
        session = self._session(request)
        if session is None:
            return None, self._error(401, "log in first")
        if not auth.csrf_ok(session, request.headers.get(CSRF_HEADER)):
            return None, self._error(403, "missing or wrong CSRF token: reload the page")
        return session, None

    async def logout(self, request):
        session, refusal = self._authorise(request)
        if refusal is not None:
            return refusal
        self.sessions.end(request.cookies.get(COOKIE))
        self.action_log.record(self.clock(), session["user"], "logout", True, "logged out", request.remote or "")
        response = web.json_response({"success": True, "message": "logged out"})
        response.del_cookie(COOKIE, path="/")
        return response

    # --- actions ----------------------------------------------------------------------
    async def action(self, request):
        name = request.match_info["name"]
        session, refusal = self._authorise(request)
        if refusal is not None:
            log.warning("attendant_web: %s refused (%d) from %s", name[:32], refusal.status, request.remote)
            return refusal
        if name not in model.ACTIONS:
            return self._error(400, "unknown action %r" % name[:32])
        try:
            body = await self._json_body(request)
        except ValueError as error:
            return self._error(400, str(error))
        if body.get("confirmed") is not True or set(body) != {"confirmed"}:
            return self._error(400, "an action needs {\"confirmed\": true} and nothing else")
        user, client = session["user"], request.remote or ""
        async with self.action_lock:  # one action at a time: a recovery is two calls
            if name == "recover":
                allowed, why = self.view.recovery(self.clock())
                if not allowed:
                    entry = self.action_log.record(self.clock(), user, name, False, "not now: " + why, client)
                    return web.json_response({"success": False, "message": entry["message"]}, status=409)
            try:
                success, message = await self.backend.perform(name)
            except Exception as error:  # a dead service is an answer too
                success, message = False, "no answer: %s" % error
        self.view.note_action(user, name, success, self.clock())
        entry = self.action_log.record(self.clock(), user, name, success, message, client)
        return web.json_response({"success": entry["success"], "message": entry["message"],
                                  "time": entry["time"]})


def tls_context(certificate, key=""):
    """The server's TLS: the certificate chain (PEM) and its key (PEM; "" when in the same file)."""
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.minimum_version = ssl.TLSVersion.TLSv1_2
    context.load_cert_chain(certificate, key or None)
    return context


async def start(server, host, port, ssl_context=None):
    """Runs the server's app on host:port (TLS with `ssl_context`); returns the runner."""
    runner = web.AppRunner(server.app(), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, host, port, ssl_context=ssl_context, reuse_address=True)
    await site.start()
    return runner
