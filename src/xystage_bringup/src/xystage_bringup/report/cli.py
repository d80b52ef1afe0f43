"""Report on a recorded tracking run: per-goal metrics recomputed from the full-rate samples, the paper's
tables (Table VI, Fig. 27, Figs. 20-21, Fig. 23 / Table V) beside this stack's numbers, PATH goals (MTE / RMSTE
over the window) and RASTER goals (per-line errors over the central 80 % of each trace, the worst line), and PNG
plots.
Goals are assigned to the tables by their label (config/experiments.yaml); goals without one (older bags) by
their content, which the report notes.

  stage_report results/suite.bag --plots results/plots --summary results/summary.json --csv results/csv
--csv DIR writes one CSV per goal (index, t, reference, position, command, error per axis, SI units named in
the header; then one column per auxiliary input, "<name> [<unit>]", and the trigger bits; file names from the
goal's label) and DIR/summary.csv with the metrics of every goal.
Exit status 0; with --strict, 1 when the bag has sample gaps, a goal failed, or a recomputed metric
disagrees with the server's result."""
import argparse
import json
import os
import sys

from xystage_bringup import experiments
from xystage_bringup.bagfile import read_recording
from xystage_bringup.report.analysis import analyse
from xystage_bringup.report.summary import summary
from xystage_bringup.report.text import format_report


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("bag", help="rosbag with <ns>/samples and <ns>/trajectory/{goal,result}")
    parser.add_argument("--ns", default="xystage", help="stage namespace of the recorded topics")
    parser.add_argument("--plots", help="directory for the PNG plots (none when omitted)")
    parser.add_argument("--summary", help="write the numbers (SI) as JSON to this file")
    parser.add_argument("--csv", metavar="DIR", help="write one CSV of samples per goal and summary.csv of the "
                        "metrics per goal (SI units) into DIR")
    parser.add_argument("--text", help="also write the printed report to this file")
    parser.add_argument("--experiments", help="table of the experiments the goals' labels name (default: "
                        "$XYSTAGE_EXPERIMENTS or config/experiments.yaml of xystage_bringup)")
    parser.add_argument("--images", metavar="DIR", help="images of the RASTER and PATH goals (an auxiliary input binned "
                        "by measured position and by reference; 16-bit PNG and Gwyddion .gsf) into DIR")
    parser.add_argument("--image-input", help="the auxiliary input to image (default: the bag's first)")
    parser.add_argument("--image-pixels", type=int, nargs=2, metavar=("NX", "NY"),
                        help="pixels along x and y (default: the grid of the goal's own image when it asked for one; else RASTER "
                        "256 along the fast axis x the lines, PATH 256 256)")
    parser.add_argument("--specimen", action="append", metavar="YAML", help="the simulator's detector section "
                        "(config/simulator.yaml, then an aux_config such as config/detector_grating.yaml: later files "
                        "override): the images' pitch and registration are measured against it")
    parser.add_argument("--strict", action="store_true", help="exit 1 on gaps, failed goals or disagreements")
    args = parser.parse_args(argv[1:])
    if not os.path.exists(args.bag):
        print(f"stage_report: no such bag {args.bag}"
              + (" (still being recorded: .bag.active exists)" if os.path.exists(args.bag + ".active") else ""),
              file=sys.stderr)
        return 2
    try:
        recording = read_recording(args.bag, args.ns)
    except (ValueError, OSError) as error:
        print(f"stage_report: {error}", file=sys.stderr)
        return 2
    try:
        kinds = experiments.report_kinds(experiments.load_table(args.experiments))
    except (ValueError, OSError) as error:
        print(f"stage_report: {error}", file=sys.stderr)
        return 2
    analyses = analyse(recording, kinds)
    text = format_report(recording, analyses)
    print(text)
    if args.text:
        with open(args.text, "w") as f:
            f.write(text + "\n")
    if args.plots:
        from xystage_bringup.plots import write_plots   # matplotlib only when plotting
        for path in write_plots(analyses, args.plots):
            print(f"wrote {path}")
    if args.csv:
        from xystage_bringup.export import write_csv
        for path in write_csv(analyses, args.csv):
            print(f"wrote {path}")
    if args.images:
        from xystage_bringup.report.image_cli import report_images   # numpy imaging only when asked
        status = report_images(recording, analyses, args)
        if status:
            return status
    numbers = summary(recording, analyses)
    if args.summary:
        with open(args.summary, "w") as f:
            json.dump(numbers, f, indent=1)
    if args.strict:
        failures = []
        if numbers["gaps"] or numbers["duplicates"]:
            failures.append(f"{numbers['gaps']} sample gaps, {numbers['duplicates']} duplicate blocks")
        failures += [f"goal {n} ({g['label'] or g['description']}): {'; '.join(g['problems'])}"
                     for n, g in enumerate(numbers["goals"]) if g["problems"]]
        if not numbers["goals"]:
            failures.append("no goals recorded")
        if failures:
            print("stage_report --strict: " + "\n  ".join(["FAILED", *failures]), file=sys.stderr)
            return 1
    return 0

