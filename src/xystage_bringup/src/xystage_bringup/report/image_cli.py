"""stage_report --images: the images of a bag's RASTER and PATH goals, their files and their figures."""
import sys

import yaml

from xystage_bringup.imaging import Specimen
from xystage_bringup.report.images import goal_images, images_section, write_goal_images


def _merge(into: dict, update: dict) -> dict:
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = value
    return into


def load_specimen(paths) -> Specimen:
    """The detector section of simulator.yaml (top-level `detector`) or of an aux_config (`simulator/detector`),
    later files overriding earlier ones key by key."""
    detector = {}
    for path in paths:
        with open(path) as f:
            tree = yaml.safe_load(f) or {}
        section = tree.get("detector") or (tree.get("simulator") or {}).get("detector")
        if section is None:
            raise ValueError(f"{path}: no detector section (detector: or simulator: detector:)")
        _merge(detector, section)
    return Specimen.from_detector(detector)


def report_images(recording, analyses, args) -> int:
    names = recording.samples.aux_names
    if not names:
        print("stage_report: --images: the bag's samples carry no auxiliary input (driver ~aux_inputs)", file=sys.stderr)
        return 2
    name = args.image_input or names[0]
    if name not in names:
        print(f"stage_report: --image-input {name!r}: the bag's inputs are {names}", file=sys.stderr)
        return 2
    unit = recording.samples.aux_units[names.index(name)] or "V"
    try:
        specimen = load_specimen(args.specimen) if args.specimen else None
        made = [g for g in (goal_images(n, a, name, args.image_pixels, specimen) for n, a in enumerate(analyses)) if g]
    except (ValueError, OSError, yaml.YAMLError) as error:
        print(f"stage_report: --images: {error}", file=sys.stderr)
        return 2
    if not made:
        print("stage_report: --images: no RASTER or PATH goal with a result in the bag", file=sys.stderr)
        return 2
    print("\n".join(images_section(made, name, unit)))
    for images in made:
        for path in write_goal_images(images, args.images, unit):
            print(f"wrote {path}")
    return 0
