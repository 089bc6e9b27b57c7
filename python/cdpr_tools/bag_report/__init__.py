"""The exhibition report from the printer's bags (tools/analyze_bags): the bags read as one
stream of messages in time order (bags.py), fed one message at a time into running
statistics, decimated series for the figures and a height grid (analysis.py, sensors.py);
then a Markdown and an HTML page with the same content (page.py, figures.py, render.py).

Each number names its source: ground truth (/sim/truth) when every readable bag has it,
otherwise the estimate (/cdpr/state, the controller's status, the slack detector)."""
from .report import DEFAULT_GEOMETRY, TOPICS, analyze
from .tracker import PathTracker
from .trajectory_source import DEFAULT_TRAJECTORY, ReportError, parameters_trajectory

__all__ = ["DEFAULT_GEOMETRY", "DEFAULT_TRAJECTORY", "PathTracker", "ReportError", "TOPICS",
           "analyze", "parameters_trajectory"]
