"""Who may act on the printer: a users file of salted password hashes (PBKDF2-HMAC-SHA256),
sessions with their CSRF token, and a rate limit on login attempts.

Users file: one user a line, `name:pbkdf2_sha256$<iterations>$<salt, base64>$<hash, base64>`;
`#` starts a comment. Read again whenever it changes, so an added user can log in at once.
PBKDF2 rather than a memory-hard hash: a check sweeps no megabytes of memory beside the
printer's real-time nodes on the same computer, it only costs CPU time (~0.3-1 s)."""
import base64
import collections
import hashlib
import hmac
import os
import re
import secrets
import tempfile
import threading

NAME = re.compile(r"[A-Za-z0-9_.@-]{1,64}")
ITERATIONS = 600000  # OWASP's figure for PBKDF2-HMAC-SHA256
_MIN_PASSWORD = 8


class UsersFileError(ValueError):
    pass


def hash_password(password, salt=None, iterations=ITERATIONS):
    salt = salt if salt is not None else secrets.token_bytes(16)
    digest = hashlib.pbkdf2_hmac("sha256", password.encode("utf-8"), salt, iterations)
    return "pbkdf2_sha256$%d$%s$%s" % (iterations, base64.b64encode(salt).decode(),
                                       base64.b64encode(digest).decode())


def _parse_hash(text):
    parts = text.split("$")
    if len(parts) != 4 or parts[0] != "pbkdf2_sha256":
        raise ValueError("not pbkdf2_sha256$iterations$salt$hash")
    iterations = int(parts[1])
    if not 1000 <= iterations <= 10 ** 8:
        raise ValueError("%d iterations out of [1000, 1e8]" % iterations)
    salt = base64.b64decode(parts[2], validate=True)
    digest = base64.b64decode(parts[3], validate=True)
    if len(salt) < 8 or len(digest) != 32:
        raise ValueError("salt or hash of the wrong length")
    return iterations, salt, digest


def verify_password(password, stored):
    iterations, salt, digest = _parse_hash(stored)
    candidate = hashlib.pbkdf2_hmac("sha256", password.encode("utf-8"), salt, iterations)
    return hmac.compare_digest(candidate, digest)


def read_users(path):
    """{name: hash} of a users file; a bad line fails with the file, the line and why."""
    users = {}
    try:
        with open(path) as stream:
            lines = stream.read().splitlines()
    except OSError as error:
        raise UsersFileError("%s: cannot read: %s" % (path, error.strerror))
    for number, line in enumerate(lines, 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        name, sep, stored = text.partition(":")
        if not sep or not NAME.fullmatch(name):
            raise UsersFileError("%s:%d: %r: not name:hash (names: letters, digits, _ . @ -)"
                                 % (path, number, text[:40]))
        try:
            _parse_hash(stored)
        except (ValueError, TypeError) as error:
            raise UsersFileError("%s:%d: user %s: bad hash: %s" % (path, number, name, error))
        if name in users:
            raise UsersFileError("%s:%d: user %s appears twice" % (path, number, name))
        users[name] = stored
    return users


def set_user(path, name, password, iterations=ITERATIONS):
    """Adds the user to the file or changes its password (the file created 0600 if absent).
    `iterations`: PBKDF2's cost (the hash keeps it; a smaller one only for tests)."""
    if not NAME.fullmatch(name or ""):
        raise UsersFileError("user name %r: letters, digits, _ . @ - only (1-64)" % name)
    if len(password) < _MIN_PASSWORD:
        raise UsersFileError("the password must have at least %d characters" % _MIN_PASSWORD)
    users = read_users(path) if os.path.exists(path) else {}
    users[name] = hash_password(password, iterations=iterations)
    directory = os.path.dirname(os.path.abspath(path))
    fd, temporary = tempfile.mkstemp(dir=directory, prefix=".users.")
    try:
        with os.fdopen(fd, "w") as stream:
            stream.write("# attendant_web users: name:salted PBKDF2-SHA256 hash (attendant_web add-user)\n")
            for user, stored in sorted(users.items()):
                stream.write("%s:%s\n" % (user, stored))
        os.chmod(temporary, 0o600)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


class Users:
    """The users file, read again when its modification time or size changes. A missing or
    bad file lets nobody in (and says why in `problem`)."""

    def __init__(self, path):
        self.path = path
        self.users = {}
        self.signature = None
        self.problem = "no users file" if not path else None
        self._dummy = None
        self.lock = threading.Lock()  # checks run in worker threads
        self.reload()

    def reload(self):
        if not self.path:
            return
        try:
            st = os.stat(self.path)
        except OSError as error:
            self.users, self.signature = {}, None
            self.problem = "%s: %s" % (self.path, error.strerror)
            return
        signature = (st.st_mtime_ns, st.st_size, st.st_ino)
        if signature == self.signature:
            return
        try:
            self.users = read_users(self.path)
            self.problem = None if self.users else "%s: no user" % self.path
        except UsersFileError as error:
            self.users, self.problem = {}, str(error)
        self.signature = signature

    def check(self, name, password):
        """True when the password is the user's. The same work is done for an unknown user,
        so that the answer time does not tell which names exist."""
        with self.lock:
            self.reload()
            stored = self.users.get(name)
            if stored is None and self._dummy is None:
                self._dummy = hash_password(secrets.token_hex(8))
            dummy = self._dummy
        ok = verify_password(password, stored if stored else dummy)
        return bool(stored) and ok


class Sessions:
    """Logged-in sessions: a random cookie token -> (user, CSRF token, times). Idle longer
    than `idle_s` or older than `max_age_s`, a session ends."""

    def __init__(self, idle_s=4 * 3600.0, max_age_s=24 * 3600.0, limit=1000):
        self.idle_s, self.max_age_s, self.limit = idle_s, max_age_s, limit
        self.sessions = collections.OrderedDict()

    def create(self, user, now_s):
        token = secrets.token_urlsafe(32)
        self.sessions[token] = {"user": user, "csrf": secrets.token_urlsafe(32),
                                "created": now_s, "seen": now_s}
        while len(self.sessions) > self.limit:
            self.sessions.popitem(last=False)
        return token

    def get(self, token, now_s):
        """The session of a cookie token, or None (unknown, idle or too old)."""
        if not token:
            return None
        session = self.sessions.get(token)
        if session is None:
            return None
        if now_s - session["seen"] > self.idle_s or now_s - session["created"] > self.max_age_s:
            del self.sessions[token]
            return None
        session["seen"] = now_s
        return session

    def end(self, token):
        self.sessions.pop(token, None)


def csrf_ok(session, presented):
    return bool(session) and isinstance(presented, str) and hmac.compare_digest(
        session["csrf"].encode(), presented.encode("utf-8", "replace"))


class LoginLimiter:
    """At most `attempts` failed logins per `window_s` for one client address and for one user
    name; past that, logins are refused until the oldest failure leaves the window."""

    def __init__(self, attempts=5, window_s=300.0):
        self.attempts, self.window_s = attempts, window_s
        self.failures = {}  # key -> deque of times

    def _times(self, key, now_s):
        times = self.failures.get(key)
        if times is None:
            return None
        while times and now_s - times[0] > self.window_s:
            times.popleft()
        if not times:
            del self.failures[key]
            return None
        return times

    def retry_after(self, address, user, now_s):
        """Seconds to wait before another attempt (0: may try now)."""
        wait = 0.0
        for key in (("address", address), ("user", user)):
            times = self._times(key, now_s)
            if times is not None and len(times) >= self.attempts:
                wait = max(wait, self.window_s - (now_s - times[0]))
        return wait

    def failed(self, address, user, now_s):
        for key in (("address", address), ("user", user)):
            self.failures.setdefault(key, collections.deque()).append(now_s)
        if len(self.failures) > 10000:  # a flood of names: forget the quietest
            for key in list(self.failures)[:5000]:
                del self.failures[key]

    def succeeded(self, address, user):
        self.failures.pop(("user", user), None)
