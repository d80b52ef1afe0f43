#!/usr/bin/python3
"""Tests of stage_config's core (xystage_bringup.config_dir) without a stack: a lab's directory made from a
shipped folder reached through a link holds real copies, a folder with anything in it is refused untouched, and
the check names each missing, dangling or malformed file."""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import roslib.packages

from xystage_bringup.config_dir import STACK_FILES, ConfigDirError, check_config_dir, init_config_dir

STAGE_CONFIG = roslib.packages.find_node("xystage_bringup", "stage_config")[0]


class ConfigDirTest(unittest.TestCase):
    def setUp(self):
        self.work = tempfile.mkdtemp(prefix="config_dir_test_")
        # a shipped folder seen through a relative link, as the devel space's config/ is
        self.real = os.path.join(self.work, "real_config")
        os.makedirs(self.real)
        for name in STACK_FILES:
            with open(os.path.join(self.real, name), "w") as f:
                f.write(f"{name.split('.')[0]}: {{value: 1.0}}\n")
        with open(os.path.join(self.real, "experiments.yaml"), "w") as f:
            f.write("experiments: []\n")
        os.makedirs(os.path.join(self.work, "pkg"))
        self.shipped = os.path.join(self.work, "pkg", "config")
        os.symlink("../real_config", self.shipped)

    def tearDown(self):
        shutil.rmtree(self.work)

    def test_init_copies_the_stack_files_as_real_files_through_a_link(self):
        # Given a shipped folder reached through a link, When a new directory is made from it
        target = os.path.join(self.work, "lab", "mystage")
        written = init_config_dir(target, self.shipped)
        # Then it holds the stack's files, each a regular file with the shipped content, and nothing else
        self.assertEqual(sorted(os.listdir(target)), sorted(STACK_FILES))
        self.assertEqual(len(written), len(STACK_FILES))
        for name in STACK_FILES:
            path = os.path.join(target, name)
            self.assertFalse(os.path.islink(path), path)
            with open(path) as copy, open(os.path.join(self.real, name)) as original:
                self.assertEqual(copy.read(), original.read())
        # and the link removed afterwards leaves the copy whole
        os.remove(self.shipped)
        self.assertEqual(check_config_dir(target), [])

    def test_init_into_an_empty_directory_is_allowed(self):
        target = os.path.join(self.work, "empty")
        os.makedirs(target)
        init_config_dir(target, self.shipped)
        self.assertEqual(check_config_dir(target), [])

    def test_init_refuses_a_directory_that_holds_anything_and_changes_nothing(self):
        target = os.path.join(self.work, "used")
        os.makedirs(target)
        with open(os.path.join(target, "plant.yaml"), "w") as f:
            f.write("mine: true\n")
        with self.assertRaisesRegex(ConfigDirError, "not empty"):
            init_config_dir(target, self.shipped)
        self.assertEqual(os.listdir(target), ["plant.yaml"])
        with open(os.path.join(target, "plant.yaml")) as f:
            self.assertEqual(f.read(), "mine: true\n")

    def test_init_refuses_a_file_and_an_incomplete_source(self):
        a_file = os.path.join(self.work, "a_file")
        open(a_file, "w").close()
        with self.assertRaisesRegex(ConfigDirError, "not a directory"):
            init_config_dir(a_file, self.shipped)
        os.remove(os.path.join(self.real, "model.yaml"))
        target = os.path.join(self.work, "new")
        with self.assertRaisesRegex(ConfigDirError, "lacks model.yaml"):
            init_config_dir(target, self.shipped)
        self.assertFalse(os.path.exists(target), "nothing is written when the source is incomplete")

    def test_check_names_each_missing_dangling_and_malformed_file(self):
        target = os.path.join(self.work, "broken")
        init_config_dir(target, self.shipped)
        os.remove(os.path.join(target, "stage.yaml"))
        os.remove(os.path.join(target, "plant.yaml"))
        os.symlink("/nonexistent/plant.yaml", os.path.join(target, "plant.yaml"))
        with open(os.path.join(target, "model.yaml"), "w") as f:
            f.write(": [\n")
        with open(os.path.join(target, "driver.yaml"), "w") as f:
            f.write("- a list\n")
        problems = "\n".join(check_config_dir(target))
        self.assertRegex(problems, r"stage\.yaml: missing \(no such file\)")
        self.assertRegex(problems, r"plant\.yaml: missing \(a dangling link\)")
        self.assertRegex(problems, r"model\.yaml: unreadable")
        self.assertRegex(problems, r"driver\.yaml: not a YAML mapping")
        self.assertEqual(len(check_config_dir(target)), 4)
        self.assertEqual(check_config_dir(os.path.join(self.work, "absent")),
                         [f"{os.path.join(self.work, 'absent')}: no such directory"])

    def test_the_command_makes_and_checks_a_directory_from_the_shipped_config(self):
        # Given the package's own config (the repository's config/ through the package's link)
        target = os.path.join(self.work, "mystage")
        made = subprocess.run([STAGE_CONFIG, "init", target], capture_output=True, text=True)
        self.assertEqual(made.returncode, 0, made.stderr)
        self.assertIn(f"config_dir:={target}", made.stdout)
        self.assertEqual(subprocess.run([STAGE_CONFIG, "check", target]).returncode, 0)
        # When it is run again on the same folder, Then it refuses (exit 1) and says why
        again = subprocess.run([STAGE_CONFIG, "init", target], capture_output=True, text=True)
        self.assertEqual(again.returncode, 1)
        self.assertIn("not empty", again.stderr)
        self.assertEqual(subprocess.run([STAGE_CONFIG, "bogus"], capture_output=True).returncode, 2)


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("xystage_bringup", "config_dir", ConfigDirTest, sys.argv)
