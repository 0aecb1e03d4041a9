"""File formats: trajectory/experiment CSV (SPEC.md 11) and JSON result files."""

from .csv import COLUMNS, GROUPS, check_time, group, pick_group, read_csv, write_csv
from .outputs import OutputFolder, staged
from .results import discard, read_json, write_json

__all__ = ["COLUMNS", "GROUPS", "check_time", "group", "pick_group", "read_csv", "write_csv",
           "discard", "read_json", "write_json", "OutputFolder", "staged"]
