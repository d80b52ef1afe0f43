#!/usr/bin/python3
"""rostest: every service of the model node with the values that break things fails with a reason (or, for
values that are merely extreme, answers with finite numbers); the node keeps serving."""
import math
import sys
import unittest

import rospy
import rostest
from geometry_msgs.msg import Wrench
from xystage_msgs.msg import DesignParameters, Material
from xystage_msgs.srv import ComputeStatics, EvaluateDesign, GetCompliance, GetModes, OptimizeDesign

import stage_testing as st

NAN, INF = math.nan, math.inf
MODEL = st.NS + "/model/"


def design(l=12e-3, b=20e-3, t=0.8e-3):
    return DesignParameters(hinge_length=l, hinge_width=b, hinge_thickness=t)


def wrench(fx=1.0, fy=0.0):
    w = Wrench()
    w.force.x, w.force.y = fx, fy
    return w


class ModelInputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for name in ("get_compliance", "get_modes", "compute_statics", "evaluate_design", "optimize_design"):
            rospy.wait_for_service(MODEL + name, timeout=60.0)
        cls.compliance = rospy.ServiceProxy(MODEL + "get_compliance", GetCompliance)
        cls.modes = rospy.ServiceProxy(MODEL + "get_modes", GetModes)
        cls.statics = rospy.ServiceProxy(MODEL + "compute_statics", ComputeStatics)
        cls.evaluate = rospy.ServiceProxy(MODEL + "evaluate_design", EvaluateDesign)
        cls.optimize = rospy.ServiceProxy(MODEL + "optimize_design", OptimizeDesign)

    def refused(self, tally, label, response):
        tally.case(label, (not response.success) and len(response.message) > 5, f"-> {response.message!r}")

    def test_bad_requests_fail_with_a_reason_and_the_node_keeps_serving(self):
        tally = st.Tally("model inputs")
        # Must fail: invalid values
        for label, mass in (("payload NaN", NAN), ("payload -1 kg", -1.0), ("payload inf", INF)):
            self.refused(tally, f"get_modes {label}", self.modes(payload_mass=mass, count=6))
        self.refused(tally, "get_compliance unknown body", self.compliance(body="no_such_body"))
        self.refused(tally, "statics unknown body", self.statics(bodies=["no_such_body"], wrenches=[wrench()],
                                                                  query_bodies=[]))
        self.refused(tally, "statics bodies/wrenches length mismatch",
                     self.statics(bodies=["no_such_body", "x"], wrenches=[wrench()], query_bodies=[]))
        self.refused(tally, "statics unknown query body",
                     self.statics(bodies=[], wrenches=[], query_bodies=["no_such_body"]))
        for label, d in (("thickness NaN", design(t=NAN)), ("thickness negative", design(t=-0.8e-3)),
                         ("thickness zero", design(t=0.0)), ("length inf", design(l=INF)),
                         ("width negative", design(b=-20e-3)), ("length zero", design(l=0.0))):
            self.refused(tally, f"evaluate_design {label}", self.evaluate(design=d, material=Material()))
        # Absurd sizes (issue 11 item 9): refused naming the field, not "stiffness matrix is singular"
        for label, d, field in (("length 1e300 m", design(l=1e300), "design.hinge_length"),
                                ("thickness 1e-12 m", design(t=1e-12), "design.hinge_thickness")):
            response = self.evaluate(design=d, material=Material())
            tally.case(f"evaluate_design {label} names {field}",
                       (not response.success) and response.message.startswith(field), f"-> {response.message!r}")
        response = self.optimize(lower_bound=design(8e-3, 18e-3, 0.6e-3), upper_bound=design(20e-3, 25e-3, 1.5e-3),
                                 start_points=[design()] * 17, material=Material())
        tally.case("optimize 17 start points names start_points",
                   (not response.success) and response.message.startswith("start_points"), f"-> {response.message!r}")
        self.refused(tally, "evaluate_design negative Young's modulus",
                     self.evaluate(design=design(), material=Material(youngs_modulus=-7.17e10, poisson_ratio=0.33,
                                                                      density=2810.0, yield_strength=5.03e8)))
        self.refused(tally, "evaluate_design NaN density",
                     self.evaluate(design=design(), material=Material(youngs_modulus=7.17e10, poisson_ratio=0.33,
                                                                      density=NAN, yield_strength=5.03e8)))
        self.refused(tally, "evaluate_design Poisson ratio 0.6 (above 0.5)",
                     self.evaluate(design=design(), material=Material(youngs_modulus=7.17e10, poisson_ratio=0.6,
                                                                      density=2810.0, yield_strength=5.03e8)))
        self.refused(tally, "evaluate_design material half given (only E)",
                     self.evaluate(design=design(), material=Material(youngs_modulus=7.17e10)))
        self.refused(tally, "statics NaN force", self.statics(bodies=["end_effector"], wrenches=[wrench(NAN)],
                                                              query_bodies=[]))
        self.refused(tally, "statics inf force", self.statics(bodies=["end_effector"], wrenches=[wrench(0.0, INF)],
                                                              query_bodies=[]))
        self.refused(tally, "optimize NaN start point",
                     self.optimize(lower_bound=design(8e-3, 18e-3, 0.6e-3), upper_bound=design(20e-3, 25e-3, 1.5e-3),
                                   start_points=[design(NAN, 20e-3, 0.8e-3)], material=Material()))
        self.refused(tally, "optimize start point outside the bounds",
                     self.optimize(lower_bound=design(8e-3, 18e-3, 0.6e-3), upper_bound=design(20e-3, 25e-3, 1.5e-3),
                                   start_points=[design(50e-3, 20e-3, 0.8e-3)], material=Material()))
        self.refused(tally, "optimize lower > upper",
                     self.optimize(lower_bound=design(20e-3, 30e-3, 1.5e-3), upper_bound=design(10e-3, 10e-3, 0.5e-3),
                                   start_points=[], material=Material()))
        self.refused(tally, "optimize NaN bound",
                     self.optimize(lower_bound=design(NAN, 10e-3, 0.5e-3), upper_bound=design(20e-3, 30e-3, 1.5e-3),
                                   start_points=[], material=Material()))
        # Extreme but valid: must answer with finite numbers, or refuse with a reason; never crash
        for label, call in (
                ("get_modes 1000 kg payload", lambda: self.modes(payload_mass=1000.0, count=6)),
                ("get_modes count 100000", lambda: self.modes(payload_mass=0.0, count=100000)),
                ("evaluate_design huge (1 m) hinge", lambda: self.evaluate(design=design(1.0, 1.0, 0.5),
                                                                           material=Material())),
                ("statics with no load", lambda: self.statics(bodies=[], wrenches=[], query_bodies=[]))):
            response = call()
            numbers = [m.frequency for m in response.modes] if hasattr(response, "modes") else []
            numbers += list(getattr(response, "displacements", []))
            ok = (response.success and st.finite(numbers)) or (not response.success and len(response.message) > 5)
            tally.case(label, ok, f"-> success={response.success} {response.message!r}")
        # Then the node still answers a good request with the paper's design
        good = self.evaluate(design=design(), material=Material())
        tally.case("good evaluate_design after the bad ones", good.success, good.message)
        crashed = st.dead_nodes((st.NS + "/model",))
        tally.summary(len(crashed))
        self.assertEqual(crashed, [], "model node died")
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_model_inputs", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_model_inputs", ModelInputs, sys.argv)
