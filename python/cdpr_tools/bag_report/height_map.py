"""The structure's height map: cells of HEIGHT_CELL_M, each the median height of a cloud's
points in it, the highest over the layers."""
import math

import numpy as np

HEIGHT_CELL_M = 0.02


def cloud_xyz(msg):
    """x, y, z of a PointCloud2 (float32 fields) as an N x 3 array; None without them."""
    fields = {f.name: f for f in msg.fields}
    if not all(k in fields and fields[k].datatype == 7 for k in "xyz"):
        return None
    n = msg.width * msg.height
    if n == 0:
        return np.zeros((0, 3))
    dtype = np.dtype({"names": ["x", "y", "z"], "formats": ["<f4" if not msg.is_bigendian else ">f4"] * 3,
                      "offsets": [fields[k].offset for k in "xyz"], "itemsize": msg.point_step})
    points = np.frombuffer(bytes(msg.data[:n * msg.point_step]), dtype=dtype, count=n)
    xyz = np.c_[points["x"], points["y"], points["z"]].astype(float)
    return xyz[np.all(np.isfinite(xyz), axis=1)]




def grid_max(cells, xyz):
    """Each cell's median z in this cloud (the surface without the noise's upper tail); a cell
    keeps the highest of its values over the clouds (the layers)."""
    ij = np.floor(xyz[:, :2] / HEIGHT_CELL_M).astype(np.int64)
    order = np.lexsort((xyz[:, 2], ij[:, 1], ij[:, 0]))
    ij, z = ij[order], xyz[order, 2]
    first = np.ones(len(z), dtype=bool)
    first[1:] = np.any(ij[1:] != ij[:-1], axis=1)
    starts = np.flatnonzero(first)
    counts = np.diff(np.r_[starts, len(z)])
    middle = starts + (counts - 1) // 2
    medians = 0.5 * (z[middle] + z[starts + counts // 2])
    for (i, j), value in zip(ij[starts].tolist(), medians.tolist()):
        if value > cells.get((i, j), -math.inf):
            cells[(i, j)] = value



def highest_cell(cells):
    """(z, x, y) of the highest cell (its centre), None without one."""
    if not cells:
        return None
    (i, j), z = max(cells.items(), key=lambda kv: kv[1])
    return (z, (i + 0.5) * HEIGHT_CELL_M, (j + 0.5) * HEIGHT_CELL_M)
