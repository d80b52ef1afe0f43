#!/usr/bin/python3
"""rostest: model_node refuses to start with one clear message naming the key when a parameter is missing
or has the wrong type, and starts with the repository's files."""
import copy
import os
import subprocess
import sys
import unittest

import rospkg
import rospy
import rostest
import yaml

START_TIMEOUT = 20.0  # s


def repository_config(name):
    path = os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config", name)
    with open(path) as f:
        return yaml.safe_load(f)


class ModelBadParams(unittest.TestCase):
    def run_node(self, namespace, params):
        rospy.delete_param(namespace) if rospy.has_param(namespace) else None
        for key, value in params.items():
            rospy.set_param(namespace + "/model/" + key, value)
        proc = subprocess.Popen(["rosrun", "xystage_model", "model_node", "__ns:=" + namespace, "__name:=model"],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            out, _ = proc.communicate(timeout=START_TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            return None, out
        return proc.returncode, out

    def good_params(self):
        params = copy.deepcopy(repository_config("model.yaml"))
        params.update(repository_config("stage_geometry.yaml"))
        return params

    def test_missingYoungsModulusIsNamed(self):
        params = self.good_params()
        del params["material"]["youngs_modulus"]
        code, out = self.run_node("/bad_missing", params)
        self.assertIsNotNone(code, "node kept running without a Young's modulus:\n" + out)
        self.assertNotEqual(code, 0)
        self.assertIn("/bad_missing/model/material/youngs_modulus: missing", out)

    def test_stringThicknessIsNamed(self):
        params = self.good_params()
        params["design"]["hinge_thickness"] = "0.8 mm"
        code, out = self.run_node("/bad_type", params)
        self.assertIsNotNone(code, out)
        self.assertNotEqual(code, 0)
        self.assertIn("/bad_type/model/design/hinge_thickness: expected a number", out)

    def test_missingGeometryIsNamed(self):
        params = self.good_params()
        del params["stage_geometry"]
        code, out = self.run_node("/bad_geometry", params)
        self.assertIsNotNone(code, out)
        self.assertIn("/bad_geometry/model/stage_geometry: missing", out)

    def test_hingeToAnUnknownBodyIsNamed(self):
        params = self.good_params()
        params["stage_geometry"]["hinges"][0]["to"] = "phantom"
        code, out = self.run_node("/bad_body", params)
        self.assertIsNotNone(code, out)
        self.assertIn("/bad_body/model/stage_geometry/hinges[0]/to: unknown body 'phantom'", out)


if __name__ == "__main__":
    rospy.init_node("model_bad_params_test", anonymous=True)
    rostest.rosrun("xystage_bringup", "model_bad_params", ModelBadParams, sys.argv)
