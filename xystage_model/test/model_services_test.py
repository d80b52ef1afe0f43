#!/usr/bin/python3
"""rostest client for /xystage/model: every service with good and bad requests, checked against the paper.

Tolerances are the issue's (see xystage_model/README.md); the model node keeps serving after bad requests.
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Wrench
from xystage_msgs.msg import DesignParameters, Material
from xystage_msgs.srv import ComputeStatics, EvaluateDesign, GetCompliance, GetModes, OptimizeDesign

NS = "/xystage/model/"
SERVICE_TIMEOUT = 30.0  # s, the node builds its model at start-up
MAX_START_POINTS = 16  # xystage_model::kMaxStartPoints
MAX_LATENCY_DURING_OPTIMIZE = 2.0  # s of wall time for get_modes while optimize_design runs (issue 11 item 9)


def proxy(name, srv_type):
    try:
        rospy.wait_for_service(NS + name, timeout=SERVICE_TIMEOUT)
    except rospy.ROSException:
        raise AssertionError("service %s%s did not appear within %.0f s (did model_node start?)"
                             % (NS, name, SERVICE_TIMEOUT))
    return rospy.ServiceProxy(NS + name, srv_type)


def design(l, b, t):
    return DesignParameters(hinge_length=l, hinge_width=b, hinge_thickness=t)


class ModelServices(unittest.TestCase):
    def assertRelative(self, value, reference, tolerance, what):
        self.assertLess(abs(value / reference - 1.0), tolerance,
                        "%s: %.6g vs paper %.6g (tolerance %.0f %%)" % (what, value, reference, 100 * tolerance))

    def test_complianceOfTheEndEffectorMatchesTableIIAndEquation35(self):
        res = proxy("get_compliance", GetCompliance)(body="")
        self.assertTrue(res.success, res.message)
        self.assertRelative(res.output_stiffness[0], 1.626e6, 0.03, "k_x")
        self.assertRelative(res.output_stiffness[7], 1.626e6, 0.03, "k_y")
        self.assertRelative(res.output_stiffness[35], 8.62e3, 0.10, "k_theta_z")
        self.assertRelative(res.input_output_compliance[0], 6.06e-7, 0.03, "u_x/F_x")
        self.assertLess(abs(res.input_output_compliance[1]), 1e-13 * res.input_output_compliance[0])
        self.assertLess(abs(res.theta_z_per_equal_force), 1e-18)
        # the compliance is the stiffness's inverse: K C = I on the x row
        row = sum(res.output_stiffness[k] * res.output_compliance[6 * k] for k in range(6))
        self.assertAlmostEqual(row, 1.0, places=6)

    def test_complianceOfAnUnknownBodyIsRefused(self):
        res = proxy("get_compliance", GetCompliance)(body="no_such_body")
        self.assertFalse(res.success)
        self.assertIn("no_such_body", res.message)

    def test_modesUnloadedAndWithPayload(self):
        get_modes = proxy("get_modes", GetModes)
        res = get_modes(payload_mass=0.0, count=0)
        self.assertTrue(res.success, res.message)
        self.assertEqual(len(res.modes), 6)
        motions = [m.dominant_motion for m in res.modes]
        self.assertEqual(sorted(motions[:2]), ["x", "y"])
        self.assertEqual(motions[2:4], ["theta_z", "z"])
        self.assertRelative(res.modes[0].frequency, 417.0, 0.15, "unloaded f_x")
        loaded = get_modes(payload_mass=2.0, count=1)
        self.assertTrue(loaded.success, loaded.message)
        self.assertEqual(len(loaded.modes), 1)
        self.assertRelative(loaded.modes[0].frequency, 136.0, 0.06, "f @ 2 kg")
        loaded = get_modes(payload_mass=5.0, count=1)
        self.assertRelative(loaded.modes[0].frequency, 89.0, 0.04, "f @ 5 kg")

    def test_modesRejectANegativeOrNanPayload(self):
        get_modes = proxy("get_modes", GetModes)
        for bad in (-1.0, float("nan"), float("inf")):
            res = get_modes(payload_mass=bad, count=0)
            self.assertFalse(res.success, "payload %r accepted" % bad)
            self.assertIn("payload_mass", res.message)

    def test_staticsOfAPztForceAndBadRequests(self):
        statics = proxy("compute_statics", ComputeStatics)
        w = Wrench()
        w.force.x = 10.0
        res = statics(bodies=["limb1_intermediate"], wrenches=[w], query_bodies=[])
        self.assertTrue(res.success, res.message)
        self.assertEqual(len(res.displacements), 6)
        self.assertRelative(res.displacements[0], 10.0 * 6.06e-7, 0.03, "u_x for 10 N")
        self.assertLess(abs(res.displacements[1]), 1e-15)
        res = statics(bodies=["limb1_intermediate", "end_effector"], wrenches=[w, w],
                      query_bodies=["end_effector", "limb1_intermediate"])
        self.assertTrue(res.success, res.message)
        self.assertEqual(len(res.displacements), 12)
        self.assertFalse(statics(bodies=["nowhere"], wrenches=[w], query_bodies=[]).success)
        self.assertFalse(statics(bodies=["end_effector"], wrenches=[], query_bodies=[]).success)
        self.assertFalse(statics(bodies=[], wrenches=[], query_bodies=["nowhere"]).success)
        nan = Wrench()
        nan.force.z = float("nan")
        res = statics(bodies=["end_effector"], wrenches=[nan], query_bodies=[])
        self.assertFalse(res.success)
        self.assertIn("non-finite", res.message)

    def test_evaluateThePapersDesignAndBadDesigns(self):
        evaluate = proxy("evaluate_design", EvaluateDesign)
        res = evaluate(design=design(0.012, 0.020, 0.0008), material=Material())
        self.assertTrue(res.success, res.message)
        ev = res.evaluation
        self.assertTrue(ev.feasible, [(c.name, c.value, c.limit) for c in ev.constraints if not c.satisfied])
        self.assertRelative(ev.workspace, 41e-6, 0.03, "workspace")
        self.assertRelative(ev.max_driving_force, 70.0, 0.10, "max driving force")
        self.assertGreaterEqual(ev.rotational_frequency / ev.translational_frequency, 2.0)
        names = [c.name for c in ev.constraints]
        for required in ("max_stress", "workspace", "max_driving_force", "frequency_ratio", "l_over_t"):
            self.assertIn(required, names)
        # a different material changes the answer: steel is stiffer and heavier
        steel = evaluate(design=design(0.012, 0.020, 0.0008),
                         material=Material(youngs_modulus=2.0e11, poisson_ratio=0.3, density=7850.0,
                                           yield_strength=3.5e8))
        self.assertTrue(steel.success, steel.message)
        self.assertGreater(steel.evaluation.output_stiffness[0], 2.5 * ev.output_stiffness[0])
        for bad in (design(0.012, 0.020, -0.0008), design(0.0, 0.020, 0.0008), design(float("nan"), 0.02, 0.0008)):
            res = evaluate(design=bad, material=Material())
            self.assertFalse(res.success)
            self.assertIn("design", res.message)
        res = evaluate(design=design(0.012, 0.020, 0.0008),
                       material=Material(youngs_modulus=7e10, poisson_ratio=0.7, density=2800.0, yield_strength=5e8))
        self.assertFalse(res.success)
        self.assertIn("poisson_ratio", res.message)

    def test_optimiseFromTheConfiguredStartsAndRejectBadBounds(self):
        optimize = proxy("optimize_design", OptimizeDesign)
        res = optimize(lower_bound=DesignParameters(), upper_bound=DesignParameters(), start_points=[],
                       material=Material())
        self.assertTrue(res.success, res.message)
        self.assertTrue(res.converged)
        self.assertTrue(res.evaluation.feasible)
        self.assertIn("l_over_t", res.active_constraints)
        self.assertAlmostEqual(res.optimum.hinge_length / res.optimum.hinge_thickness, 15.0, delta=0.05)
        self.assertEqual(res.algorithm, "LD_SLSQP")
        self.assertGreater(res.evaluations, 10)
        paper = proxy("evaluate_design", EvaluateDesign)(design=design(0.012, 0.020, 0.0008), material=Material())
        self.assertGreaterEqual(res.evaluation.translational_frequency,
                                paper.evaluation.translational_frequency * (1 - 1e-4))
        bad = optimize(lower_bound=design(0.02, 0.018, 0.0006), upper_bound=design(0.01, 0.025, 0.0015),
                       start_points=[design(0.012, 0.020, 0.0008)], material=Material())
        self.assertFalse(bad.success)
        outside = optimize(lower_bound=DesignParameters(), upper_bound=DesignParameters(),
                           start_points=[design(0.05, 0.020, 0.0008)], material=Material())
        self.assertFalse(outside.success)
        self.assertIn("outside", outside.message)

    def test_getModesAnswersWhileAnOptimisationRuns(self):
        optimize = proxy("optimize_design", OptimizeDesign)
        get_modes = proxy("get_modes", GetModes)
        # 16 distinct starts inside the configured bounds (~0.5-1 s each): the optimisation runs for seconds
        starts = [design(0.009 + 0.0007 * i, 0.019 + 0.0003 * i, 0.0006 + 0.00002 * i)
                  for i in range(MAX_START_POINTS)]
        answer = {}

        def run():
            answer["res"] = optimize(lower_bound=DesignParameters(), upper_bound=DesignParameters(),
                                     start_points=starts, material=Material())
            answer["done"] = time.monotonic()

        worker = threading.Thread(target=run)
        began = time.monotonic()
        worker.start()
        time.sleep(0.5)  # the optimisation is under way (it takes ~2-3 s here)
        latencies = []
        for _ in range(3):
            t0 = time.monotonic()
            res = get_modes(payload_mass=0.0, count=1)
            latencies.append(time.monotonic() - t0)
            self.assertTrue(res.success, res.message)
            self.assertEqual(len(res.modes), 1)
        answered = time.monotonic()
        worker.join(timeout=90.0)
        self.assertIn("res", answer, "optimize_design did not answer within 90 s")
        print("get_modes during optimize_design: latencies %s s; optimisation took %.2f s"
              % (", ".join("%.3f" % x for x in latencies), answer["done"] - began))
        # A single-threaded node would answer get_modes only after the optimisation: it must come before
        self.assertGreater(answer["done"], answered, "get_modes answered only after optimize_design finished")
        self.assertLess(max(latencies), MAX_LATENCY_DURING_OPTIMIZE)
        self.assertTrue(answer["res"].success, answer["res"].message)
        self.assertIn("%d start points" % MAX_START_POINTS, answer["res"].message)

    def test_tooManyStartPointsAndAbsurdSizesAreRefusedNamingTheField(self):
        optimize = proxy("optimize_design", OptimizeDesign)
        res = optimize(lower_bound=DesignParameters(), upper_bound=DesignParameters(),
                       start_points=[design(0.012, 0.020, 0.0008)] * (MAX_START_POINTS + 1), material=Material())
        self.assertFalse(res.success)
        self.assertEqual(res.message, "start_points: 17 given, at most 16")
        evaluate = proxy("evaluate_design", EvaluateDesign)
        res = evaluate(design=design(1e300, 0.020, 0.0008), material=Material())
        self.assertFalse(res.success)
        self.assertEqual(res.message, "design.hinge_length: 1e+300 m is outside 1e-05 .. 1 m")
        res = evaluate(design=design(0.012, 0.020, 1e-12), material=Material())
        self.assertFalse(res.success)
        self.assertEqual(res.message, "design.hinge_thickness: 1e-12 m is outside 1e-05 .. 1 m")
        res = optimize(lower_bound=DesignParameters(), upper_bound=DesignParameters(),
                       start_points=[design(0.012, 0.020, 0.0008), design(0.012, 1e-12, 0.0008)], material=Material())
        self.assertFalse(res.success)
        self.assertIn("start_points[1].hinge_width: 1e-12 m", res.message)

    def test_nodeStillServesAfterBadRequests(self):
        proxy("get_modes", GetModes)(payload_mass=float("nan"), count=0)
        res = proxy("get_compliance", GetCompliance)(body="")
        self.assertTrue(res.success)


if __name__ == "__main__":
    rospy.init_node("model_services_test", anonymous=True)
    rostest.rosrun("xystage_model", "model_services", ModelServices, sys.argv)
