"""The run's clock: the time of the messages, read in time order, with every break removed.

A silence longer than BREAK_S between two messages is not run time: between bags it is a
pause of the recording (the bags of a week are one run), inside a bag it is a jump of the
recording computer's clock (the printer publishes every 10 ms while it runs) and is reported.
"""
import datetime

BREAK_S = 10.0


def utc(stamp):
    return datetime.datetime.fromtimestamp(stamp, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


class RunClock:
    def __init__(self, infos):
        self.infos = infos  # BagInfo, for which bag a silence falls in
        self.offset = 0.0   # run time = stamp + offset
        self.last = None
        self.breaks = []    # run times where a break was removed (figures mark them)
        self.jumps = []     # (bag path, seconds, stamp before) silences inside one bag

    def advance(self, stamp):
        """Takes the next message's time (never older than the last one): True when a break
        was removed before it."""
        if self.last is None:
            self.offset = -stamp
            self.last = stamp
            return False
        gap = stamp - self.last
        before = self.last
        self.last = stamp
        if gap <= BREAK_S:
            return False
        self.offset -= gap
        self.breaks.append(stamp + self.offset)
        inside = [b for b in self.infos if b.start <= before and stamp <= b.end]
        if inside:
            self.jumps.append((inside[0].path, gap, before))
        return True

    def run_time(self, stamp):
        """Run time of a stamp near the last one read (a sample a little older or newer than
        the stream's last message keeps its distance to it)."""
        return stamp + self.offset

    @property
    def elapsed(self):
        return 0.0 if self.last is None else self.last + self.offset

    def jump_notes(self):
        """[(bag path, what the report says of the jump)]."""
        return [(path, "its clock jumps %+.1f s at %s (a silence inside the bag: not counted as"
                 " time)" % (gap, utc(before))) for path, gap, before in self.jumps]
