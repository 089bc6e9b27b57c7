"""A progress bar on stderr for the operator tools: one line rewritten in place on a terminal,
a line every 10 % otherwise (logs of unattended runs stay short)."""
import sys
import time


class Progress:
    def __init__(self, total, label, stream=None, width=30):
        self.total = max(1, int(total))
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.done = 0
        self.start = time.monotonic()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.last_decile = -1

    def update(self, step=1):
        self.done = min(self.total, self.done + step)
        fraction = self.done / self.total
        if self.tty:
            filled = int(round(self.width * fraction))
            self.stream.write("\r%s [%s%s] %3d %% %s" % (
                self.label, "#" * filled, "." * (self.width - filled), int(100 * fraction),
                self._eta(fraction)))
            self.stream.flush()
        else:
            decile = int(10 * fraction)
            if decile != self.last_decile:
                self.last_decile = decile
                self.stream.write("%s %3d %% %s\n" % (self.label, 10 * decile, self._eta(fraction)))
                self.stream.flush()

    def _eta(self, fraction):
        elapsed = time.monotonic() - self.start
        if fraction <= 0.0 or fraction >= 1.0:
            return "(%.1f s)" % elapsed
        return "(%.1f s, %.0f s left)" % (elapsed, elapsed * (1.0 - fraction) / fraction)

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
