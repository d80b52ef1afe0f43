"""Plain-text helpers of the report: numbers in nm / um (human-facing), aligned columns, and the rule for when a
recomputed metric agrees with the server's."""
import math
from typing import List

# A recomputed metric differing from the server's by more than this (relative, and 0.5 nm absolute) is flagged.
AGREEMENT_RELATIVE = 0.02
AGREEMENT_ABSOLUTE = 0.5e-9


def agrees(ours: float, theirs: float) -> bool:
    return abs(ours - theirs) <= max(AGREEMENT_ABSOLUTE, AGREEMENT_RELATIVE * abs(theirs))


def _nm(value: float, digits: int = 1) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value*1e9:.{digits}f}"


def _um(value: float, digits: int = 4) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value*1e6:.{digits}f}"


def _is_number(cell) -> bool:
    try:
        float(str(cell).replace("+-", "").replace("%", ""))
        return True
    except ValueError:
        return str(cell) == "-"


def _table(header: List[str], rows: List[List[str]]) -> str:
    columns = list(zip(header, *rows))
    widths = [max(len(str(cell)) for cell in column) for column in columns]
    numeric = [all(_is_number(cell) for cell in column[1:]) for column in columns]
    line = lambda cells: "  ".join(str(c).rjust(w) if right else str(c).ljust(w)
                                   for c, w, right in zip(cells, widths, numeric)).rstrip()
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])

