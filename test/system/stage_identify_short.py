#!/usr/bin/python3
"""System test of `stage_identify --short` against the simulator (test/system/stage_identify.test): the command's exit
status and summary, and every run file it wrote, checked with this file's own arithmetic: the CSV's columns and
sample count (cycles x period), contiguous loop indices, u on the excited axis = bias + a zero-mean periodic
excitation bounded by the amplitude (bit-exact repeats), u on the other axis = its bias; the YAML's keys. For each
later tool that is installed, its file must exist and load (plant.yaml, controller.yaml, bode.png); by default a
triangle per axis is played too and the plant is fitted through its hysteresis model, which controller.yaml names.
Then the hysteresis identification: `--excitation triangle` on X at 0.5 Hz, where Eq. (37)'s 2 Hz pole
lags by a loop as wide as the hysteresis itself; the model in hysteresis.yaml, run by this file's own play
operators, must hold the hysteresis alone (the fit goes through the plant's dynamics), not the lag."""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import roslib.packages
import yaml

from xystage_bringup import identify
from loop_arithmetic import loop_width  # this folder: the tests' own arithmetic

STAGE_IDENTIFY = roslib.packages.find_node("xystage_bringup", "stage_identify")[0]
FIT = roslib.packages.find_node("xystage_control", "xystage_identify_fit")
LATER_STEPS = {"xystage_identify_fit": FIT, "xystage_tune": roslib.packages.find_node("xystage_control", "xystage_tune"),
               "plot_identification": roslib.packages.find_node("xystage_bringup", "plot_identification")}
TS = 5e-5
AMPLITUDES = (1.0, 4.0)   # V, --short
BIAS = 5.0
MEAN_TOLERANCE = 1e-9     # V over one 2000-sample period
PEAK_TOLERANCE = 1e-9     # V
MIN_GAIN_RATIO, MAX_GAIN_RATIO = 1.15, 1.5   # 4 V over 1 V gain: measured 1.35 (X), 1.34 (Y); 1 Hz sines give 1.34
TRIANGLE_PERIOD = 2.0     # s: 0.5 Hz
# The simulator's hysteresis is a 12 % loop (config/simulator.yaml); a model holding the lag too would show the
# recorded loop (~32 % at 0.5 Hz). The model's loop may differ from 12 % by what the 20-play grid and creep's share
# at this rate make of it.
MODEL_LOOP = (0.10, 0.16)
MIN_LAG_LOOP = 0.08       # recorded loop minus the model's: the 2 Hz pole's lag, 2 tau / (T / 2) = 16 % here
EXCITATION_KEYS = {"kind", "sample_period", "amplitude", "f_min", "f_max", "period", "periods", "transient_periods",
                   "crest_factor", "seed"}


def play_model(model, u):
    """v = gain u + sum_i w_i F_{r_i}[u] + offset, every play starting centred at u[0]."""
    state = np.full(len(model["thresholds"]), u[0])
    r, w = np.asarray(model["thresholds"]), np.asarray(model["weights"])
    v = np.empty_like(u)
    for k, x in enumerate(u):
        state = np.maximum(x - r, np.minimum(x + r, state))
        v[k] = model["gain"] * x + w @ state + model["offset"]
    return v


class StageIdentifyRefusals:
    """What a lab meets when a request cannot work: a clear reason, exit status 1 or 2, nothing left behind."""

    def test_a_band_every_run_refuses_says_so_once_and_leaves_no_folder_or_bag(self):
        out = os.path.join(tempfile.mkdtemp(prefix="stage_identify_band_"), "new")
        done = subprocess.run([STAGE_IDENTIFY, "--short", "--band", "1", "12000", "--out", out, "--timeout", "90"],
                              capture_output=True, text=True, timeout=140)
        text = done.stdout + done.stderr
        self.assertEqual(done.returncode, 1, text)
        self.assertIn("FAILED: every run was refused or failed", text)
        self.assertIn("band_max", text)   # the server's reason, per run
        self.assertNotIn("needs a run of each axis", text)
        self.assertFalse(os.path.exists(out), f"{out} left behind: {os.listdir(out) if os.path.isdir(out) else ''}")

    def test_an_out_folder_under_a_file_is_refused_without_a_traceback(self):
        with tempfile.NamedTemporaryFile() as plain_file:
            done = subprocess.run([STAGE_IDENTIFY, "--short", "--out", os.path.join(plain_file.name, "identify")],
                                  capture_output=True, text=True, timeout=60)
        self.assertEqual(done.returncode, 2, done.stdout + done.stderr)
        self.assertIn("cannot create the folder", done.stderr)
        self.assertNotIn("Traceback", done.stderr)

    def test_without_a_master_it_ends_at_once(self):
        env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")   # the discard port: nothing listens
        done = subprocess.run([STAGE_IDENTIFY, "--short", "--out", tempfile.mkdtemp(prefix="stage_identify_nm_")],
                              capture_output=True, text=True, timeout=60, env=env)
        self.assertEqual(done.returncode, 2, done.stdout + done.stderr)
        self.assertIn("no ROS master at http://127.0.0.1:9", done.stderr)



class StageIdentifyShortTest(StageIdentifyRefusals, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = tempfile.mkdtemp(prefix="stage_identify_")
        cls.done = subprocess.run([STAGE_IDENTIFY, "--short", "--out", cls.out, "--timeout", "90"],
                                  capture_output=True, text=True, timeout=140)
        print(cls.done.stdout, cls.done.stderr)

        cls.hyst_out = os.path.join(cls.out, "hysteresis")
        cls.hyst = subprocess.run([STAGE_IDENTIFY, "--excitation", "triangle", "--axes", "x", "--amplitudes", "5",
                                   "--period", str(TRIANGLE_PERIOD), "--cycles", "3", "--settling-cycles", "1",
                                   "--out", cls.hyst_out, "--timeout", "90"],
                                  capture_output=True, text=True, timeout=140)
        print(cls.hyst.stdout, cls.hyst.stderr)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)

    def test_command_succeeds_or_names_the_missing_step(self):
        missing = [name for name, found in LATER_STEPS.items() if not found]
        self.assertEqual(self.done.returncode, 7 if missing else 0, self.done.stdout + self.done.stderr)
        for name in missing:
            self.assertIn(f"MISSING: {name}", self.done.stdout)
        self.assertIn("runs done", self.done.stdout)
        self.assertNotIn("FAILED", self.done.stdout)

    def test_every_run_file_holds_bias_plus_the_excitation(self):
        gain = {}
        for axis in ("x", "y"):
            for amplitude in AMPLITUDES:
                name = f"{axis}_multisine_{amplitude:g}V".replace(".", "p")
                with open(os.path.join(self.out, name + ".yaml")) as f:
                    run = yaml.safe_load(f)
                self.assertEqual(run["excited_axis"], axis, name)
                self.assertEqual(run["loop"], "open", name)
                self.assertEqual(run["bias"], [BIAS, BIAS], name)
                self.assertEqual(run["amplitude"], amplitude, name)
                self.assertEqual(set(run["excitation"]), EXCITATION_KEYS, name)
                spec = run["excitation"]
                self.assertEqual(spec["kind"], "multisine", name)
                n = int(round(spec["period"] / TS))
                csv_path = os.path.join(self.out, name + ".csv")
                with open(csv_path) as f:
                    self.assertEqual(f.readline().strip(), "index,u_x,u_y,y_x,y_y", name)
                data = identify.read_run_csv(csv_path)
                self.assertEqual(len(data["index"]), spec["periods"] * n, name)
                np.testing.assert_array_equal(np.diff(data["index"]), 1.0, err_msg=name)
                excited, other = ("u_x", "u_y") if axis == "x" else ("u_y", "u_x")
                np.testing.assert_array_equal(data[other], BIAS, err_msg=f"{name}: the other axis at its bias")
                periods = data[excited].reshape(spec["periods"], n)
                for p in range(1, spec["periods"]):
                    np.testing.assert_array_equal(periods[p], periods[0], err_msg=f"{name}: period {p}")
                e = periods[0] - BIAS
                self.assertLess(abs(e.mean()), MEAN_TOLERANCE, name)
                self.assertAlmostEqual(np.abs(e).max(), amplitude, delta=PEAK_TOLERANCE, msg=name)
                # Gain at the excited lines, from the measured periods (transient out, linear drift removed):
                # sum |Y| / sum |U| over the DFT bins where the excitation has its energy.
                skip = spec["transient_periods"] * n
                y = data["y_x" if axis == "x" else "y_y"][skip:]
                y = y - np.polyval(np.polyfit(np.arange(y.size), y, 1), np.arange(y.size))
                u = data[excited][skip:] - BIAS
                U, Y = np.abs(np.fft.rfft(u)), np.abs(np.fft.rfft(y))
                lines = U > 1e-3 * U.max()
                gain[axis, amplitude] = Y[lines].sum() / U[lines].sum()
        # The position answers the excitation, and more per volt at 4 V than at 1 V: the hysteresis model's
        # small-signal gain is below its large-signal gain (xystage_driver/README.md, 0.737 at 1 V, 0.989 at 4 V).
        print("gain at the excited lines (m/V):", gain)
        for axis in ("x", "y"):
            self.assertGreater(gain[axis, AMPLITUDES[0]], 1e-8, f"{axis}: the stage did not move")
            ratio = gain[axis, AMPLITUDES[1]] / gain[axis, AMPLITUDES[0]]
            self.assertGreater(ratio, MIN_GAIN_RATIO, f"{axis}: {gain}")
            self.assertLess(ratio, MAX_GAIN_RATIO, f"{axis}: {gain}")

    def test_fitted_plant_tuned_controller_and_plot_exist_when_the_tools_do(self):
        if not FIT:
            self.skipTest("xystage_identify_fit is not built on this branch")
        with open(os.path.join(self.out, "plant.yaml")) as f:
            plant = yaml.safe_load(f)
        self.assertIn("nominal_plant", plant)
        for axis in ("x", "y"):
            self.assertTrue(plant["nominal_plant"][axis]["denominator"])
        if LATER_STEPS["xystage_tune"]:
            with open(os.path.join(self.out, "controller.yaml")) as f:
                controller = yaml.safe_load(f)
            for axis in ("x", "y"):
                self.assertIn(axis, controller)
        if LATER_STEPS["plot_identification"]:
            self.assertGreater(os.path.getsize(os.path.join(self.out, "bode.png")), 1000)

    def test_by_default_the_hysteresis_is_identified_and_the_plant_fitted_through_it(self):
        """One command on a hysteretic stage: the triangles' model, the multisine runs fitted through it (Hammerstein),
        the tuned controller naming the model, whose recorded G(0) is the fitted plant's."""
        out = self.done.stdout
        self.assertIn("then a triangle per axis for the hysteresis model, which is fitted first", out)
        for axis in ("x", "y"):
            with open(os.path.join(self.out, f"{axis}_triangle_5V.yaml")) as f:
                self.assertEqual(yaml.safe_load(f)["excitation"]["kind"], "triangle")
        if not FIT:
            self.skipTest("xystage_identify_fit is not built on this branch")
        self.assertIn("Hammerstein fit", out)
        self.assertIn("not checked against a known plant", out)
        self.assertNotIn("max error 1 Hz-2 kHz 0.000 %", out)
        with open(os.path.join(self.out, "plant.yaml")) as f:
            plant = yaml.safe_load(f)["nominal_plant"]
        with open(os.path.join(self.out, "hysteresis.yaml")) as f:
            model = yaml.safe_load(f)["hysteresis"]
        for axis in ("x", "y"):
            dc = plant[axis]["numerator"][-1] / plant[axis]["denominator"][-1]
            self.assertAlmostEqual(model[axis]["plant_dc_gain"] / dc, 1.0, delta=1e-6, msg=axis)
        if LATER_STEPS["xystage_tune"]:
            with open(os.path.join(self.out, "controller.yaml")) as f:
                controller = yaml.safe_load(f)
            self.assertEqual(controller["feedforward"]["hysteresis_file"],
                             os.path.realpath(os.path.join(self.out, "hysteresis.yaml")))

    def test_the_triangle_run_gives_a_model_of_the_hysteresis_without_the_plants_lag(self):
        done = self.hyst
        self.assertEqual(done.returncode, 0, done.stdout + done.stderr)
        self.assertIn("output error through the plant's dynamics", done.stdout)
        out = self.hyst_out
        with open(os.path.join(out, "x_triangle_5V.yaml")) as f:
            spec = yaml.safe_load(f)["excitation"]
        self.assertEqual(spec["kind"], "triangle")
        data = identify.read_run_csv(os.path.join(out, "x_triangle_5V.csv"))
        n = int(round(spec["period"] / TS))
        self.assertEqual(len(data["u_x"]), spec["periods"] * n)
        with open(os.path.join(out, "hysteresis.yaml")) as f:
            model = yaml.safe_load(f)["hysteresis"]["x"]
        u = data["u_x"]
        v = play_model(model, u)
        last = slice((spec["periods"] - 1) * n, None)   # plays settled: the input has swept its range before
        recorded, modelled = loop_width(u[last], data["y_x"][last]), loop_width(u[last], v[last])
        print(f"loop width at 0.5 Hz: recorded {100 * recorded:.2f} %, the model's own {100 * modelled:.2f} %")
        self.assertGreater(modelled, MODEL_LOOP[0])
        self.assertLess(modelled, MODEL_LOOP[1])
        self.assertGreater(recorded - modelled, MIN_LAG_LOOP, "the model holds the plant's lag")



if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "stage_identify_short", StageIdentifyShortTest, sys.argv)
