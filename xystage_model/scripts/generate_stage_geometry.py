#!/usr/bin/python3
"""Writes config/stage_geometry.yaml: the reconstructed 15-body, four-limb stage of Lai, Gu & Zhu (2012).

The paper's Fig. 10 (dimensions) is not available; every dimension below is an assumption documented in
xystage_model/README.md. One limb is laid out in its own frame (x pointing outward from the end-effector
centre) and rotated to the four limb positions. Limbs 1 and 2 carry the PZT decoupler block; limbs 3
and 4 are the auxiliary limbs. Body numbering follows the paper: limb 1 = bodies 1-4, limb 2 = 5-8,
limb 3 = 9-11, limb 4 = 12-14, end-effector = 15.

Usage: generate_stage_geometry.py > config/stage_geometry.yaml
"""
import math

MM = 1e-3

# --- assumed layout, mm (see README "Reconstructed geometry") -------------------------------------
LEAF = 12.0             # leaf length l at the paper's design point (hinge roots are fixed, tips at root + l)
EE_HALF = 35.0          # end-effector: 70 x 70 mm square
EE_APERTURE = 36.0      # central 36 x 36 mm aperture
EE_SLOT_DEPTH = 13.0    # recess on each side where module B enters the end-effector
EE_SLOT_WIDTH = 16.0
B_ATTACH = EE_HALF - EE_SLOT_DEPTH  # x of module B's first-level leaf roots on the end-effector
B_HALF_GAP = 8.0        # module B leaves at y = +-8 mm (parallelogram)
B_STAGE_LEN = 19.0      # module B secondary stage (body 3) along the limb
B_STAGE_WIDTH = 19.0
MID_LEN = 10.0          # intermediate stage (body 2) along the limb
A_LINE = B_ATTACH + 2 * LEAF + B_STAGE_LEN + MID_LEN / 2  # x of module A's leaf line (centre of the intermediate stage)
MID_HALF_WIDTH = 18.0   # intermediate stage half width; module A inner leaves start at its ends
A_ARM = 10.0            # module A secondary stage (body 1): arm length along the leaf line
A_RAIL_WIDTH = 6.0      # its side rails and bridge (a U around the intermediate stage and decoupler)
A_BRIDGE_GAP = 24.0     # rails run from the arm to the bridge this far beyond the intermediate stage
A_BRIDGE_LEN = 6.0
PZT_HOLE = 10.0         # opening in the bridge for the PZT
DEC_BLOCK = (10.0, 12.0)  # decoupler block (body 4) size along / across the limb

LIMB_ANGLES = [180.0, 270.0, 0.0, 90.0]  # limb 1 at -X (pushes +X), limb 2 at -Y (pushes +Y), 3 at +X, 4 at +Y
ACTUATED = [True, True, False, False]


def rot(angle_deg, x, y):
    a = math.radians(angle_deg)
    return (x * math.cos(a) - y * math.sin(a), x * math.sin(a) + y * math.cos(a))


def rect(angle_deg, cx, cy, wx, wy):
    x, y = rot(angle_deg, cx, cy)
    quarter = int(round(angle_deg / 90.0)) % 2
    return [x, y, wy, wx] if quarter else [x, y, wx, wy]


def fmt(values, style="%.6g"):
    return "[" + ", ".join(style % (v if abs(v) > 1e-12 else 0.0) for v in values) + "]"


bodies = []   # (name, comment, boxes, holes)
hinges = []   # (name, from, to, root xy, angle deg)
inputs = []

for k, (phi, actuated) in enumerate(zip(LIMB_ANGLES, ACTUATED)):
    limb = "limb%d" % (k + 1)
    mid_x0 = A_LINE - MID_LEN / 2
    mid_x1 = A_LINE + MID_LEN / 2
    arm_y0 = MID_HALF_WIDTH + LEAF
    arm_y1 = arm_y0 + A_ARM
    ground_y = arm_y1 + LEAF
    bridge_x0 = mid_x1 + A_BRIDGE_GAP
    # body 1: module A secondary stage (U around the intermediate stage)
    a_boxes = []
    for s in (1, -1):
        a_boxes.append(rect(phi, A_LINE, s * (arm_y0 + arm_y1) / 2, MID_LEN, A_ARM))
        a_boxes.append(rect(phi, (mid_x1 + bridge_x0) / 2, s * (arm_y1 - A_RAIL_WIDTH / 2),
                            bridge_x0 - mid_x1, A_RAIL_WIDTH))
        a_boxes.append(rect(phi, bridge_x0 + A_BRIDGE_LEN / 2, s * (PZT_HOLE / 2 + arm_y1) / 2,
                            A_BRIDGE_LEN, arm_y1 - PZT_HOLE / 2))
    bodies.append((limb + "_module_a_stage", "module A secondary stage (U frame)", a_boxes, []))
    # body 2: intermediate stage
    bodies.append((limb + "_intermediate", "intermediate stage (module A motion stage)",
                   [rect(phi, A_LINE, 0.0, MID_LEN, 2 * MID_HALF_WIDTH)], []))
    # body 3: module B secondary stage
    b_x0 = B_ATTACH + LEAF
    bodies.append((limb + "_module_b_stage", "module B secondary stage",
                   [rect(phi, b_x0 + B_STAGE_LEN / 2, 0.0, B_STAGE_LEN, B_STAGE_WIDTH)], []))
    if actuated:
        dec_x0 = mid_x1 + LEAF
        bodies.append((limb + "_decoupler", "PZT decoupler block",
                       [rect(phi, dec_x0 + DEC_BLOCK[0] / 2, 0.0, DEC_BLOCK[0], DEC_BLOCK[1])], []))
    # module A: four collinear leaves on the line x = A_LINE (inner: intermediate -> U; outer: ground -> U)
    for s, tag in ((1, "pos"), (-1, "neg")):
        hinges.append((limb + "_a_inner_" + tag, limb + "_intermediate", limb + "_module_a_stage",
                       rot(phi, A_LINE, s * MID_HALF_WIDTH), phi + s * 90.0))
        hinges.append((limb + "_a_outer_" + tag, "ground", limb + "_module_a_stage",
                       rot(phi, A_LINE, s * ground_y), phi - s * 90.0))
    # module B: two levels of two parallel leaves along the limb (end-effector -> B stage -> intermediate)
    for s, tag in ((1, "pos"), (-1, "neg")):
        hinges.append((limb + "_b_outer_level_" + tag, "end_effector", limb + "_module_b_stage",
                       rot(phi, B_ATTACH, s * B_HALF_GAP), phi))
        hinges.append((limb + "_b_inner_level_" + tag, limb + "_module_b_stage", limb + "_intermediate",
                       rot(phi, b_x0 + B_STAGE_LEN, s * B_HALF_GAP), phi))
    if actuated:
        hinges.append((limb + "_decoupler_leaf", limb + "_intermediate", limb + "_decoupler",
                       rot(phi, mid_x1, 0.0), phi))
        inward = rot(phi, -1.0, 0.0)
        inputs.append((limb + "_intermediate", inward))

ee_holes = [[0.0, 0.0, EE_APERTURE, EE_APERTURE]]
for phi in LIMB_ANGLES:
    ee_holes.append(rect(phi, EE_HALF - EE_SLOT_DEPTH / 2, 0.0, EE_SLOT_DEPTH, EE_SLOT_WIDTH))
bodies.append(("end_effector", "end-effector (moving platform)", [[0.0, 0.0, 2 * EE_HALF, 2 * EE_HALF]], ee_holes))

print("# Reconstructed geometry of the 15-body, four-limb XY stage of Lai, Gu & Zhu (2012), Fig. 4.")
print("# GENERATED by xystage_model/scripts/generate_stage_geometry.py; edit that script, not this file.")
print("# Fig. 10 (dimensions) is not in the paper's text: every dimension is an assumption listed in")
print("# xystage_model/README.md. SI units (m, rad). Base frame: z up, origin at the end-effector centre.")
print("# bodies: planar rectangles [center_x, center_y, size_x, size_y] extruded over the plate thickness,")
print("#   which equals the hinge width b of the design; holes are cut out. Reference point = centre of mass.")
print("# hinges: leaf from 'from' (a body or ground; its root end) to 'to' (its tip at root + l along the")
print("#   leaf's x axis); angles = [theta_x, theta_y, theta_z] of Eq. (13); all leaves share (l, b, t).")
print("stage_geometry:")
print("  end_effector: end_effector")
print("  bodies:")
for name, comment, boxes, holes in bodies:
    print("    - name: %s  # %s" % (name, comment))
    print("      boxes: [%s]" % ", ".join(fmt([v * MM for v in b]) for b in boxes))
    if holes:
        print("      holes: [%s]" % ", ".join(fmt([v * MM for v in b]) for b in holes))
print("  hinges:")
for name, frm, to, root, angle in hinges:
    print("    - {name: %s, from: %s, to: %s, root: %s, angles: %s}" % (
        name, frm, to, fmt([root[0] * MM, root[1] * MM, 0.0]), fmt([0.0, 0.0, math.radians(angle % 360.0)], "%.17g")))
print("  inputs:  # PZT forces (Eq. 35 inputs F1 = x, F2 = y), at the intermediate stages (paper's bodies 2, 6)")
for body, direction in inputs:
    print("    - {body: %s, direction: %s}" % (body, fmt([direction[0], direction[1], 0.0])))
