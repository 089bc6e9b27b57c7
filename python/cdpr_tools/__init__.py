"""Shared pieces of the cdpr_printer operator tools (tools/): ROS-free, numpy only."""
