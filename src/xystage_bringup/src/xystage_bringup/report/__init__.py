"""Segment a recorded run per trajectory goal, recompute its metrics from the samples, and print the paper-style
tables (Table VI, Fig. 27, Figs. 20-21, Fig. 23 / Table V) beside the paper's numbers, the PATH and RASTER goals
and the learned goals. One module per experiment family; the CSV export is in export.py, the figures in plots.py."""
from xystage_bringup.report.analysis import analyse, analyse_goal  # noqa: F401
from xystage_bringup.report.circles import circle_frequency, circle_speed  # noqa: F401
from xystage_bringup.report.goals import GoalAnalysis, classify, describe  # noqa: F401
from xystage_bringup.report.learning import controller_of, learned, pass_errors  # noqa: F401
from xystage_bringup.report.rasters import worst_line  # noqa: F401
from xystage_bringup.report.repeatability import repeatability_of  # noqa: F401
from xystage_bringup.report.sines import sine_rows  # noqa: F401
from xystage_bringup.report.steps import staircase_resolved  # noqa: F401
from xystage_bringup.report.summary import summary  # noqa: F401
from xystage_bringup.report.text import format_report  # noqa: F401
