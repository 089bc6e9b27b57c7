"""The record of what attendants did: one JSON object a line (time, user, action, success, the
service's answer, the client's address) appended to a log file and flushed at once, and
handed to a listener (the node publishes it on a topic that the bags record)."""
import collections
import datetime
import json
import os
import threading


def iso_time(epoch_s):
    return datetime.datetime.fromtimestamp(epoch_s, datetime.timezone.utc).isoformat(timespec="milliseconds")


class ActionLog:
    def __init__(self, path, listener=None, keep=50):
        self.path = path
        self.listener = listener
        self.recent = collections.deque(maxlen=keep)
        self.lock = threading.Lock()
        if path:
            directory = os.path.dirname(os.path.abspath(path))
            os.makedirs(directory, exist_ok=True)
            # Opened once, line-buffered: every record is on disk before the answer goes out.
            self.stream = open(path, "a", buffering=1)
        else:
            self.stream = None

    def record(self, epoch_s, user, action, success, message, client=""):
        entry = {"time": iso_time(epoch_s), "epoch": round(epoch_s, 3), "user": user,
                 "action": action, "success": bool(success), "message": message, "client": client}
        with self.lock:
            if self.stream is not None:
                self.stream.write(json.dumps(entry, ensure_ascii=False) + "\n")
                self.stream.flush()
            self.recent.appendleft(entry)
        if self.listener is not None:
            self.listener(entry)
        return entry

    def close(self):
        with self.lock:
            if self.stream is not None:
                self.stream.close()
                self.stream = None


def read_log(path):
    """The entries of a log file, oldest first."""
    with open(path) as stream:
        return [json.loads(line) for line in stream if line.strip()]
