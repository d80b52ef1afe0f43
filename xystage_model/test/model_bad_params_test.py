#!/usr/bin/python3
"""rostest: model_node refuses to start -- it EXITS with status 1 -- with one clear message naming the key
and the file it came from when a parameter is missing or has the wrong type. The parameters are set as
launch/model.launch sets them: each file's content plus a config_file naming it."""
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
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env=dict(os.environ, ROSCONSOLE_STDOUT_LINE_BUFFERED="1"))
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
        params["config_file"] = "config/model.yaml"
        params["stage_geometry"]["config_file"] = "config/stage_geometry.yaml"
        return params

    def assertRefused(self, code, out, message):
        """The node exited by itself with status 1 (not killed, not still running) and said `message`."""
        self.assertIsNotNone(code, "node kept running:\n" + out)
        self.assertEqual(code, 1, out)
        self.assertIn(message, out)

    def test_missingYoungsModulusIsNamed(self):
        params = self.good_params()
        del params["material"]["youngs_modulus"]
        code, out = self.run_node("/bad_missing", params)
        self.assertRefused(code, out, "/bad_missing/model/material/youngs_modulus (config/model.yaml): missing")

    def test_stringThicknessIsNamed(self):
        params = self.good_params()
        params["design"]["hinge_thickness"] = "0.8 mm"
        code, out = self.run_node("/bad_type", params)
        self.assertRefused(code, out, "/bad_type/model/design/hinge_thickness (config/model.yaml): must be a number, "
                           "got a string '0.8 mm'")

    def test_missingGeometryIsNamed(self):
        params = self.good_params()
        del params["stage_geometry"]
        code, out = self.run_node("/bad_geometry", params)
        self.assertRefused(code, out, "/bad_geometry/model/stage_geometry (config/model.yaml): missing")

    def test_hingeToAnUnknownBodyIsNamed(self):
        params = self.good_params()
        params["stage_geometry"]["hinges"][0]["to"] = "phantom"
        code, out = self.run_node("/bad_body", params)
        self.assertRefused(code, out, "/bad_body/model/stage_geometry/hinges[0]/to (config/stage_geometry.yaml): "
                           "unknown body 'phantom'")

    def test_ruleOnAListElementNamesItsFullKey(self):
        # A rule of the config struct (not a type error), on a dictionary inside a list: the full key with the
        # list position, the file and the value the user wrote.
        params = self.good_params()
        params["optimization"]["start_points"][1]["hinge_width"] = -0.024
        code, out = self.run_node("/bad_start", params)
        self.assertRefused(code, out, "/bad_start/model/optimization/start_points[1]/hinge_width (config/model.yaml) "
                           "= -0.024: must be finite and > 0 m")

    def test_numberWrittenWithoutExponentSignIsANumber(self):
        # YAML 1.1 reads 7.17e10 as a string; the loader's rule takes it as the number (the node starts).
        params = self.good_params()
        params["material"]["youngs_modulus"] = "7.17e10"
        code, out = self.run_node("/number_string", params)
        self.assertIsNone(code, "the node should keep serving:\n" + out)
        self.assertIn("serving in /number_string/model", out)


if __name__ == "__main__":
    rospy.init_node("model_bad_params_test", anonymous=True)
    rostest.rosrun("xystage_model", "model_bad_params", ModelBadParams, sys.argv)
