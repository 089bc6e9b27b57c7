"""Who may act through the attendant's page: the users file, sessions, CSRF, the login rate
limit, and the server's answers (aiohttp's own test server and client): refused requests
change nothing, accepted actions are answered with the backend's answer and recorded."""
import asyncio
import json
import os
import re
import stat
import subprocess
import sys

import pytest
from aiohttp import test_utils

from conftest import TOOLS_DIR
from cdpr_web import action_log, auth, model, server, settings, words

PASSWORD = "correct horse battery"


def test_passwords_are_salted_hashes(tmp_path):
    assert auth.hash_password(PASSWORD).startswith("pbkdf2_sha256$600000$")  # the default cost
    a, b = auth.hash_password(PASSWORD, iterations=1000), auth.hash_password(PASSWORD, iterations=1000)
    assert a != b and a.startswith("pbkdf2_sha256$1000$")
    assert auth.verify_password(PASSWORD, a) and not auth.verify_password(PASSWORD + "!", a)
    path = str(tmp_path / "users")
    auth.set_user(path, "ana", PASSWORD, iterations=1000)
    auth.set_user(path, "ben", "another password", iterations=1000)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    text = open(path).read()
    assert PASSWORD not in text and "ana:pbkdf2_sha256$" in text
    users = auth.read_users(path)
    assert sorted(users) == ["ana", "ben"]
    auth.set_user(path, "ana", "a new password", iterations=1000)
    assert auth.verify_password("a new password", auth.read_users(path)["ana"])
    with pytest.raises(auth.UsersFileError, match="at least 8"):
        auth.set_user(path, "cy", "short")
    with pytest.raises(auth.UsersFileError, match="user name"):
        auth.set_user(path, "c y", PASSWORD)


def test_a_bad_users_file_names_its_line(tmp_path):
    path = tmp_path / "users"
    path.write_text("# users\nana:pbkdf2_sha256$600000$AAAA$BBBB\n")
    with pytest.raises(auth.UsersFileError, match=r"users:2: user ana: bad hash"):
        auth.read_users(str(path))
    path.write_text("just a line\n")
    with pytest.raises(auth.UsersFileError, match=r"users:1: 'just a line': not name:hash"):
        auth.read_users(str(path))
    users = auth.Users(str(path))
    assert users.problem.startswith(str(path)) and not users.check("just a line", "x" * 8)


def test_the_users_file_is_read_again_when_it_changes(tmp_path):
    path = str(tmp_path / "users")
    users = auth.Users(path)
    assert "No such file" in users.problem and not users.check("ana", PASSWORD)
    auth.set_user(path, "ana", PASSWORD, iterations=1000)
    assert users.check("ana", PASSWORD) and users.problem is None
    assert not users.check("ana", "wrong password") and not users.check("bob", PASSWORD)


def test_the_tool_adds_a_user(tmp_path):
    path = str(tmp_path / "users")
    run = subprocess.run([sys.executable, os.path.join(TOOLS_DIR, "attendant_web"), "add-user", "--users", path,
                          "ana", "--password-stdin"], input=PASSWORD + "\n", capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert auth.Users(path).check("ana", PASSWORD)
    run = subprocess.run([sys.executable, os.path.join(TOOLS_DIR, "attendant_web"), "add-user", "--users", path,
                          "ana", "--password-stdin"], input="short\n", capture_output=True, text=True)
    assert run.returncode == 2 and "at least 8" in run.stderr
    run = subprocess.run([sys.executable, os.path.join(TOOLS_DIR, "attendant_web"), "add-user", "--users", path,
                          "ben", "--password-stdin", "--iterations", "1000"], input=PASSWORD + "\n",
                         capture_output=True, text=True)
    assert run.returncode == 0 and auth.read_users(path)["ben"].startswith("pbkdf2_sha256$1000$")


def test_sessions_end_when_idle_or_old():
    s = auth.Sessions(idle_s=10.0, max_age_s=25.0)
    token = s.create("ana", 0.0)
    assert s.get(token, 9.0)["user"] == "ana"
    assert s.get(token, 18.0) is not None
    assert s.get(token, 26.0) is None and s.get(token, 1.0) is None
    token = s.create("ana", 100.0)
    assert s.get(token, 111.0) is None
    assert s.get("forged", 0.0) is None and s.get(None, 0.0) is None
    session = {"csrf": "abc"}
    assert auth.csrf_ok(session, "abc") and not auth.csrf_ok(session, "abd")
    assert not auth.csrf_ok(session, None) and not auth.csrf_ok(None, "abc")


def test_login_attempts_are_limited_per_address_and_per_user():
    limit = auth.LoginLimiter(attempts=3, window_s=60.0)
    for t in range(3):
        assert limit.retry_after("10.0.0.1", "ana", float(t)) == 0.0
        limit.failed("10.0.0.1", "ana", float(t))
    assert limit.retry_after("10.0.0.1", "ben", 3.0) == pytest.approx(57.0)
    assert limit.retry_after("10.0.0.2", "ana", 3.0) == pytest.approx(57.0)
    assert limit.retry_after("10.0.0.2", "ben", 3.0) == 0.0
    assert limit.retry_after("10.0.0.1", "ana", 60.5) == 0.0


class Backend:
    """The printer's side of the server: records what it was asked and answers like the
    controller's Trigger services."""

    def __init__(self):
        self.calls = []

    async def perform(self, action):
        self.calls.append(action)
        return action != "resume", "ok: paused" if action == "pause" else "nothing to resume (printing)"


def make_view(phase=words.PRINTING):
    plan = settings.PrintPlan("t", 0.03, 2, [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], 3.0)
    view = model.PrinterView(settings.SupervisorSettings(), plan, ((-1.0, 1.0), (-1.0, 1.0)))
    view.on_status({"phase": phase, "state": "printing", "layer": 1, "layers": 2, "arc_length_m": 1.0,
                    "curve_length_m": 3.0, "distance_to_curve_m": 0.002, "powder_kg": 40.0, "stop_reason": "",
                    "last_stop_reason": "", "stop_text": "", "stops": 0}, 5.0, 1e9)
    view.on_barrier(False, 5.0, 1e9)
    return view


class Site:
    def __init__(self, tmp_path, public=True, https=False, clock=lambda: 1e9):
        self.users_path = str(tmp_path / "users")
        auth.set_user(self.users_path, "ana", PASSWORD, iterations=1000)  # fast checks for the tests
        self.backend = Backend()
        self.published = []
        self.log_path = str(tmp_path / "actions.log")
        self.log = action_log.ActionLog(self.log_path, listener=self.published.append)
        self.server = server.Server(make_view(), self.backend, auth.Users(self.users_path), self.log,
                                    public_view=public, https=https, clock=clock,
                                    limiter=auth.LoginLimiter(attempts=3, window_s=60.0))

    async def __aenter__(self):
        self.client = test_utils.TestClient(test_utils.TestServer(self.server.app()))
        await self.client.start_server()
        return self

    async def __aexit__(self, *exc):
        await self.client.close()

    async def login(self, password=PASSWORD, user="ana"):
        return await self.client.post("/api/login", json={"user": user, "password": password})

    async def act(self, name, csrf=None, body=None, cookies=True, headers=None):
        h = dict(headers or {})
        if csrf is not None:
            h["X-CSRF-Token"] = csrf
        if not cookies:
            self.client.session.cookie_jar.clear()
        return await self.client.post("/api/action/" + name, json={"confirmed": True} if body is None else body,
                                      headers=h)


def run(coroutine):
    asyncio.run(coroutine)


def test_the_page_is_self_contained_and_small():
    total = 0
    for name in ("index.html", "app.js", "style.css"):
        text = open(os.path.join(server.STATIC_DIR, name)).read()
        total += len(text.encode())
        assert not re.search(r"(https?:)?//[a-z0-9.-]+\.[a-z]{2,}", text, re.I), name + " refers to another site"
    assert total < 300 * 1024


def test_page_and_headers(tmp_path):
    async def body():
        async with Site(tmp_path) as site:
            r = await site.client.get("/")
            assert r.status == 200 and "<script src=\"app.js\">" in await r.text()
            assert "default-src 'self'" in r.headers["Content-Security-Policy"]
            assert r.headers["X-Frame-Options"] == "DENY"
            for path in ("/app.js", "/style.css", "/api/snapshot"):
                assert (await site.client.get(path)).status == 200
            snap = await (await site.client.get("/api/snapshot")).json()
            assert snap["banner"]["headline"] == "Printing layer 1 of 2"
            assert (await site.client.get("/api/session")).status == 401
    run(body())


def test_a_wrong_password_is_refused_recorded_and_rate_limited(tmp_path):
    async def body():
        async with Site(tmp_path) as site:
            for _ in range(3):
                r = await site.login("wrong password")
                assert r.status == 401
                assert "cdpr_session" not in r.cookies
            r = await site.login()
            assert r.status == 429 and int(r.headers["Retry-After"]) > 0
            assert (await site.login(user="nobody")).status == 429  # the same address
            entries = action_log.read_log(site.log_path)
            assert [(e["user"], e["action"], e["success"]) for e in entries][:3] == [("ana", "login", False)] * 3
            assert (await site.client.post("/api/login", data="user=ana")).status == 400
            assert (await site.client.post("/api/login", json={"user": "ana"})).status == 400
    run(body())


def test_the_session_cookie(tmp_path):
    async def body(https):
        async with Site(tmp_path, https=https) as site:
            r = await site.login()
            assert r.status == 200
            cookie = r.headers["Set-Cookie"]
            assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and "Path=/" in cookie
            assert ("Secure" in cookie) == https
            session = await site.client.get("/api/session")
            if https:  # a Secure cookie does not come back over plain HTTP
                assert session.status == 401
            else:
                assert (await session.json())["csrf"] == (await r.json())["csrf"]
    run(body(False))
    run(body(True))


def test_refused_actions_change_nothing(tmp_path):
    async def body():
        async with Site(tmp_path) as site:
            csrf = (await (await site.login()).json())["csrf"]
            assert (await site.act("pause", csrf=csrf, cookies=False)).status == 401
            csrf = (await (await site.login()).json())["csrf"]
            assert (await site.act("pause")).status == 403
            assert (await site.act("pause", csrf=csrf[:-1] + "x")).status == 403
            assert (await site.act("pause", csrf=csrf, headers={"Origin": "http://evil.example"})).status == 403
            for bad in ({}, {"confirmed": "yes"}, {"confirmed": True, "more": 1}, [1]):
                assert (await site.act("pause", csrf=csrf, body=bad)).status == 400
            r = await site.client.post("/api/action/pause", data="confirmed", headers={"X-CSRF-Token": csrf})
            assert r.status == 400
            assert (await site.act("launch", csrf=csrf)).status == 400
            r = await site.act("recover", csrf=csrf)  # the driver has not stopped: not now
            assert r.status == 409 and "not now" in (await r.json())["message"]
            assert site.backend.calls == []
            assert [e["action"] for e in site.published] == ["login", "login", "recover"]
    run(body())


def test_an_action_is_answered_with_the_services_answer_and_recorded(tmp_path):
    async def body():
        async with Site(tmp_path) as site:
            csrf = (await (await site.login()).json())["csrf"]
            r = await site.act("pause", csrf=csrf)
            assert r.status == 200
            assert await r.json() == {"success": True, "message": "ok: paused", "time": "2001-09-09T01:46:40.000+00:00"}
            r = await site.act("resume", csrf=csrf)
            assert (await r.json())["success"] is False
            assert site.backend.calls == ["pause", "resume"]
            entries = action_log.read_log(site.log_path)[-2:]
            assert [(e["user"], e["action"], e["success"], e["message"]) for e in entries] == [
                ("ana", "pause", True, "ok: paused"), ("ana", "resume", False, "nothing to resume (printing)")]
            assert site.published[-1]["action"] == "resume" and site.published[-1]["client"] == "127.0.0.1"
            r = await site.client.post("/api/logout", json={}, headers={"X-CSRF-Token": csrf})
            assert r.status == 200
            assert (await site.act("pause", csrf=csrf)).status == 401
            assert site.backend.calls == ["pause", "resume"]
    run(body())


def test_the_websocket_pushes_the_plan_the_map_and_the_status(tmp_path):
    async def body():
        async with Site(tmp_path) as site:
            ws = await site.client.ws_connect("/ws")
            kinds = [json.loads((await ws.receive(timeout=5)).data)["type"] for _ in range(4)]
            assert kinds == ["plan", "map", "status", "status"]
            await ws.close()
    run(body())


def test_a_private_view_needs_a_session(tmp_path):
    async def body():
        async with Site(tmp_path, public=False) as site:
            assert (await site.client.get("/api/snapshot")).status == 401
            r = await site.client.get("/ws", headers={"Connection": "Upgrade", "Upgrade": "websocket",
                                                      "Sec-WebSocket-Version": "13",
                                                      "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ=="})
            assert r.status == 401
            assert (await site.client.get("/")).status == 200  # the login form
            await site.login()
            assert (await site.client.get("/api/snapshot")).status == 200
            ws = await site.client.ws_connect("/ws")
            assert json.loads((await ws.receive(timeout=5)).data)["type"] == "plan"
            await ws.close()
    run(body())



def test_the_pushed_json_has_no_nan():
    def refuse(name):
        raise ValueError("not JSON: " + name)
    text = server.dumps({"a": float("nan"), "b": [float("inf"), 1.5, (2.0, float("-inf"))], "c": "x"})
    assert json.loads(text, parse_constant=refuse) == {"a": None, "b": [None, 1.5, [2.0, None]], "c": "x"}


def test_https_with_a_certificate(tmp_path):
    cert, key = str(tmp_path / "cert.pem"), str(tmp_path / "key.pem")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out", cert,
                    "-days", "1", "-subj", "/CN=localhost"], check=True, capture_output=True)
    site = Site(tmp_path, https=True)

    async def body():
        import aiohttp
        runner = await server.start(site.server, "127.0.0.1", 0, server.tls_context(cert, key))
        port = runner.addresses[0][1]
        try:
            async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as client:
                url = "https://127.0.0.1:%d" % port
                r = await client.post(url + "/api/login", json={"user": "ana", "password": PASSWORD}, ssl=False)
                assert r.status == 200 and "Secure" in r.headers["Set-Cookie"]
                assert "Strict-Transport-Security" in r.headers
                csrf = (await r.json())["csrf"]
                r = await client.post(url + "/api/action/pause", json={"confirmed": True},
                                      headers={"X-CSRF-Token": csrf}, ssl=False)
                assert r.status == 200 and site.backend.calls == ["pause"]
                with pytest.raises(aiohttp.ClientError):
                    await client.get("http://127.0.0.1:%d/" % port)
        finally:
            await runner.cleanup()
    run(body())
