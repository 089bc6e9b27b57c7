"""The theodolite measurements (the input of tools/calibrate) and the template geometry,
validated: every error names the file, the key, the marker or wall, and why."""
import numpy as np

from .yaml_input import CalibrationError, _Node, _point, read_yaml

MIN_DEVICE_MARKER_SPREAD_M = 0.05
MIN_MARK_HEIGHT_SPAN_M = 0.5
WALLS = ("WEST", "EAST", "NORTH")


class Marker:
    def __init__(self, name, position, offset):
        self.name = name
        self.position = position  # theodolite frame, m
        self.offset = offset  # marker -> anchor, device frame, m


class Device:
    """The markers of one winch drum or one pulley frame."""

    def __init__(self, label, markers):
        self.label = label  # "cables.cable1.winch"
        self.markers = markers


class WallMark:
    def __init__(self, label, points):
        self.label = label  # "walls.WEST.W1"
        self.points = points  # k x 3, theodolite frame, m


class Measurements:
    def __init__(self, source, height, description, cables, walls):
        self.source = source
        self.theodolite_height = height
        self.description = description
        self.cables = cables  # [(name, winch Device, pulley Device)] in the template's order
        self.walls = walls  # {"WEST": [WallMark, ...], ...}


def parse_measurements(document, source, cable_names):
    """Validates the measurement document; `cable_names` are the template's cables in order."""
    root = _Node(source, "", document if document is not None else {})
    if not isinstance(document, dict):
        raise CalibrationError("%s: must be a mapping with theodolite, cables, walls" % source)
    root.mapping(None, allowed=("description", "theodolite", "cables", "walls"),
                 required=("theodolite", "cables", "walls"))
    description = document.get("description", "")
    if not isinstance(description, str):
        root.fail("description", "must be text", description)
    theodolite = root.mapping("theodolite", allowed=("height",), required=("height",))
    height = theodolite.number("height", 0.05, 10.0)

    cables_node = root.mapping("cables")
    for name in cables_node.value:
        if name not in cable_names:
            cables_node.fail(name, "unknown cable (the template has %s)" % ", ".join(cable_names))
    cables = []
    for name in cable_names:
        if name not in cables_node.value:
            cables_node.fail(name, "missing (every cable of the template needs its winch and pulley)")
        cable = cables_node.mapping(name, allowed=("winch", "pulley"), required=("winch", "pulley"))
        devices = []
        for kind in ("winch", "pulley"):
            devices.append(_parse_device(cable.mapping(kind), "A0" if kind == "winch" else "A"))
        cables.append((name, devices[0], devices[1]))

    walls_node = root.mapping("walls", allowed=WALLS, required=WALLS)
    walls = {}
    for wall in WALLS:
        node = walls_node.mapping(wall)
        if len(node.value) < 2:
            node.fail(None, "%d mark(s): a wall needs two vertical marks (a missing marker?)"
                      % len(node.value))
        marks = []
        for mark in node.value:
            points_value = node.value[mark]
            if not isinstance(points_value, list) or len(points_value) < 2:
                node.fail(mark, "must be a list of at least 2 points [x, y, z] (m) sighted on the"
                          " mark at different heights", points_value)
            mark_node = _Node(source, node.key(mark), points_value)
            points = np.array([_point(mark_node, k, p) for k, p in enumerate(points_value)])
            span = np.ptp(points[:, 2])
            if span < MIN_MARK_HEIGHT_SPAN_M:
                mark_node.fail(None, "its points span %.3f m in height, at least %.2f m needed to"
                               " check the vertical" % (span, MIN_MARK_HEIGHT_SPAN_M))
            marks.append(WallMark(node.key(mark), points))
        walls[wall] = marks
    return Measurements(source, height, description, cables, walls)


def _parse_device(node, anchor):
    markers = []
    for name in node.value:
        marker = node.mapping(name, allowed=("position", "offset"), required=("position", "offset"))
        markers.append(Marker(name, marker.point("position"), marker.point("offset")))
    if len(markers) < 2:
        node.fail(None, "%d marker(s): two are needed (a missing marker?)" % len(markers))
    q = np.array([-m.offset for m in markers])
    spread = max(np.linalg.norm(a[:2] - b[:2]) for a in q for b in q)
    if spread < MIN_DEVICE_MARKER_SPREAD_M:
        node.fail(None, "its markers are %.3f m apart horizontally in the device's frame (offsets"
                  " to %s): at least %.2f m needed to find its heading"
                  % (spread, anchor, MIN_DEVICE_MARKER_SPREAD_M))
    return Device(node.path, markers)


def read_template(path):
    document, text = read_yaml(path)
    root = _Node(path, "", document)
    if not isinstance(document, dict):
        raise CalibrationError("%s: not a geometry file (no mapping)" % path)
    root.mapping(None, required=("cables", "walls"))
    cables = document["cables"]
    if not isinstance(cables, list) or not cables:
        root.fail("cables", "must be a list of cables", cables)
    names = []
    for i, cable in enumerate(cables):
        if not isinstance(cable, dict) or not isinstance(cable.get("name"), str):
            root.fail("cables[%d]" % i, "needs a name")
        names.append(cable["name"])
    walls = root.mapping("walls", required=WALLS)
    distances = {}
    for wall in WALLS:
        node = walls.mapping(wall, required=("normal", "d"))
        normal = node.point("normal")
        norm = np.linalg.norm(normal)
        if not abs(norm - 1.0) < 0.01:
            node.fail("normal", "must be a unit vector", node.value["normal"])
        distances[wall] = -node.number("d") / norm
        if distances[wall] <= 0.0:
            node.fail("d", "the world origin must be inside the room (d < 0)", node.value["d"])
    return document, text, names, distances
