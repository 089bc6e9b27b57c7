"""Simulation campaigns of cdpr_simulate: the campaign file, its grid of cases and the results
store (DIR/results.sqlite, DIR/results.csv).

A campaign file:

    campaign:
      name: "..."
      trajectories: [FILE_OR_DIR_OR_GLOB, ...]   # a directory: every trajectory_*.yaml in it
      seeds: [1, 2, 3]
      variants: [method, constant-radius, no-slack-regulation, no-tilt-correction, ideal-cables]
      layers: 1                 # per case (0: the trajectory file's)
      duration_s: 0             # 0: until the layers are printed
      light_barrier_rate: 0     # crossings per hour of machine time

Optional keys: min_self_intersections (cdpr_simulate's check, default 2), timeout_s (per case
attempt), simulate (the cdpr_simulate program); other keys are allowed and ignored. Relative
paths are relative to the campaign file. One case = one trajectory x one seed x one variant,
one `cdpr_simulate --json-summary` run."""
import csv
import glob
import hashlib
import json
import math
import os
import sqlite3
import time

import yaml

VARIANTS = ("method", "constant-radius", "no-slack-regulation", "no-tilt-correction",
            "ideal-cables")
REQUIRED_KEYS = ("name", "trajectories", "seeds", "variants", "layers", "duration_s",
                 "light_barrier_rate")
# The summary's numbers kept as columns (JSON path -> column).
SUMMARY_COLUMNS = (
    ("result", ("result",)), ("finished", ("finished",)),
    ("machine_time_s", ("machine_time_s",)), ("sim_wall_time_s", ("wall_time_s",)),
    ("layers_requested", ("layers_requested",)), ("layers_printed", ("layers_printed",)),
    ("tracking_mean_mm", ("tracking", "mean_mm")), ("tracking_std_mm", ("tracking", "std_mm")),
    ("tracking_max_mm", ("tracking", "max_mm")), ("speed_mean_cm_s", ("speed", "mean_cm_s")),
    ("speed_error_percent", ("speed", "error_percent")),
    ("b_estimate_mean_mm", ("b_estimate", "mean_mm")), ("b_estimate_max_mm", ("b_estimate", "max_mm")),
    ("fk_certified_fraction", ("fk", "certified_fraction")), ("fk_p999_us", ("fk", "p999_us")),
    ("fk_max_us", ("fk", "max_us")), ("light_barrier_crossings", ("light_barrier_crossings",)),
    ("refills", ("refills",)), ("rss_end_mb", ("rss_mb", "end")),
)
CASE_COLUMNS = ("case_id", "trajectory", "trajectory_name", "seed", "variant", "layers",
                "duration_s", "light_barrier_rate", "status", "reason", "attempts",
                "wall_time_s", "worker")
DERIVED_COLUMNS = ("stops_total", "structure_peak_error_max_mm", "structure_rms_max_mm",
                   "clearance_error_max_mm")
COLUMNS = CASE_COLUMNS + tuple(c for c, _ in SUMMARY_COLUMNS) + DERIVED_COLUMNS


class CampaignError(ValueError):
    """A bad campaign file: the message names the file, the key, the value and why."""


class _NoAliasLoader(yaml.SafeLoader):
    """YAML without anchors and aliases: a campaign needs none, and an alias bomb cannot hang."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.YAMLError("aliases are not allowed (line %d)" % (event.start_mark.line + 1))
        return super().compose_node(parent, index)


class Case:
    def __init__(self, trajectory, seed, variant, campaign):
        self.trajectory = trajectory
        self.seed = seed
        self.variant = variant
        self.layers = campaign.layers
        self.duration_s = campaign.duration_s
        self.light_barrier_rate = campaign.light_barrier_rate
        self.min_self_intersections = campaign.min_self_intersections
        key = json.dumps([trajectory, seed, variant, self.layers, self.duration_s,
                          self.light_barrier_rate, self.min_self_intersections])
        self.case_id = hashlib.sha1(key.encode()).hexdigest()[:16]

    def arguments(self, summary_path):
        """cdpr_simulate's arguments for this case."""
        args = ["--trajectory", self.trajectory, "--seed", str(self.seed),
                "--layers", str(self.layers), "--duration-s", repr(float(self.duration_s)),
                "--light-barrier-rate", repr(float(self.light_barrier_rate)),
                "--min-self-intersections", str(self.min_self_intersections),
                "--no-progress", "--json-summary", summary_path]
        if self.variant != "method":
            args.append("--" + self.variant)
        return args

    def label(self):
        return "%s seed %d %s" % (os.path.basename(self.trajectory), self.seed, self.variant)


class Campaign:
    def __init__(self, path, name, trajectories, seeds, variants, layers, duration_s,
                 light_barrier_rate, min_self_intersections, timeout_s, simulate):
        self.path = path
        self.name = name
        self.trajectories = trajectories
        self.seeds = seeds
        self.variants = variants
        self.layers = layers
        self.duration_s = duration_s
        self.light_barrier_rate = light_barrier_rate
        self.min_self_intersections = min_self_intersections
        self.timeout_s = timeout_s
        self.simulate = simulate
        self.cases = [Case(t, s, v, self) for t in trajectories for s in seeds for v in variants]

    def default_timeout_s_for(self, print_length_m, speed_m_s):
        """A case attempt's limit when the file sets none: cdpr_simulate runs the machine ~40x
        faster than real time; 4x that time, plus two minutes."""
        machine_s = self.duration_s if self.duration_s > 0 else print_length_m / speed_m_s + 600.0
        return 120.0 + machine_s / 10.0

    def default_timeout_s(self):
        return self.default_timeout_s_for(28.0 * max(1, self.layers), 0.03)


def _fail(path, key, value, why):
    raise CampaignError("%s: campaign.%s = %s: %s" % (path, key, _shown(value), why))


def _shown(value):
    text = json.dumps(value, default=str)
    return text if len(text) <= 80 else text[:77] + "..."


def _number(path, section, key, lo, hi, integer=False):
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            (integer and not isinstance(value, int)) or not math.isfinite(value) or \
            not lo <= value <= hi:
        _fail(path, key, value, "must be %s in [%g, %g]" % ("an integer" if integer else "a number",
                                                            lo, hi))
    return value


def _list(path, section, key):
    value = section[key]
    if not isinstance(value, list) or not value:
        _fail(path, key, value, "must be a non-empty list")
    return value


def _trajectories(path, section):
    base = os.path.dirname(os.path.abspath(path))
    files = []
    for entry in _list(path, section, "trajectories"):
        if not isinstance(entry, str) or not entry:
            _fail(path, "trajectories", entry, "each entry must be a file, a directory or a glob")
        pattern = os.path.join(base, os.path.expanduser(entry))
        if os.path.isdir(pattern):
            found = sorted(glob.glob(os.path.join(pattern, "trajectory_*.yaml")))
            why = "a directory without trajectory_*.yaml"
        elif glob.has_magic(pattern):
            found = sorted(p for p in glob.glob(pattern) if os.path.isfile(p))
            why = "matches no file"
        else:
            found = [pattern] if os.path.isfile(pattern) else []
            why = "no such file"
        if not found:
            _fail(path, "trajectories", entry, why)
        for f in found:
            f = os.path.realpath(f)
            if f not in files:
                files.append(f)
    return files


def load_campaign(path):
    """The campaign of a file (CampaignError naming the file, key, value and why)."""
    try:
        with open(path, "rb") as stream:
            raw = stream.read(1 << 20)
        document = yaml.load(raw.decode("utf-8"), Loader=_NoAliasLoader)
    except IsADirectoryError:
        raise CampaignError("%s: is a directory, not a campaign file" % path)
    except OSError as error:
        raise CampaignError("%s: cannot read: %s" % (path, error.strerror or error))
    except UnicodeDecodeError as error:
        raise CampaignError("%s: not UTF-8 text (byte %d)" % (path, error.start))
    except yaml.YAMLError as error:
        raise CampaignError("%s: not valid YAML: %s" % (path, " ".join(str(error).split())))
    if not isinstance(document, dict) or not isinstance(document.get("campaign"), dict):
        raise CampaignError("%s: no 'campaign:' section (a mapping)" % path)
    section = document["campaign"]
    for key in REQUIRED_KEYS:
        if key not in section:
            raise CampaignError("%s: campaign.%s is missing" % (path, key))
    name = section["name"]
    if not isinstance(name, str) or not name.strip():
        _fail(path, "name", name, "must be a non-empty text")
    seeds = _list(path, section, "seeds")
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= 4294967295:
            _fail(path, "seeds", s, "each seed must be an integer in [0, 4294967295]")
    variants = _list(path, section, "variants")
    for v in variants:
        if v not in VARIANTS:
            _fail(path, "variants", v, "each variant must be one of " + ", ".join(VARIANTS))
    for key, values in (("seeds", seeds), ("variants", variants)):
        if len(set(values)) != len(values):
            _fail(path, key, values, "lists an entry twice")
    layers = _number(path, section, "layers", 0, 100000, integer=True)
    duration_s = _number(path, section, "duration_s", 0, 1e8)
    rate = _number(path, section, "light_barrier_rate", 0, 3600)
    optional = dict(section)
    optional.setdefault("min_self_intersections", 2)
    optional.setdefault("timeout_s", None)
    optional.setdefault("simulate", None)
    crossings = _number(path, optional, "min_self_intersections", 0, 1000, integer=True)
    timeout_s = optional["timeout_s"]
    if timeout_s is not None:
        timeout_s = _number(path, optional, "timeout_s", 1, 1e7)
    simulate = optional["simulate"]
    if simulate is not None:
        if not isinstance(simulate, str) or not simulate:
            _fail(path, "simulate", simulate, "must be the path of cdpr_simulate")
        simulate = os.path.join(os.path.dirname(os.path.abspath(path)), os.path.expanduser(simulate))
    return Campaign(os.path.abspath(path), name.strip(), _trajectories(path, section), seeds,
                    variants, layers, duration_s, rate, crossings, timeout_s, simulate)


def _get(summary, keys):
    value = summary
    for k in keys:
        if not isinstance(value, dict) or k not in value:
            return None
        value = value[k]
    return value


def row_from_summary(summary):
    """The columns a case's summary gives (None where the summary has no value)."""
    row = {column: _get(summary, keys) for column, keys in SUMMARY_COLUMNS}
    if isinstance(row["finished"], bool):
        row["finished"] = int(row["finished"])
    stops = summary.get("stops") if isinstance(summary, dict) else None
    row["stops_total"] = sum(stops.values()) if isinstance(stops, dict) else None
    layers = summary.get("layers") if isinstance(summary, dict) else None
    for column, key in (("structure_peak_error_max_mm", "structure_peak_error_mm"),
                        ("structure_rms_max_mm", "structure_rms_mm"),
                        ("clearance_error_max_mm", "clearance_error_max_mm")):
        values = [abs(l[key]) for l in layers or [] if isinstance(l, dict) and
                  isinstance(l.get(key), (int, float))]
        row[column] = max(values) if values else None
    row["trajectory_name"] = _get(summary, ("trajectory", "name"))
    return row


class Store:
    """DIR/results.sqlite: one row per case (done or failed), one per attempt."""

    def __init__(self, directory):
        self.path = os.path.join(directory, "results.sqlite")
        self.db = sqlite3.connect(self.path, timeout=30.0)
        types = {"seed": "INTEGER", "layers": "INTEGER", "attempts": "INTEGER"}
        columns = ", ".join("%s %s" % (c, types.get(c, "")) for c in COLUMNS if c != "case_id")
        self.db.execute("CREATE TABLE IF NOT EXISTS cases (case_id TEXT PRIMARY KEY, %s, "
                        "summary_json TEXT, campaign TEXT, finished_at REAL)" % columns)
        self.db.execute("CREATE TABLE IF NOT EXISTS attempts (case_id TEXT, attempt INTEGER, "
                        "outcome TEXT, reason TEXT, worker TEXT, wall_time_s REAL, ended_at REAL)")
        self.db.commit()

    def done_ids(self):
        return {r[0] for r in self.db.execute("SELECT case_id FROM cases")}

    def add_attempt(self, case, attempt, outcome, reason, worker, wall_s):
        self.db.execute("INSERT INTO attempts VALUES (?, ?, ?, ?, ?, ?, ?)",
                        (case.case_id, attempt, outcome, reason, worker, wall_s, time.time()))
        self.db.commit()

    def add_case(self, campaign, case, status, reason, attempts, wall_s, worker, summary):
        row = row_from_summary(summary or {})
        row.update({"case_id": case.case_id, "trajectory": case.trajectory, "seed": case.seed,
                    "variant": case.variant, "layers": case.layers, "duration_s": case.duration_s,
                    "light_barrier_rate": case.light_barrier_rate, "status": status,
                    "reason": reason, "attempts": attempts, "wall_time_s": wall_s,
                    "worker": worker})
        names = list(COLUMNS) + ["summary_json", "campaign", "finished_at"]
        values = [row.get(c) for c in COLUMNS] + [
            json.dumps(summary) if summary is not None else None, campaign.name, time.time()]
        self.db.execute("INSERT OR REPLACE INTO cases (%s) VALUES (%s)" % (
            ", ".join(names), ", ".join("?" * len(names))), values)
        self.db.commit()

    def rows(self, campaign):
        """The campaign's cases in the campaign's order, as dicts (summary included)."""
        order = {c.case_id: i for i, c in enumerate(campaign.cases)}
        cursor = self.db.execute("SELECT %s, summary_json FROM cases" % ", ".join(COLUMNS))
        rows = []
        for values in cursor:
            row = dict(zip(COLUMNS + ("summary_json",), values))
            if row["case_id"] in order:
                row["summary"] = json.loads(row.pop("summary_json") or "null")
                rows.append(row)
        rows.sort(key=lambda r: order[r["case_id"]])
        return rows

    def attempts(self):
        return [dict(zip(("case_id", "attempt", "outcome", "reason", "worker", "wall_time_s"), r))
                for r in self.db.execute("SELECT case_id, attempt, outcome, reason, worker, "
                                         "wall_time_s FROM attempts ORDER BY rowid")]

    def close(self):
        self.db.close()


def write_csv(path, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow(["" if row.get(c) is None else row.get(c) for c in COLUMNS])
    os.replace(tmp, path)
