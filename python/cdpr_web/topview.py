"""The top view's data: B's recent trail with its distance to the curve, and the structure's
height map (the highest point of the structure model in each floor cell), compact enough to
push to every page."""
import base64
import collections
import math

import numpy as np


class Trail:
    """B every `spacing_s` of machine time, the latest `keep` of them, numbered."""

    def __init__(self, spacing_s=0.5, keep=2000):
        self.spacing_s = spacing_s
        self.points = collections.deque(maxlen=keep)  # (seq, x, y, distance to the curve)
        self.seq = 0
        self.last_s = None

    def add(self, x, y, distance_m, machine_s):
        if not all(math.isfinite(v) for v in (x, y, distance_m)):
            return False
        if self.last_s is not None and machine_s - self.last_s < self.spacing_s and machine_s >= self.last_s:
            return False
        self.last_s = machine_s
        self.seq += 1
        self.points.append((self.seq, round(x, 4), round(y, 4), round(distance_m, 4)))
        return True

    def since(self, seq):
        """[[x, y, d], ...] of the points after number `seq`."""
        return [[x, y, d] for s, x, y, d in self.points if s > seq]


class HeightMap:
    """Highest structure point per cell of the floor rectangle ((x0, x1), (y0, y1)); points
    less than `min_height_m` above the floor (z = 0) are the floor itself, not structure."""

    def __init__(self, floor, cell_m=0.04, min_height_m=0.005):
        (self.x0, x1), (self.y0, y1) = floor
        self.cell_m = cell_m
        self.min_height_m = min_height_m
        self.nx = max(1, int(math.ceil((x1 - self.x0) / cell_m)))
        self.ny = max(1, int(math.ceil((y1 - self.y0) / cell_m)))
        self.z = np.full(self.nx * self.ny, np.nan)
        self.version = 0

    def add(self, points):
        """`points`: N x 3 (m), world frame. Points off the floor rectangle or not finite are left out."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        p = p[np.all(np.isfinite(p), axis=1) & (p[:, 2] >= self.min_height_m)]
        ix = np.floor((p[:, 0] - self.x0) / self.cell_m).astype(np.int64)
        iy = np.floor((p[:, 1] - self.y0) / self.cell_m).astype(np.int64)
        keep = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        if not np.any(keep):
            return False
        index = iy[keep] * self.nx + ix[keep]
        z = np.where(np.isnan(self.z), -np.inf, self.z)
        np.maximum.at(z, index, p[keep, 2])
        self.z = np.where(np.isinf(z), np.nan, z)
        self.version += 1
        return True

    def encoded(self):
        """{"nx", "ny", "x0", "y0", "cell", "z_lo", "z_hi", "data"}: data one byte a cell, row
        by row from y0, 0 for no point, 1..255 from z_lo to z_hi; base64."""
        filled = ~np.isnan(self.z)
        out = {"nx": self.nx, "ny": self.ny, "x0": self.x0, "y0": self.y0, "cell": self.cell_m,
               "version": self.version, "z_lo": 0.0, "z_hi": 0.0, "data": ""}
        if not np.any(filled):
            return out
        lo, hi = float(np.min(self.z[filled])), float(np.max(self.z[filled]))
        scale = 254.0 / (hi - lo) if hi > lo else 0.0
        codes = np.zeros(self.z.shape, dtype=np.uint8)
        codes[filled] = (1 + np.round((self.z[filled] - lo) * scale)).astype(np.uint8)
        out.update(z_lo=round(lo, 4), z_hi=round(hi, 4), data=base64.b64encode(codes.tobytes()).decode())
        return out


def cloud_points(data, point_step, offsets, count, big_endian=False):
    """N x 3 float array of a PointCloud2's x, y, z (FLOAT32 fields at `offsets`)."""
    dtype = np.dtype({"names": ["x", "y", "z"], "formats": [(">" if big_endian else "<") + "f4"] * 3,
                      "offsets": list(offsets), "itemsize": point_step})
    count = min(count, len(data) // point_step) if point_step > 0 else 0
    a = np.frombuffer(data, dtype=dtype, count=count)
    return np.stack([a["x"], a["y"], a["z"]], axis=1).astype(float)
