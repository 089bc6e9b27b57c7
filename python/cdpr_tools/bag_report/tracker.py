"""The closest point of the trajectory to B, followed along the arc length as the controller
and the main job's referee do, so that at a self-intersection it keeps its branch."""
import bisect
import math

import numpy as np

TRACK_WINDOW_M = 0.15   # a followed update searches within this arc length of the last point
# A resumed search (printing starts again, or samples come back after a gap) keeps the last
# point's neighbourhood when B is this close to it, else it searches the whole curve: the
# printer resumes where it stopped, and anything farther is a different place on the curve.
RESUME_DISTANCE_M = 0.05
# A whole-curve search keeps every branch B is about as close to (within this of the closest):
# at a crossing, or between two strands, which one B follows shows only once it moves on. A
# branch is dropped once B is this much farther from it than from the closest one.
BRANCH_MARGIN_M = 0.01

GLOBAL, FOLLOW, RESUME = "global", "follow", "resume"


class PathTracker:
    """Closest point on the trajectory: coarse on a dense polyline of the controller's spline,
    then Newton on the spline itself (its own cubic pieces, evaluated by hand: this runs for
    every sample of a week).

    Where the search starts is the caller's: GLOBAL over the whole curve (where printing
    starts: B is on the curve there, wherever it came from), FOLLOW within TRACK_WINDOW_M of
    the last point (every sample while printing), RESUME (the last point's neighbourhood if B
    is still within RESUME_DISTANCE_M of it, else GLOBAL). A GLOBAL search that finds B as
    close to two branches (a start on a crossing) follows both until B leaves one: the choice
    never rests on the last bits of the arithmetic."""

    def __init__(self, curve, spacing_m=0.005):
        count = max(200, int(math.ceil(curve.length() / spacing_m)))
        _, xy = curve.sample(count)
        self.du = curve.period / count
        self.period = curve.period
        self.xy = xy
        seg = np.diff(np.vstack([xy, xy[:1]]), axis=0)
        self.seg = seg
        self.seg_len = np.linalg.norm(seg, axis=1)
        self.seg_len2 = np.maximum(self.seg_len ** 2, 1e-18)
        self.s_at = np.concatenate([[0.0], np.cumsum(self.seg_len)[:-1]])
        self.length = float(np.sum(self.seg_len))
        self.n = len(xy)
        self.window = int(math.ceil(TRACK_WINDOW_M / (self.length / self.n))) + 1
        self.knots = curve.knots.tolist()
        c = curve.spline.c  # (4, pieces, 2): highest power first
        self.coef = [[tuple(c[p, i, d] for p in range(4)) for d in range(2)] for i in range(c.shape[1])]
        self.branches = []  # [polyline index, laps] of each branch still followed; best first
        # True when the last update did not follow on from the one before (a search of the
        # whole curve, or the closest of several branches changed): its s is not a step.
        self.switched = True

    @property
    def k(self):
        return self.branches[0][0] if self.branches else None

    def _eval(self, u):
        """C(u), C'(u), C''(u) as (x, y) tuples."""
        i = min(max(bisect.bisect_right(self.knots, u) - 1, 0), len(self.coef) - 1)
        h = u - self.knots[i]
        out = []
        for a, b, c, d in self.coef[i]:
            out.append((((a * h + b) * h + c) * h + d, (3 * a * h + 2 * b) * h + c, 6 * a * h + 2 * b))
        (x, dx, ddx), (y, dy, ddy) = out
        return (x, y), (dx, dy), (ddx, ddy)

    def _feet(self, p, idx):
        """Fraction along each segment of `idx` of p's foot, and the squared distances."""
        a = self.xy[idx]
        d = self.seg[idx]
        w = p[None, :] - a
        # minimum(maximum()) rather than clip: numpy's clip checks its bounds at every call
        t = np.minimum(np.maximum(np.einsum("ij,ij->i", w, d) / self.seg_len2[idx], 0.0), 1.0)
        foot = a + t[:, None] * d
        r = p[None, :] - foot
        return t, np.einsum("ij,ij->i", r, r)

    def _follow(self, p, k):
        """(index, fraction, squared distance) of the closest segment within the window of k."""
        idx = np.arange(k - self.window, k + self.window + 1) % self.n
        t, d2 = self._feet(p, idx)
        j = int(np.argmin(d2))
        return int(idx[j]), float(t[j]), float(d2[j])

    def _search_all(self, p):
        """Every branch B is about as close to: the local minima of the distance along the
        curve within BRANCH_MARGIN_M of the closest, one per stretch of curve."""
        idx = np.arange(self.n)
        t, d2 = self._feet(p, idx)
        d = np.sqrt(d2)
        minima = np.flatnonzero((d <= np.roll(d, 1)) & (d <= np.roll(d, -1)) &
                                (d <= d.min() + BRANCH_MARGIN_M))
        found = []
        for k in minima[np.argsort(d[minima], kind="stable")].tolist():
            if all(self._apart(k, other[0]) for other in found):
                found.append((k, float(t[k]), float(d2[k])))
        return found

    def _apart(self, k, other):
        step = abs(k - other) % self.n
        return min(step, self.n - step) > 2 * self.window

    def _laps(self, before, after, laps):
        step = after - before
        if step < -self.n // 2:
            return laps + 1
        if step > self.n // 2:
            return laps - 1
        return laps

    def _locate(self, p, search):
        """The closest segment (index, fraction) after a search; updates the branches."""
        if search == RESUME and self.branches:
            k, t, d2 = self._follow(p, self.branches[0][0])
            if d2 <= RESUME_DISTANCE_M ** 2:
                self.branches = [[k, self.branches[0][1]]]
                self.switched = True
                return k, t
        if search != FOLLOW or not self.branches:
            laps = self.branches[0][1] if self.branches else 0
            found = self._search_all(p)
            self.branches = [[k, laps] for k, _, _ in found]
            self.switched = True
            return found[0][0], found[0][1]
        followed = []
        for order, (k0, laps) in enumerate(self.branches):
            k, t, d2 = self._follow(p, k0)
            followed.append((d2, k, t, self._laps(k0, k, laps), order))
        followed.sort(key=lambda f: f[0])
        best = math.sqrt(followed[0][0])
        kept = []
        for d2, k, t, laps, order in followed:
            if math.sqrt(d2) <= best + BRANCH_MARGIN_M and all(self._apart(k, b[1]) for b in kept):
                kept.append((d2, k, t, laps, order))
        self.branches = [[k, laps] for _, k, _, laps, _ in kept]
        self.switched = kept[0][4] != 0
        return kept[0][1], kept[0][2]

    def update(self, x, y, search=FOLLOW):
        """(signed lateral error m, positive to the left of travel; arc length s m; unwrapped s)."""
        p = np.array([x, y])
        k, t = self._locate(p, search)
        # Newton on the spline parameter, kept within the polyline's neighbouring segments
        u0 = (k + t) * self.du
        u = u0
        for _ in range(4):
            c, c1, c2 = self._eval(u % self.period)
            rx, ry = c[0] - x, c[1] - y
            f = rx * c1[0] + ry * c1[1]
            df = c1[0] * c1[0] + c1[1] * c1[1] + rx * c2[0] + ry * c2[1]
            if df <= 0.0:
                break
            u = min(max(u - f / df, u0 - self.du), u0 + self.du)
        c, c1, _ = self._eval(u % self.period)
        rx, ry = x - c[0], y - c[1]
        cross = c1[0] * ry - c1[1] * rx
        error = math.copysign(math.hypot(rx, ry), cross) if cross != 0.0 else 0.0
        fu = u / self.du
        base = math.floor(fu)
        s = self.s_at[base % self.n] + (fu - base) * self.seg_len[base % self.n]
        unwrapped = s + (self.branches[0][1] + (base // self.n)) * self.length
        return error, s % self.length, unwrapped
