#!/usr/bin/python3
"""What stage.launch puts on the parameter server, read with `roslaunch --dump-params` (nothing is started): the
simulator seed comes from the config folder's simulator.yaml unless the launch argument `seed` names one."""
import os
import re
import shutil
import subprocess
import tempfile
import unittest

import rospkg
import yaml

SEED_KEY = "/xystage/driver/simulator/seed"
OVERRIDE_KEY = "/xystage/driver/config_overrides/simulator/seed"


def dump_params(*args):
    out = subprocess.run(["roslaunch", "--dump-params", "xystage_bringup", "stage.launch", "pacing:=lockstep", *args],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    return yaml.safe_load(out)


class SeedTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.config = tempfile.mkdtemp(prefix="xystage_seed_test_")
        shipped = os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config")
        for name in os.listdir(shipped):
            shutil.copy(os.path.join(shipped, name), cls.config)
        path = os.path.join(cls.config, "simulator.yaml")
        with open(path) as stream:
            text = stream.read()
        # Given a lab's config folder whose simulator.yaml says seed 7 (the shipped file says 1)
        text, replaced = re.subn(r"(?m)^seed:\s*\d+", "seed: 7", text)
        assert replaced == 1, "config/simulator.yaml has no top-level 'seed:' line"
        with open(path, "w") as stream:
            stream.write(text)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.config)

    def test_the_seed_of_simulator_yaml_is_used_when_the_launch_gives_none(self):
        params = dump_params(f"config_dir:={self.config}")
        self.assertEqual(params[SEED_KEY], 7)
        self.assertNotIn(OVERRIDE_KEY, params)

    def test_a_seed_given_at_launch_replaces_the_file_and_is_recorded_as_an_override(self):
        params = dump_params(f"config_dir:={self.config}", "seed:=3")
        self.assertEqual(params[SEED_KEY], 3)
        self.assertIn("arg seed", params[OVERRIDE_KEY])

    def test_the_shipped_config_keeps_its_seed(self):
        shipped = os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config", "simulator.yaml")
        with open(shipped) as stream:
            expected = yaml.safe_load(stream)["seed"]
        self.assertEqual(dump_params()[SEED_KEY], expected)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "launch_params", SeedTest)
