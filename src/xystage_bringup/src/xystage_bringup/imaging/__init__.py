"""Images from scans: detector samples binned onto a pixel grid by measured or reference position, figures of merit
against a known specimen, and files (16-bit PNG, Gwyddion simple field) that imaging users open directly.

ROS-free (numpy only): stage_report uses it on a bag's samples, the tests on synthetic scans."""
from .grid import PixelGrid
from .binning import ScanImage, bin_samples, scan_images
from .quality import grating_pitch, registration_shift, trace_retrace_shift
from .files import write_gsf, read_gsf, write_png16
from .specimen import Specimen

__all__ = ["PixelGrid", "ScanImage", "bin_samples", "scan_images", "grating_pitch", "registration_shift",
           "trace_retrace_shift", "write_gsf", "read_gsf", "write_png16", "Specimen"]
