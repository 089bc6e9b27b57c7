"""Running statistics of the report: mean and variance without keeping the samples (Welford),
a log-binned distribution for quantiles, and time series reduced to fixed bins for the
figures (a week of 100 Hz samples stays a few thousand rows)."""
import math

import numpy as np


class Stat:
    """Running mean, variance, extremes (Welford)."""

    def __init__(self):
        self.n = 0
        self.mean = 0.0
        self.m2 = 0.0
        self.max_abs = 0.0

    def add(self, value):
        self.n += 1
        delta = value - self.mean
        self.mean += delta / self.n
        self.m2 += delta * (value - self.mean)
        self.max_abs = max(self.max_abs, abs(value))

    @property
    def variance(self):
        return self.m2 / (self.n - 1) if self.n > 1 else 0.0


class LogHistogram:
    """A distribution of positive values in log-spaced bins: quantiles to 2 % without keeping
    the samples (a week of 100 Hz states)."""

    def __init__(self, lo=0.1, hi=1e7, bins=1000):
        self.edges = np.geomspace(lo, hi, bins + 1)
        self.counts = np.zeros(bins + 2, dtype=np.int64)  # under, bins..., over
        self.stat = Stat()
        self.max = 0.0
        self._pending = []

    def add(self, value):
        if math.isfinite(value) and value >= 0.0:
            self._pending.append(value)
            self.stat.add(value)
            self.max = max(self.max, value)
            if len(self._pending) >= 20000:
                self.flush()

    def flush(self):
        if self._pending:
            k = np.searchsorted(self.edges, np.asarray(self._pending), side="right")
            self.counts += np.bincount(k, minlength=len(self.counts))
            self._pending = []

    def quantile(self, q):
        self.flush()
        total = self.counts.sum()
        if total == 0:
            return float("nan")
        k = int(np.searchsorted(np.cumsum(self.counts), q * total))
        k = min(max(k, 1), len(self.edges) - 1)
        return min(self.max, float(math.sqrt(self.edges[k - 1] * self.edges[k])))


class Series:
    """A time series reduced to fixed bins of run time: mean, min and max per bin (channels)."""

    def __init__(self, bin_s, channels=1):
        self.bin_s = bin_s
        self.channels = channels
        self.rows = []  # [t_mean, n, sum..., min..., max...]
        self._key = None
        self._acc = None

    def add(self, run_t, values):
        key = int(run_t // self.bin_s)
        if key != self._key:
            self._close()
            self._key = key
            self._acc = [0.0, 0, [0.0] * self.channels, list(values), list(values)]
        acc = self._acc
        acc[0] += run_t
        acc[1] += 1
        for i, v in enumerate(values):
            acc[2][i] += v
            acc[3][i] = min(acc[3][i], v)
            acc[4][i] = max(acc[4][i], v)

    def _close(self):
        if self._acc is not None and self._acc[1] > 0:
            n = self._acc[1]
            self.rows.append([self._acc[0] / n] + [s / n for s in self._acc[2]] + self._acc[3] +
                             self._acc[4])
        self._acc = None

    def arrays(self):
        """(t, mean, min, max), each channel a column; empty arrays without samples."""
        self._close()
        self._key = None
        if not self.rows:
            empty = np.zeros((0, self.channels))
            return np.zeros(0), empty, empty, empty
        a = np.asarray(self.rows)
        c = self.channels
        return a[:, 0], a[:, 1:1 + c], a[:, 1 + c:1 + 2 * c], a[:, 1 + 2 * c:1 + 3 * c]
