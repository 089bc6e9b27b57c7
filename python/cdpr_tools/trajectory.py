"""Trajectory files of the controller (config/trajectories/*.yaml) and their curve: the periodic
cubic spline through the points parameterised by cumulative chord length, the same curve the
controller follows (control/trajectory.cpp, checked against scipy in its tests)."""
import math

import numpy as np
import yaml
from scipy.interpolate import CubicSpline

from cdpr_tools.text_input import TextInputError, read_utf8, yaml_problem

REQUIRED_KEYS = ("name", "points", "speed", "layers", "first_layer_height", "layer_rise")


class TrajectoryError(ValueError):
    pass


class Curve:
    """The closed curve through `points` (N x 2, m)."""

    def __init__(self, points):
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 4:
            raise TrajectoryError("a curve needs at least 4 points [x, y], got shape %s" % (p.shape,))
        if not np.all(np.isfinite(p)):
            raise TrajectoryError("a curve point is not finite")
        closed = np.vstack([p, p[:1]])
        chords = np.linalg.norm(np.diff(closed, axis=0), axis=1)
        if np.any(chords <= 1e-9):
            raise TrajectoryError("two successive points coincide")
        self.points = p
        self.knots = np.concatenate([[0.0], np.cumsum(chords)])
        self.period = float(self.knots[-1])
        self.spline = CubicSpline(self.knots, closed, bc_type="periodic")

    def at(self, u):
        return self.spline(np.mod(u, self.period))

    def sample(self, count):
        u = np.linspace(0.0, self.period, int(count), endpoint=False)
        return u, self.at(u)

    def length(self, count=20000):
        _, xy = self.sample(count)
        closed = np.vstack([xy, xy[:1]])
        return float(np.sum(np.linalg.norm(np.diff(closed, axis=0), axis=1)))

    def curvature_radius(self, count=20000):
        """Radius of curvature at `count` equally spaced parameters (m; inf where straight)."""
        u = np.linspace(0.0, self.period, int(count), endpoint=False)
        d1 = self.spline(u, 1)
        d2 = self.spline(u, 2)
        cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        speed = np.linalg.norm(d1, axis=1)
        with np.errstate(divide="ignore"):
            return np.where(cross > 0.0, speed ** 3 / cross, np.inf)

    def min_speed(self, count=20000):
        """Smallest |dC/du|: near zero means a cusp."""
        u = np.linspace(0.0, self.period, int(count), endpoint=False)
        return float(np.min(np.linalg.norm(self.spline(u, 1), axis=1)))

    def self_intersections(self, count=4000):
        """Number of crossings of the curve with itself (a dense polyline, proper crossings)."""
        _, xy = self.sample(count)
        return len(polyline_crossings(np.vstack([xy, xy[:1]])))

    def distance(self, xy, count=20000):
        """Unsigned distance from each point of `xy` (M x 2) to the curve, and the arc
        parameter of the closest sample (a global search: for scoring, not for steering)."""
        u, curve = self.sample(count)
        q = np.atleast_2d(np.asarray(xy, dtype=float))
        out_d = np.empty(len(q))
        out_u = np.empty(len(q))
        for start in range(0, len(q), 512):
            block = q[start:start + 512]
            d2 = np.sum((block[:, None, :] - curve[None, :, :]) ** 2, axis=2)
            k = np.argmin(d2, axis=1)
            out_d[start:start + 512] = np.sqrt(d2[np.arange(len(block)), k])
            out_u[start:start + 512] = u[k]
        return out_d, out_u


def polyline_crossings(closed):
    """Index pairs (i, j) of non-adjacent segments of a closed polyline that cross."""
    a = closed[:-1]
    b = closed[1:]
    n = len(a)
    crossings = []
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    for i in range(n):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]
        if len(j) == 0:
            continue
        overlap = np.all((lo[j] <= hi[i]) & (hi[j] >= lo[i]), axis=1)
        j = j[overlap]
        if len(j) == 0:
            continue
        d = b[i] - a[i]
        e = b[j] - a[j]
        denom = d[0] * e[:, 1] - d[1] * e[:, 0]
        w = a[j] - a[i]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / denom
            t = (w[:, 0] * d[1] - w[:, 1] * d[0]) / denom
        hit = (np.abs(denom) > 1e-15) & (s >= 0) & (s < 1) & (t >= 0) & (t < 1)
        crossings.extend((i, int(k)) for k in j[hit])
    return crossings


def _shown(value, limit=80):
    """A value in an error message: one line, cut to `limit` characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[:limit] + "..."


def _finite_number(value):
    """A YAML int or float (not a bool, not text) with a finite double value."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _points(value):
    """The points of a trajectory file as an N x 2 array: each [x, y], two finite numbers (a
    quoted number is text, as for the controller's loader)."""
    if not isinstance(value, list):
        raise TrajectoryError("must be a list of [x, y] points (m)")
    if len(value) < 4:
        raise TrajectoryError("%d point%s: a closed curve needs at least 4 points"
                              % (len(value), "" if len(value) == 1 else "s"))
    for i, p in enumerate(value):
        if not (isinstance(p, list) and len(p) == 2 and all(_finite_number(c) for c in p)):
            raise TrajectoryError("[%d] = %s: must be [x, y], two finite numbers (m)" % (i, _shown(p)))
    return np.array(value, dtype=float)


def load(path):
    """The `trajectory:` section of a file, validated: a dict with the required keys and a
    Curve under "curve". Errors (one line) name the file, the key, the value and why."""
    try:
        document = yaml.safe_load(read_utf8(path))
    except TextInputError as error:
        raise TrajectoryError(str(error))
    except yaml.YAMLError as error:
        raise TrajectoryError("%s:%s (not YAML)" % (path, yaml_problem(error)))
    if not isinstance(document, dict) or not isinstance(document.get("trajectory"), dict):
        raise TrajectoryError("%s: no 'trajectory:' section" % path)
    section = document["trajectory"]
    for key in REQUIRED_KEYS:
        if key not in section:
            raise TrajectoryError("%s: trajectory.%s is missing" % (path, key))
    for key in ("speed", "first_layer_height", "layer_rise"):
        value = section[key]
        if not _finite_number(value):
            raise TrajectoryError("%s: trajectory.%s = %s: not a finite number" % (path, key, _shown(value)))
    if section["speed"] <= 0.0:
        raise TrajectoryError("%s: trajectory.speed = %r: must be > 0" % (path, section["speed"]))
    layers = section["layers"]
    if isinstance(layers, bool) or not isinstance(layers, int) or layers < 1:
        raise TrajectoryError("%s: trajectory.layers = %s: must be an integer >= 1" % (path, _shown(layers)))
    try:
        curve = Curve(_points(section["points"]))
    except TrajectoryError as error:
        raise TrajectoryError("%s: trajectory.points: %s" % (path, error))
    result = dict(section)
    result["curve"] = curve
    return result


def dump(path, name, points, speed=0.03, layers=146, first_layer_height=1.0, layer_rise=0.0,
         comment=None, extra=None):
    """Writes a trajectory file in the controller's format (points rounded to 0.1 mm)."""
    lines = []
    if comment:
        lines.extend("# " + line for line in comment.splitlines())
    lines.append("trajectory:")
    lines.append("  name: %s" % yaml.safe_dump(str(name), default_style='"').strip())
    lines.append("  points:")
    for x, y in np.asarray(points, dtype=float):
        lines.append("    - [%.4f, %.4f]" % (x, y))
    lines.append("  speed: %r" % float(speed))
    lines.append("  layers: %d" % int(layers))
    lines.append("  first_layer_height: %r" % float(first_layer_height))
    lines.append("  layer_rise: %r" % float(layer_rise))
    for key, value in (extra or {}).items():
        # One line per key: a wrapped flow collection would continue at the key's indentation.
        lines.append("  %s: %s" % (key, yaml.safe_dump(value, default_flow_style=True,
                                                       width=1 << 20).strip()))
    with open(path, "w") as stream:
        stream.write("\n".join(lines) + "\n")


def crossings(closed):
    """Crossings of a closed polyline with itself: the index pairs (i, j) of
    polyline_crossings (same test, same order) with the crossing points and the angles between
    the two strands (deg, 0..90). A grid of cells twice the longest segment keeps it near
    linear in the number of segments: two crossing segments start in neighbouring cells."""
    a = np.asarray(closed[:-1], dtype=float)
    b = np.asarray(closed[1:], dtype=float)
    n = len(a)
    none = (np.zeros((0, 2), dtype=int), np.zeros((0, 2)), np.zeros(0))
    if n < 4:
        return none
    cell_size = 2.0 * max(float(np.max(np.linalg.norm(b - a, axis=1))), 1e-12)
    cell = np.floor((a - a.min(axis=0)) / cell_size).astype(np.int64)
    stride = int(cell[:, 1].max()) + 3
    key = (cell[:, 0] + 1) * stride + cell[:, 1] + 1
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    first, second = [], []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            lo = np.searchsorted(sorted_key, key + dx * stride + dy, side="left")
            hi = np.searchsorted(sorted_key, key + dx * stride + dy, side="right")
            counts = hi - lo
            within = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
            first.append(np.repeat(np.arange(n), counts))
            second.append(order[np.repeat(lo, counts) + within])
    i = np.concatenate(first)
    j = np.concatenate(second)
    keep = (j >= i + 2) & ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    d = b[i] - a[i]
    e = b[j] - a[j]
    denom = d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]
    w = a[j] - a[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / denom
        t = (w[:, 0] * d[:, 1] - w[:, 1] * d[:, 0]) / denom
    hit = (np.abs(denom) > 1e-15) & (s >= 0) & (s < 1) & (t >= 0) & (t < 1)
    i, j, s, d, e = i[hit], j[hit], s[hit], d[hit], e[hit]
    rank = np.lexsort((j, i))
    i, j, s, d, e = i[rank], j[rank], s[rank], d[rank], e[rank]
    points = a[i] + s[:, None] * d
    cosine = np.abs(np.sum(d * e, axis=1)) / (np.linalg.norm(d, axis=1) * np.linalg.norm(e, axis=1))
    angles = np.degrees(np.arccos(np.minimum(1.0, cosine)))
    return np.c_[i, j], points, angles
