"""Random closed curves for the printer (tools/design_trajectories): generated from a few
families of Fourier curves, scaled to the target length, kept only when the controller's
trajectory loader (control/trajectory.cpp) and the printing constraints accept them.

Every check is made on the curve the controller follows: the periodic chord-length spline
through the points as they are written (rounded to 0.1 mm), not on the analytic curve the
points were sampled from."""
import math

import numpy as np
import yaml

from cdpr_tools import trajectory, trajectory_limits

# The controller loader's limits, from the file it reads too (config/trajectory_limits.yaml):
# the margin to the workspace border, the cusp bounds (radius of curvature, |dC/du| of the
# chord parameterisation), the crossings, and the accepted trajectory.speed and .layers.
LIMITS = trajectory_limits.load()
WORKSPACE_MARGIN_M = LIMITS.workspace_margin_m
LOADER_MIN_RADIUS_M = LIMITS.min_radius_of_curvature_m
LOADER_MIN_PARAMETRIC_SPEED = LIMITS.min_parametric_speed
SPEED_RANGE_M_S = LIMITS.speed_range_m_s
LAYERS_RANGE = LIMITS.layers_range
MIN_SELF_INTERSECTIONS = LIMITS.min_self_intersections
# Default smallest radius of curvature: three times the loader's cusp bound and 1.5 drum
# radii (0.20 m), so that the drum, whose valve lays a strand of a few centimetres, never
# turns over its own fresh strand, and 15 times the 2 cm tracking goal so that a tracking
# error never puts B nearer the centre of curvature than the curve (the closest point stays
# unique). The machine itself is far from its limits there: at 3 cm/s the centripetal
# acceleration is 3 mm/s^2 and the cable rates change by less than a motor can in 1 ms.
DEFAULT_MIN_RADIUS_M = 0.30
# Crossings flatter than this are refused: two strands over each other along a long stretch
# print a blob, and a near-tangent crossing can be counted 0 or 2 times by a finer sampling.
MIN_CROSSING_ANGLE_DEG = 15.0
# Crossings closer together than this are refused: strands stacked through one point (the
# centre of a symmetric rosette) pile the powder into a tower.
MIN_CROSSING_SEPARATION_M = 0.10
# The written curve's length is the target within this (points are rounded to 0.1 mm).
LENGTH_TOLERANCE_M = 0.01
# Spacing of the written points along the curve: at most this, and at most half the
# smallest radius of curvature so that the spline keeps the tight turns.
MAX_POINT_SPACING_M = 0.25
MIN_POINTS = 48
# Candidates tried before giving up when none has been accepted yet, and per curve asked.
ATTEMPTS_BEFORE_FIRST = 3000
ATTEMPTS_PER_CURVE = 400

FAMILIES = ("loops", "rosette", "lissajous", "wheels")
# Draw probabilities, so that each family gives a fair share of the accepted curves (the
# rosettes pass the checks most often, the Lissajous ribbons least).
FAMILY_WEIGHTS = (0.22, 0.08, 0.35, 0.35)
REJECTIONS = ("too large for the workspace", "turn tighter than the minimum radius",
              "fewer crossings than required", "grazing crossing", "stacked crossings",
              "spline check failed")


class DesignError(ValueError):
    """Bad input or an impossible request: the message names the input and why."""


class Workspace:
    """The x-y range where B may go (the geometry file's `workspace:`), and the box the
    trajectory loader accepts (the same range minus WORKSPACE_MARGIN_M)."""

    def __init__(self, x, y, nominal_height, z, source):
        self.x = (float(x[0]), float(x[1]))
        self.y = (float(y[0]), float(y[1]))
        self.z = (float(z[0]), float(z[1]))
        self.nominal_height = float(nominal_height)
        self.source = source
        m = WORKSPACE_MARGIN_M
        self.inner_x = (self.x[0] + m, self.x[1] - m)
        self.inner_y = (self.y[0] + m, self.y[1] - m)

    @property
    def centre(self):
        return np.array([0.5 * (self.x[0] + self.x[1]), 0.5 * (self.y[0] + self.y[1])])

    def border_distance(self, xy):
        """Smallest distance from the points to the workspace border (m; < 0 outside)."""
        xy = np.atleast_2d(xy)
        return float(np.min(np.minimum.reduce([xy[:, 0] - self.x[0], self.x[1] - xy[:, 0],
                                               xy[:, 1] - self.y[0], self.y[1] - xy[:, 1]])))


def load_workspace(path):
    """The `workspace:` of a geometry file, checked: errors name the file, key, value, why."""
    try:
        with open(path) as stream:
            document = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise DesignError("%s: cannot read the geometry: %s" % (path, error))
    workspace = document.get("workspace") if isinstance(document, dict) else None
    if not isinstance(workspace, dict):
        raise DesignError("%s: no 'workspace:' section" % path)
    ranges = {}
    for key in ("x", "y", "z"):
        value = workspace.get(key)
        if (not isinstance(value, list) or len(value) != 2 or
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) and
                        math.isfinite(v) for v in value)):
            raise DesignError("%s: workspace.%s = %r: must be [min, max], two finite numbers (m)"
                              % (path, key, value))
        if not value[1] > value[0]:
            raise DesignError("%s: workspace.%s = %r: min must be below max" % (path, key, value))
        ranges[key] = value
        if key != "z" and value[1] - value[0] <= 2.0 * WORKSPACE_MARGIN_M + 0.1:
            raise DesignError("%s: workspace.%s = %r: narrower than the loader's %.2f m margins"
                              " on both sides" % (path, key, value, WORKSPACE_MARGIN_M))
    height = workspace.get("nominal_height", 0.5 * (ranges["z"][0] + ranges["z"][1]))
    if (isinstance(height, bool) or not isinstance(height, (int, float)) or
            not ranges["z"][0] <= height <= ranges["z"][1]):
        raise DesignError("%s: workspace.nominal_height = %r: must be a number inside workspace.z"
                          % (path, height))
    return Workspace(ranges["x"], ranges["y"], height, ranges["z"], path)


class Shape:
    """A closed curve p(t) = A [Re z(t), Im z(t)], z(t) = sum_n c_n exp(i n t), t in [0, 2 pi):
    the families below differ only in which frequencies and coefficients they draw."""

    def __init__(self, terms, matrix):
        self.frequencies = np.array([n for n, _ in terms], dtype=float)
        self.coefficients = np.array([c for _, c in terms], dtype=complex)
        self.matrix = np.asarray(matrix, dtype=float)

    def evaluate(self, t, order=0):
        """Position (order 0) or derivative of that order, (len(t), 2)."""
        n = self.frequencies
        phase = np.exp(1j * np.outer(t, n))
        z = phase @ (self.coefficients * (1j * n) ** order)
        return np.c_[z.real, z.imag] @ self.matrix.T


def _phase(rng):
    return np.exp(1j * rng.uniform(0.0, 2.0 * math.pi))


def _rotation_stretch(rng):
    angle = rng.uniform(0.0, 2.0 * math.pi)
    stretch = math.exp(rng.uniform(-0.2, 0.2))
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]]) @ np.diag([stretch, 1.0 / stretch])


# Each family draws a base curve and a detail (loops, lobes, harmonics); the curve is
# base + w detail, and the weight w is chosen among those for which the target length fits
# the workspace with wide enough turns (a search on one number instead of blind rejection).
def _loops(rng):
    # A smooth blob (an ellipse with a few low harmonics) carrying n small loops: an
    # epitrochoid (n > 0, loops outside) or a hypotrochoid (n < 0, loops inside) on a free base.
    base = [(1, 1.0), (-1, rng.uniform(0.0, 0.35) * _phase(rng))]
    for m in (2, -2, 3, -3):
        base.append((m, rng.uniform(0.0, 0.12) * _phase(rng)))
    n = int(rng.choice([-1, 1])) * int(rng.integers(3, 11))
    detail = [(n, _phase(rng))]
    if rng.uniform() < 0.4:
        detail.append((n + int(rng.choice([-1, 1])), 0.25 * _phase(rng)))
    return "loops", "%d loops on a blob" % n, base, detail


def _rosette(rng):
    # Farris-type "wheels on wheels": frequencies 1 + k p give a p-fold symmetric loop.
    p = int(rng.integers(3, 9))
    ks = rng.choice([-2, -1, 1, 2], size=int(rng.integers(1, 3)), replace=False)
    detail = []
    for k, weight in zip(ks, (1.0, rng.uniform(0.15, 0.6))):
        detail.append((1 + int(k) * p, weight * _phase(rng)))
    frequencies = ",".join(str(n) for n in [1] + [n for n, _ in detail])
    return "rosette", "%d-fold, frequencies %s" % (p, frequencies), [(1, 1.0)], detail


def _lissajous(rng):
    # A Lissajous figure x = sin(a t + phi), y = sin(b t) (a, b coprime) with n loops along it.
    a, b = [(1, 2), (2, 1), (2, 3), (3, 2), (1, 3), (3, 1)][int(rng.integers(0, 6))]
    phi = rng.uniform(0.3, math.pi / 2.0 - 0.3) + math.pi / 2.0 * int(rng.integers(0, 4))
    e = np.exp(1j * phi)
    base = [(a, e / 2j), (-a, -np.conj(e) / 2j), (b, 0.5), (-b, -0.5)]
    n = int(rng.choice([-1, 1])) * int(rng.integers(max(a, b) + 2, 11))
    return "lissajous", "%d:%d with %d loops" % (a, b, n), base, [(n, _phase(rng))]


def _wheels(rng):
    # Wheels on wheels without a forced symmetry: a circle and two epicycles of random
    # frequencies (the curve repeats gcd(n1 - 1, n2 - 1) times).
    n1, n2 = (int(v) for v in rng.choice([n for n in range(-10, 13) if abs(n) >= 3],
                                          size=2, replace=False))
    detail = [(n1, _phase(rng)), (n2, rng.uniform(0.2, 0.9) * _phase(rng))]
    return "wheels", "frequencies 1,%d,%d" % (n1, n2), [(1, 1.0)], detail


_GENERATORS = {"loops": _loops, "rosette": _rosette, "lissajous": _lissajous, "wheels": _wheels}
# Detail weights tried for each drawn base (relative to the base's unit size).
_WEIGHTS = np.geomspace(0.05, 4.0, 48)


class Design:
    """An accepted curve: the points written to the file and their scores."""

    def __init__(self, index, family, parameters, points, curve, scores):
        self.index = index
        self.family = family
        self.parameters = parameters
        self.points = points
        self.curve = curve
        self.scores = scores

    @property
    def stem(self):
        return "trajectory_%03d" % self.index


def _arc_resample(shape, matrix_scale, count, dense=4096):
    """`count` points of the shape (scaled) equally spaced in arc length."""
    t = np.linspace(0.0, 2.0 * math.pi, dense, endpoint=False)
    speed = np.linalg.norm(shape.evaluate(t, 1), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed + np.roll(speed, -1)) * (t[1] - t[0]))])
    wanted = np.linspace(0.0, arc[-1], count, endpoint=False)
    t_wanted = np.interp(wanted, arc, np.append(t, 2.0 * math.pi))
    return matrix_scale * shape.evaluate(t_wanted)


def closest_pair(xy):
    """Smallest distance between two of the points (m; inf for fewer than two)."""
    if len(xy) < 2:
        return math.inf
    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
    return float(np.min(d[np.triu_indices(len(xy), 1)]))


def score(curve, workspace, speed, layers, samples=4000):
    """The numbers the artist chooses by (and the checks use): length (m), smallest radius of
    curvature (m), crossings and their flattest angle (deg), distance to the workspace border
    (m), time per layer (s) and for all layers (h), the cusp test of the loader."""
    length = curve.length()
    _, xy = curve.sample(samples)
    _, points, angles = trajectory.crossings(np.vstack([xy, xy[:1]]))
    _, dense = curve.sample(int(math.ceil(length / 0.005)))
    return {
        "length_m": length,
        "min_radius_m": float(np.min(curve.curvature_radius())),
        "self_intersections": int(len(points)),
        "min_crossing_angle_deg": float(np.min(angles)) if len(angles) else 0.0,
        "crossing_separation_m": closest_pair(points),
        "border_distance_m": workspace.border_distance(dense),
        "time_per_layer_s": length / speed,
        "print_time_h": length / speed * layers / 3600.0,
        "min_parametric_speed": curve.min_speed(),
        "crossings": points,
    }


def _spline_problem(s, workspace, target_length, min_radius, coarse_crossings):
    if abs(s["length_m"] - target_length) > LENGTH_TOLERANCE_M:
        return "length %.4f m" % s["length_m"]
    if s["min_radius_m"] < min_radius:
        return "radius %.3f m" % s["min_radius_m"]
    if s["min_parametric_speed"] < LOADER_MIN_PARAMETRIC_SPEED:
        return "cusp"
    if s["border_distance_m"] < WORKSPACE_MARGIN_M:
        return "border %.3f m" % s["border_distance_m"]
    if s["self_intersections"] != coarse_crossings or s["self_intersections"] < 2:
        return "crossings %d" % s["self_intersections"]
    if s["min_crossing_angle_deg"] < MIN_CROSSING_ANGLE_DEG:
        return "crossing angle"
    if s["crossing_separation_m"] < MIN_CROSSING_SEPARATION_M:
        return "stacked crossings"
    return None


class Generator:
    """Draws candidates from one random stream (numpy PCG64 seeded by `seed`): the k-th
    accepted curve of a seed is the same whatever `count` is asked for."""

    def __init__(self, seed, workspace, length, min_radius, min_crossings=MIN_SELF_INTERSECTIONS,
                 samples=1024):
        self.rng = np.random.default_rng(seed)
        self.workspace = workspace
        self.length = float(length)
        self.min_radius = float(min_radius)
        self.min_crossings = int(min_crossings)
        self.t = np.linspace(0.0, 2.0 * math.pi, samples, endpoint=False)
        self.rejections = dict.fromkeys(REJECTIONS, 0)
        self.attempts = 0
        # Lengths at which some candidate tried so far would fit and turn wide enough.
        self.feasible_lo = math.inf
        self.feasible_hi = 0.0

    def _measure(self, base, detail, weights):
        """For each weight w: (length, smallest radius, extent x and y) of base + w detail.
        |p'|^2 and p' x p'' are quadratics in w: their coefficients are computed once."""
        (bx, by), (b1x, b1y), (b2x, b2y) = (base[k].T for k in range(3))
        (dx, dy), (d1x, d1y), (d2x, d2y) = (detail[k].T for k in range(3))
        w = np.asarray(weights, dtype=float)[:, None]
        speed2 = (b1x * b1x + b1y * b1y) + w * (2.0 * (b1x * d1x + b1y * d1y)) + \
            w * w * (d1x * d1x + d1y * d1y)
        cross = (b1x * b2y - b1y * b2x) + w * (b1x * d2y + d1x * b2y - b1y * d2x - d1y * b2x) + \
            w * w * (d1x * d2y - d1y * d2x)
        speed = np.sqrt(speed2)
        length = np.sum(speed, axis=1) * (2.0 * math.pi / len(self.t))
        curvature = np.max(np.abs(cross) / (speed2 * speed), axis=1)
        with np.errstate(divide="ignore"):
            radius = np.where(curvature > 0.0, 1.0 / curvature, np.inf)
        x = bx + w * dx
        y = by + w * dy
        extent = np.c_[np.ptp(x, axis=1), np.ptp(y, axis=1)]
        return length, radius, extent

    def _limits(self, length, radius, extent):
        """Longest target that fits the loader's box, shortest that turns wide enough (m)."""
        room = np.array([np.ptp(self.workspace.inner_x), np.ptp(self.workspace.inner_y)]) - 0.02
        fit = length * np.min(room[None, :] / np.maximum(extent, 1e-12), axis=1)
        turn = length * self.min_radius * 1.02 / radius
        return fit, turn

    def candidate(self):
        """One attempt: (family, parameters, points, crossings) or None (counted in
        `rejections`)."""
        self.attempts += 1
        family = FAMILIES[int(self.rng.choice(len(FAMILIES), p=FAMILY_WEIGHTS))]
        family, parameters, base_terms, detail_terms = _GENERATORS[family](self.rng)
        matrix = _rotation_stretch(self.rng)
        base = [Shape(base_terms, matrix).evaluate(self.t, k) for k in range(3)]
        detail = [Shape(detail_terms, matrix).evaluate(self.t, k) for k in range(3)]
        fit, turn = self._limits(*self._measure(base, detail, _WEIGHTS))
        possible = turn <= fit
        if np.any(possible):
            self.feasible_lo = min(self.feasible_lo, float(np.min(turn[possible])))
            self.feasible_hi = max(self.feasible_hi, float(np.max(fit[possible])))
        feasible = np.flatnonzero((turn <= self.length) & (self.length <= fit))
        if len(feasible) == 0:
            if np.any(self.length <= fit):
                self.rejections["turn tighter than the minimum radius"] += 1
            else:
                self.rejections["too large for the workspace"] += 1
            return None
        # A weight anywhere between the feasible grid values (the grid value if the jittered
        # one falls out of the feasible set).
        k = int(feasible[int(self.rng.integers(0, len(feasible)))])
        weight = _WEIGHTS[k] * (_WEIGHTS[1] / _WEIGHTS[0]) ** self.rng.uniform(-0.5, 0.5)
        length, radius, extent = self._measure(base, detail, [weight])
        f, r = self._limits(length, radius, extent)
        if not r[0] <= self.length <= f[0]:
            weight = _WEIGHTS[k]
            length, radius, extent = self._measure(base, detail, [weight])
        closed = base[0] + weight * detail[0]
        s = self.length / float(np.sum(np.linalg.norm(np.diff(np.vstack([closed, closed[:1]]),
                                                               axis=0), axis=1)))
        closed = s * closed
        _, crossing_xy, angles = trajectory.crossings(np.vstack([closed, closed[:1]]))
        if len(angles) < self.min_crossings:
            self.rejections["fewer crossings than required"] += 1
            return None
        if np.min(angles) < MIN_CROSSING_ANGLE_DEG + 2.0:
            self.rejections["grazing crossing"] += 1
            return None
        if closest_pair(crossing_xy) < MIN_CROSSING_SEPARATION_M + 0.01:
            self.rejections["stacked crossings"] += 1
            return None
        shape = Shape([(n, c) for n, c in base_terms] +
                      [(n, weight * c) for n, c in detail_terms], matrix)
        spacing = min(MAX_POINT_SPACING_M, 0.5 * s * float(radius[0]))
        count = max(MIN_POINTS, int(math.ceil(self.length / spacing)))
        points = _arc_resample(shape, s, count)
        points += self.workspace.centre - 0.5 * (points.min(axis=0) + points.max(axis=0))
        return family, "%s, weight %.3f" % (parameters, weight), points, len(angles)

    def fit_length(self, points):
        """The points scaled about their centre so that the spline through them (rounded as
        written) has the target length: the chord spline scales with its points."""
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        for _ in range(3):
            curve = trajectory.Curve(np.round(points, 4))
            points = centre + (points - centre) * (self.length / curve.length())
        points = np.round(points, 4)
        return points, trajectory.Curve(points)


def lengths_hint(generator):
    """'lengths from A to B m' at which some tried shape fits and turns wide enough, or ''."""
    if not generator.feasible_lo <= generator.feasible_hi:
        return ""
    lo, hi = generator.feasible_lo, generator.feasible_hi
    return ("; the shapes tried fit and turn wide enough (before the crossing checks) at lengths"
            " from %.1f to %.1f m" % (lo, hi))


def design(count, seed, workspace, length=28.0, speed=0.03, layers=146,
           min_radius=DEFAULT_MIN_RADIUS_M, progress=None):
    """`count` accepted designs, numbered from 1. DesignError when the request cannot be met
    (no candidate accepted in ATTEMPTS_BEFORE_FIRST tries, or too few over the budget)."""
    generator = Generator(seed, workspace, length, min_radius)
    designs = []
    budget = ATTEMPTS_BEFORE_FIRST + ATTEMPTS_PER_CURVE * count
    while len(designs) < count:
        if generator.attempts >= (budget if designs else ATTEMPTS_BEFORE_FIRST):
            reasons = ", ".join("%d %s" % (n, why) for why, n in generator.rejections.items() if n)
            raise DesignError(
                "--length %g: %s after %d candidates (%s) in the workspace x [%g, %g] y [%g, %g]"
                " m of %s with its %.2f m margin and a %.2f m minimum radius%s" % (
                    length, "no curve" if not designs else "only %d curves" % len(designs),
                    generator.attempts, reasons, workspace.x[0], workspace.x[1], workspace.y[0],
                    workspace.y[1], workspace.source, WORKSPACE_MARGIN_M, min_radius,
                    lengths_hint(generator)))
        found = generator.candidate()
        if found is None:
            continue
        family, parameters, points, coarse_crossings = found
        points, curve = generator.fit_length(points)
        scores = score(curve, workspace, speed, layers)
        if _spline_problem(scores, workspace, length, min_radius, coarse_crossings):
            generator.rejections["spline check failed"] += 1
            continue
        designs.append(Design(len(designs) + 1, family, parameters, points, curve, scores))
        if progress is not None:
            progress.update()
    return designs, generator
