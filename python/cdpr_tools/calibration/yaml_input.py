"""Strict reading of the calibration's YAML files: duplicate keys refused, YAML 1.2 numbers,
UTF-8 only; a mapping node that names its key path in every error (file, key, value, why)."""
import math
import re

import numpy as np
import yaml

from cdpr_tools.text_input import TextInputError, read_utf8, yaml_problem


class CalibrationError(ValueError):
    """One line naming the input (file, key, marker or wall) and why."""


class _StrictLoader(yaml.SafeLoader):
    pass


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise CalibrationError("line %d: duplicate key %r" % (key_node.start_mark.line + 1, key))
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
# YAML 1.2 numbers such as 1e-3 (PyYAML's YAML 1.1 reads them as text; yaml-cpp, the core's
# reader, as numbers).
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


# A measured point farther than this from the theodolite is a typing error, not a room.
MAX_COORDINATE_M = 1000.0
# Longest value quoted in an error: the line stays readable whatever the file holds.
MAX_SHOWN_CHARS = 120


def read_yaml(path):
    """(document, text) of a UTF-8 YAML file; CalibrationError naming the file and why."""
    try:
        text = read_utf8(path)
    except TextInputError as error:
        raise CalibrationError(str(error))
    try:
        return yaml.load(text, Loader=_StrictLoader), text
    except CalibrationError as error:
        raise CalibrationError("%s: %s" % (path, error))
    except yaml.YAMLError as error:
        raise CalibrationError("%s:%s (not YAML)" % (path, yaml_problem(error)))


def finite(value):
    """The float of a YAML number, None when it has none (inf, nan, an integer beyond a double)."""
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def excerpt(value):
    """A value as YAML for an error message, cut to MAX_SHOWN_CHARS."""
    text = _shown(value)
    if len(text) > MAX_SHOWN_CHARS:
        text = "%s... (%d characters)" % (text[:MAX_SHOWN_CHARS], len(text))
    return text


class _Node:
    """A mapping of the input with its key path, for errors that name file, key and value."""

    def __init__(self, source, path, value):
        self.source = source
        self.path = path
        self.value = value

    def fail(self, key, why, value=None):
        where = self.key(key)
        shown = "" if value is None else " = %s" % excerpt(value)
        raise CalibrationError("%s: %s%s: %s" % (self.source, where, shown, why))

    def key(self, key):
        if key is None:
            return self.path or "(top level)"
        if isinstance(key, int):
            return "%s[%d]" % (self.path, key)
        return "%s.%s" % (self.path, key) if self.path else str(key)

    def mapping(self, key=None, allowed=None, required=()):
        """This node (key None) or its child `key`, checked to be a mapping with only the
        `allowed` keys and every `required` one."""
        if key is None:
            node = self
        else:
            if key not in self.value:
                self.fail(key, "missing")
            node = _Node(self.source, self.key(key), self.value[key])
        if not isinstance(node.value, dict):
            raise CalibrationError("%s: %s = %s: must be a mapping" % (
                self.source, node.key(None), excerpt(node.value)))
        for k in node.value:
            if not isinstance(k, str):
                node.fail(k, "keys must be names")
            if allowed is not None and k not in allowed:
                node.fail(k, "unknown key (allowed: %s)" % ", ".join(allowed))
        for k in required:
            if k not in node.value:
                node.fail(k, "missing")
        return node

    def child(self, key):
        return _Node(self.source, self.key(key), self.value[key])

    def number(self, key, low=-math.inf, high=math.inf):
        value = self.value.get(key)
        if key not in self.value:
            self.fail(key, "missing")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, "not a number (%s)" % type(value).__name__, value)
        number = finite(value)
        if number is None:
            self.fail(key, "not a finite number", value)
        if not low <= number <= high:
            self.fail(key, "outside [%g, %g]" % (low, high), value)
        return number

    def point(self, key):
        value = self.value.get(key) if isinstance(self.value, dict) else self.value[key]
        if isinstance(self.value, dict) and key not in self.value:
            self.fail(key, "missing")
        return _point(self, key, value)


def _point(node, key, value):
    if not isinstance(value, list) or len(value) != 3:
        node.fail(key, "must be [x, y, z] in m", value)
    for c in value:
        if isinstance(c, bool) or not isinstance(c, (int, float)):
            node.fail(key, "not a number: %s (a quoted number?)" % excerpt(c), value)
        if finite(c) is None:
            node.fail(key, "not a finite number: %s" % excerpt(c), value)
        if abs(float(c)) > MAX_COORDINATE_M:
            node.fail(key, "%s is beyond %g m" % (excerpt(c), MAX_COORDINATE_M), value)
    return np.array([float(c) for c in value])


def _shown(value):
    return yaml.safe_dump(value, default_flow_style=True, width=1000).strip().replace("\n...", "")
