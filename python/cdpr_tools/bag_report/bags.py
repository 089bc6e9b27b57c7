"""The printer's bags as one stream of messages in time order.

The bags are opened together and merged by their record times; each message is then ordered
by its own time (its header stamp, else its record time) through a bounded reorder buffer, so
that bags given in any order, overlapping bags and bags whose messages were written out of
order are read in time order. A message present in two bags (the same bag twice, a copy, two
recorders) is read once. What could not be read in order is counted and reported, never
guessed at."""
import heapq
import os
import struct

ROSBAG_MAGIC = b"#ROSBAG V"
# Messages held to put the stream in time order (a few minutes of the printer's topics, a few
# hundred MB at most): a bag written in any order up to this many messages is read sorted;
# beyond it, a message older than those already read is counted, not used.
REORDER_MESSAGES = 200000


class BagInfo:
    def __init__(self, path, start, end, counts):
        self.path = path
        self.start = start
        self.end = end
        self.counts = counts  # topic -> messages


class BagProblems:
    """What a bag's reading met, per bag: read stops, messages out of order, duplicates."""

    def __init__(self):
        self.unreadable = None    # why the bag could not be opened (its index)
        self.read_stopped = None  # why the reading stopped early
        self.read = 0
        self.late = 0          # older than messages already used: not used
        self.duplicates = 0    # also in another bag (or twice in this one): read once


def _not_a_bag(path):
    """Why `path` cannot be a bag before rosbag is asked (None when it may be one)."""
    if os.path.isdir(path):
        return "a directory, not a bag (give the bag files, e.g. %s)" % os.path.join(path, "*.bag")
    if not os.path.lexists(path):
        return "no such file"
    if not os.path.exists(path):
        return "a symlink to nothing (%s)" % os.readlink(path)
    if not os.path.isfile(path):
        return "not a regular file"
    try:
        with open(path, "rb") as stream:
            head = stream.read(len(ROSBAG_MAGIC))
    except OSError as error:
        return "cannot read: %s" % error.strerror
    if not head:
        return "empty file"
    if head != ROSBAG_MAGIC:
        return "not a rosbag (it does not start with %r)" % ROSBAG_MAGIC.decode()
    return None


def inspect_bags(paths, topics):
    """Opens every bag (its chunk records): (readable BagInfo sorted by start time, [(path,
    why)]). A path given twice (or two names of one file) is read once."""
    import rosbag

    good, bad, seen = [], [], {}
    for path in paths:
        why = _not_a_bag(path)
        if why is not None:
            bad.append((path, why))
            continue
        real = os.path.realpath(path)
        if real in seen:
            bad.append((path, "the same file as %s: read once" % seen[real]))
            continue
        seen[real] = path
        try:
            # Chunk records only (start, end, counts): the index is read once, in the full pass.
            with rosbag.Bag(path, "r", skip_index=True) as bag:
                info = bag.get_type_and_topic_info()
                counts = {t: v.message_count for t, v in info.topics.items()}
                if sum(counts.values()) == 0:
                    bad.append((path, "no messages"))
                    continue
                if not any(t in counts for t in topics):
                    bad.append((path, "none of the printer's topics (%s)" % ", ".join(sorted(counts)[:4])))
                    continue
                good.append(BagInfo(path, bag.get_start_time(), bag.get_end_time(), counts))
        except Exception as error:  # noqa: BLE001 - rosbag raises many kinds for a bad file
            bad.append((path, why_unreadable(error)))
    good.sort(key=lambda b: (b.start, b.end, b.path))
    return good, bad


def why_unreadable(error):
    text = str(error).strip().splitlines()
    text = text[0] if text else ""
    name = type(error).__name__
    if name == "ROSBagUnindexedException":
        return "unindexed: truncated or not closed (rosbag reindex may recover it)"
    if isinstance(error, UnicodeDecodeError):
        return "not a rosbag: its records are not readable (a damaged or foreign file)"
    return "%s: %s" % (name, text) if text else name


def overlaps(infos):
    """[(earlier bag, later bag, seconds in common)] of the bags' recorded spans."""
    out = []
    for i, a in enumerate(infos):
        for b in infos[i + 1:]:
            common = min(a.end, b.end) - max(a.start, b.start)
            if common > 0.0:
                out.append((a, b, common))
    return out


def header_stamp(raw, t):
    """The message's own time: its header stamp (read from the serialized bytes: seq, secs,
    nsecs lead every message with a Header), else the record time t."""
    pytype = raw[4]
    if getattr(pytype, "_has_header", False) and len(raw[1]) >= 12:
        secs, nsecs = struct.unpack_from("<II", raw[1], 4)
        if secs or nsecs:
            return secs + 1e-9 * nsecs
    return t.to_sec()


class BagStream:
    """Iterates (stamp, topic, raw, bag index) over the bags in time order (equal stamps in
    the order of `topics`); `unordered` topics (e.g. the structure clouds: large, and
    order-free within a layer) skip the reorder buffer. A bag is opened (its index read into
    memory) when the stream reaches its start and closed once read: only bags that overlap
    are open together. `opened` hands over bags already open (index -> rosbag.Bag), `failed`
    those known not to open (index -> why). problems[i] says what bag i met."""

    def __init__(self, infos, topics, unordered=(), capacity=None, opened=None, failed=None):
        self.infos = infos  # sorted by start time
        self.opened = dict(opened or {})
        self.topics = list(topics)
        self.rank = {topic: k for k, topic in enumerate(self.topics)}
        self.unordered = set(unordered)
        self.capacity = REORDER_MESSAGES if capacity is None else capacity
        self.problems = [BagProblems() for _ in infos]
        for index, why in (failed or {}).items():
            self.problems[index].unreadable = why
        self.last_stamp = None
        self._recent = {}  # topic -> (stamp, {serialized bytes at that stamp})

    def close(self):
        for bag in self.opened.values():
            bag.close()
        self.opened = {}

    def _read(self, index):
        """One bag's messages in record-time order; a read error ends that bag, noted."""
        problems = self.problems[index]
        if problems.unreadable:
            return
        bag = self.opened.pop(index, None)
        if bag is None:
            import rosbag

            try:
                bag = rosbag.Bag(self.infos[index].path, "r")  # reads the index: the full check
            except Exception as error:  # noqa: BLE001 - rosbag raises many kinds for a bad file
                problems.unreadable = why_unreadable(error)
                return
        try:
            for topic, raw, t in bag.read_messages(topics=self.topics, raw=True):
                problems.read += 1
                yield t.to_nsec(), index, topic, raw, t
        except Exception as error:  # noqa: BLE001 - a bad chunk: keep what was read
            problems.read_stopped = "read stopped after %d messages: %s" % (
                problems.read, why_unreadable(error))
        finally:
            bag.close()

    def _merged(self):
        """The bags' messages by record time."""
        heap = []
        waiting = 0  # infos[waiting:] not opened yet

        def push(index, source):
            item = next(source, None)
            if item is not None:
                heapq.heappush(heap, (item[0], index, item, source))

        while heap or waiting < len(self.infos):
            while waiting < len(self.infos) and (
                    not heap or 1e9 * self.infos[waiting].start - 1e3 <= heap[0][0]):
                push(waiting, self._read(waiting))
                waiting += 1
            if heap:
                _, index, item, source = heapq.heappop(heap)
                yield item
                push(index, source)

    def _fresh(self, stamp, topic, raw, index):
        """False for a message already read (same topic, time and bytes) or older than what
        has been used; counts it."""
        if self.last_stamp is not None and stamp < self.last_stamp:
            self.problems[index].late += 1
            return False
        recent = self._recent.get(topic)
        if recent is not None and recent[0] == stamp:
            if raw[1] in recent[1]:
                self.problems[index].duplicates += 1
                return False
            recent[1].add(raw[1])
        else:
            self._recent[topic] = (stamp, {raw[1]})
        self.last_stamp = stamp
        return True

    def __iter__(self):
        held = []
        order = 0
        for _, index, topic, raw, t in self._merged():
            stamp = header_stamp(raw, t)
            if topic in self.unordered:
                yield stamp, topic, raw, index
                continue
            # Equal stamps in the order of `topics` (the samples of B before what refers to
            # them): the same order however the bag was written.
            heapq.heappush(held, (stamp, self.rank[topic], order, topic, raw, index))
            order += 1
            if len(held) > self.capacity:
                stamp, _, _, topic, raw, index = heapq.heappop(held)
                if self._fresh(stamp, topic, raw, index):
                    yield stamp, topic, raw, index
        while held:
            stamp, _, _, topic, raw, index = heapq.heappop(held)
            if self._fresh(stamp, topic, raw, index):
                yield stamp, topic, raw, index
