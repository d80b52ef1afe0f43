#!/usr/bin/python3
"""The install space as a lab deploys it: built from a clean clone, run with nothing of the source tree.

Clones the source tree's HEAD (git) into a temporary folder, builds and installs it there with the README's
command (`bash src/scripts/build.sh install -DCMAKE_INSTALL_PREFIX=PREFIX`, in a clean environment, with
ccache when it is on PATH), then moves the clone away and, from a folder outside it, in `env -i` with
PATH=/usr/bin:/bin, HOME and ROS_MASTER_URI (a free port) and only PREFIX/setup.bash sourced, runs the
commands of the README's "Deploying to the stage computer" section: stage_config init, stage.launch in
lockstep with recording into the new config directory, stage_client status, a step and a 10 Hz sine, the
model's get_modes service, stage_report --strict on the bag; then the boot unit's own commands
(ExecStartPre, ExecStart) with the simulator's arguments, stopped with the unit's KillSignal. It checks that
`find PREFIX -type l` is empty, that no installed text file names the source root, that no installed
binary has a source path compiled into its strings (outside a short list of known ones, named with the
package that must fix them), that `systemd-analyze verify` accepts the unit (when available), and that
every command of the README section's bash blocks (except the `sudo` lines: the root steps of a real
stage computer) is one the test ran.

Not a rostest: it starts its own roslaunch (and master) from the install space. Registered with ctest by
xystage_bringup's CMakeLists (catkin_run_tests_target); by hand, after a build:
    /usr/bin/python3 test/install_space/install_space_test.py --source . --text
"""
import argparse
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

BUILD_TIMEOUT = 1500.0   # s: a clean build without ccache on 2 cores is about 4 min
COMMAND_TIMEOUT = 120.0  # s per client command (lockstep at 5x real time)
STACK_UP_TIMEOUT = 60.0  # s from roslaunch until stage_client status answers
STOP_TIMEOUT = 30.0      # s for roslaunch to end after SIGINT
README_SECTION = "## Deploying to the stage computer"
# What README shows as the prefix: the test's own prefix replaces it when the README's commands are compared
# with the ones run (the rest is literal: HOME is the test's own).
README_PREFIX = "/opt/xystage"
# Installed binaries known to carry a source path among their strings, with the change that removes it. Any
# other binary with one fails the test.
KNOWN_SOURCE_PATHS = {
    "bench_model": "xystage_model: XYSTAGE_CONFIG_DIR is the source tree's config/",
    "control_bench": "xystage_control: XYSTAGE_EXPERIMENTS_FILE is the source tree's config/experiments.yaml",
    "path_bench": "xystage_control: XYSTAGE_EXPERIMENTS_FILE is the source tree's config/experiments.yaml",
    "ident_bench": "xystage_control: XYSTAGE_EXPERIMENTS_FILE is the source tree's config/experiments.yaml",
}
UNIT = "share/xystage_bringup/systemd/xystage.service"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def clean_clone(source, clone):
    """clone = the source tree's committed HEAD (its worktree's HEAD when source is a git worktree)."""
    head = subprocess.run(["git", "-C", source, "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        raise RuntimeError(f"{source} is not a git checkout ({head.stderr.strip()}): the test builds a clean clone "
                           f"of its HEAD")
    for command in (["git", "init", "-q", clone], ["git", "-C", clone, "fetch", "-q", source, "HEAD"],
                    ["git", "-C", clone, "checkout", "-q", "FETCH_HEAD"]):
        subprocess.run(command, check=True, capture_output=True)
    dirty = subprocess.run(["git", "-C", source, "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout
    if dirty:
        print(f"note: {source} has uncommitted changes; the test builds its HEAD without them", flush=True)
    cloned = subprocess.run(["git", "-C", clone, "rev-parse", "HEAD"], capture_output=True, text=True, check=True)
    if cloned.stdout.strip() != head.stdout.strip():
        raise RuntimeError(f"cloned {cloned.stdout.strip()}, expected {source}'s HEAD {head.stdout.strip()}")
    return head.stdout.strip()


def build_environment(clone):
    """A clean environment for the build: nothing of the caller's ROS workspaces (catkin would chain the
    install space to them), ccache when installed (paths rewritten relative to the clone, so the objects of
    an earlier build of the same sources are reused)."""
    env = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root"), "LANG": "C.UTF-8"}
    if shutil.which("ccache", path="/usr/bin:/bin"):
        env.update(CMAKE_C_COMPILER_LAUNCHER="ccache", CMAKE_CXX_COMPILER_LAUNCHER="ccache",
                   CCACHE_BASEDIR=clone, CCACHE_NOHASHDIR="1")
        for name in ("CCACHE_DIR", "CCACHE_MAXSIZE"):
            if name in os.environ:
                env[name] = os.environ[name]
    return env


def text_files(root):
    """Regular files under root that hold no NUL byte in their first 8 KiB (what grep -I calls text)."""
    for folder, _, names in os.walk(root):
        for name in names:
            path = os.path.join(folder, name)
            if os.path.isfile(path) and not os.path.islink(path):
                with open(path, "rb") as f:
                    if b"\0" not in f.read(8192):
                        yield path


def elf_strings(path):
    """The printable strings of an ELF file's .rodata (string literals; not its debug information)."""
    dump = subprocess.run(["readelf", "-p", ".rodata", path], capture_output=True, text=True, errors="replace")
    return dump.stdout if dump.returncode == 0 else ""


def is_elf(path):
    with open(path, "rb") as f:
        return f.read(4) == b"\x7fELF"


def readme_commands(readme):
    """Each command line of the bash blocks in README_SECTION: comments and `sudo` lines left out."""
    with open(readme) as f:
        text = f.read()
    start = text.find(README_SECTION + "\n")
    if start < 0:
        raise AssertionError(f"{readme} has no section '{README_SECTION}'")
    end = text.find("\n## ", start + 1)
    section = text[start:end if end > 0 else len(text)]
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", section, re.S):
        for line in block.splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()
            if line and not line.startswith("#") and not line.startswith("sudo "):
                commands.append(line)
    return commands


def systemd_words(value, env):
    """An Exec line as systemd splits and expands it: ${NAME} is one word, a lone $NAME word splits."""
    words = []
    for word in shlex.split(value):
        lone = re.fullmatch(r"\$([A-Za-z_][A-Za-z0-9_]*)", word)
        if lone:
            words.extend(env.get(lone.group(1), "").split())
        else:
            words.append(re.sub(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}", lambda m: env.get(m.group(1), ""), word))
    return words


def unit_service(path):
    """The [Service] section's settings: name -> list of values (Environment= parsed into a dict)."""
    settings, env, section = {}, {}, None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            if line.startswith("["):
                section = line
                continue
            if section != "[Service]":
                continue
            name, _, value = line.partition("=")
            if name == "Environment":
                for assignment in shlex.split(value):
                    key, _, val = assignment.partition("=")
                    env[key] = val
            else:
                settings.setdefault(name, []).append(value)
    return settings, env


class InstallSpace(unittest.TestCase):
    source = None     # the source tree (set from the command line)
    keep = False

    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="xystage_install_")
        cls.clone = os.path.join(cls.work, "xystage")
        cls.prefix = os.path.join(cls.work, "prefix")
        cls.home = os.path.join(cls.work, "home")
        cls.outside = os.path.join(cls.work, "elsewhere")
        for folder in (cls.home, cls.outside):
            os.makedirs(folder)
        cls.port = free_port()
        cls.ran = []          # the command lines run, README's prefix put back
        cls.unavailable = []  # README commands this machine cannot run (named in the output)
        cls.log_path = os.path.join(cls.work, "install_space.log")
        cls.log = open(cls.log_path, "w")
        started = time.monotonic()
        cls.commit = clean_clone(cls.source, cls.clone)
        build = ["bash", "src/scripts/build.sh", "install", f"-DCMAKE_INSTALL_PREFIX={cls.prefix}"]
        cls.note(f"$ (in a clone of {cls.source} at {cls.commit}) {' '.join(build)}")
        built = subprocess.run(build, cwd=cls.clone, env=build_environment(cls.clone), stdout=cls.log,
                               stderr=subprocess.STDOUT, timeout=BUILD_TIMEOUT)
        cls.build_seconds = time.monotonic() - started
        cls.note(f"build and install: exit {built.returncode}, {cls.build_seconds:.0f} s")
        cls.record(f"bash src/scripts/build.sh install -DCMAKE_INSTALL_PREFIX={cls.prefix}")
        cls.record(f"source {cls.prefix}/setup.bash")   # before every command below
        if built.returncode != 0:
            raise AssertionError(f"the install build failed (exit {built.returncode}); log {cls.log_path}:\n"
                                 + cls.tail())
        # Nothing of the source may be needed from here on: the clone (with its build and devel spaces) goes.
        cls.clone_away = cls.clone + ".moved_away"
        os.rename(cls.clone, cls.clone_away)

    @classmethod
    def tearDownClass(cls):
        cls.log.close()
        if not cls.keep:
            shutil.rmtree(cls.work, ignore_errors=True)

    @classmethod
    def note(cls, line):
        cls.log.write(line + "\n")
        cls.log.flush()
        print(line, flush=True)

    @classmethod
    def tail(cls, chars=4000):
        cls.log.flush()
        with open(cls.log_path, errors="replace") as f:
            return f.read()[-chars:]

    @classmethod
    def record(cls, command):
        """Remembers a command line as the README writes it."""
        cls.ran.append(command.replace(cls.prefix, README_PREFIX))

    # -- running in the deployed environment -----------------------------------------------------------------
    def environment(self):
        return {"PATH": "/usr/bin:/bin", "HOME": self.home, "ROS_MASTER_URI": f"http://127.0.0.1:{self.port}/"}

    def shell(self, command):
        """argv that runs a command line with only PREFIX/setup.bash sourced."""
        return ["bash", "-c", f"source {self.prefix}/setup.bash && {command}"]

    def run_command(self, command, expect=0, timeout=COMMAND_TIMEOUT):
        self.record(command)
        self.note(f"$ {command}")
        done = subprocess.run(self.shell(command), cwd=self.outside, env=self.environment(), capture_output=True,
                              text=True, timeout=timeout)
        self.log.write(done.stdout + done.stderr)
        self.log.flush()
        self.assertEqual(done.returncode, expect, f"`{command}` exited {done.returncode}:\n{done.stdout}\n"
                         f"{done.stderr}")
        return done.stdout + done.stderr

    def start(self, argv, label):
        self.note(f"$ {label} &")
        return subprocess.Popen(argv, cwd=self.outside, env=self.environment(), stdout=self.log,
                                stderr=subprocess.STDOUT, start_new_session=True)

    def wait_until_up(self, launch):
        deadline = time.monotonic() + STACK_UP_TIMEOUT
        while time.monotonic() < deadline:
            self.assertIsNone(launch.poll(), f"roslaunch ended (exit {launch.poll()}):\n{self.tail()}")
            probe = subprocess.run(self.shell("rosrun xystage_bringup stage_client status --timeout 5 --quiet"),
                                   cwd=self.outside, env=self.environment(), capture_output=True, text=True)
            if probe.returncode == 0:
                return
            time.sleep(1.0)
        self.fail(f"the stack did not answer stage_client status within {STACK_UP_TIMEOUT} s:\n{self.tail()}")

    def stop(self, launch, sig=signal.SIGINT):
        if launch.poll() is None:
            os.killpg(launch.pid, sig)
        try:
            return launch.wait(STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)
            launch.wait()
            self.fail(f"roslaunch did not end within {STOP_TIMEOUT} s of {sig.name}")

    # -- the tests (run in name order) -----------------------------------------------------------------------
    def test_1_install_space_has_no_links(self):
        links = subprocess.run(["find", self.prefix, "-type", "l"], capture_output=True, text=True).stdout.split()
        self.assertEqual(links, [], "links in the install space: " + ", ".join(
            f"{link} -> {os.readlink(link)}" for link in links))

    def test_2_no_installed_text_file_names_the_source(self):
        roots = {self.clone, os.path.realpath(self.source)}
        named = []
        for path in text_files(self.prefix):
            with open(path, errors="replace") as f:
                text = f.read()
            named.extend(f"{path}: {root}" for root in roots if root in text)
        self.assertEqual(named, [], "installed files naming a source path:\n" + "\n".join(named))

    def test_3_no_installed_binary_has_a_source_path_compiled_in(self):
        offenders, known = [], []
        for folder, _, names in os.walk(self.prefix):
            for name in names:
                path = os.path.join(folder, name)
                if os.path.isfile(path) and is_elf(path) and self.clone in elf_strings(path):
                    (known if name in KNOWN_SOURCE_PATHS else offenders).append(path)
        for path in known:
            self.note(f"known source path in {path} ({KNOWN_SOURCE_PATHS[os.path.basename(path)]})")
        self.assertEqual(offenders, [], "installed binaries with a source path in their strings:\n"
                         + "\n".join(offenders))

    def test_4_launch_files_resolve_inside_the_prefix(self):
        files = self.run_command("roslaunch --files xystage_bringup stage.launch").split()
        self.assertIn(os.path.join(self.prefix, "share/xystage_bringup/launch/stage.launch"), files)
        outside = [f for f in files if not f.startswith(self.prefix + "/")]
        self.assertEqual(outside, [], "stage.launch reads files outside the prefix")

    def test_5_stack_runs_from_the_install_space(self):
        # Given a config directory made the documented way, and the stack brought up on it, recording
        self.assertTrue(self.run_command("rosrun xystage_bringup stage_config init ~/mystage"))
        self.run_command("rosrun xystage_bringup stage_config check ~/mystage")
        roslaunch = ("roslaunch xystage_bringup stage.launch pacing:=lockstep config_dir:=$HOME/mystage "
                     "record:=true bag:=$HOME/deploy.bag")
        self.record(roslaunch)
        launch = self.start(self.shell(roslaunch), roslaunch)
        try:
            self.wait_until_up(launch)
            # When a step, a 10 Hz sine and a model service are run through the installed tools
            status = self.run_command("rosrun xystage_bringup stage_client status")
            self.assertIn("mystage", self.run_command("rosparam get /xystage/driver/config_file"))
            step = self.run_command("rosrun xystage_bringup stage_client step --target-um 10 20.5")
            sine = self.run_command(
                "rosrun xystage_bringup stage_client sine --amplitude-um 2.5 --frequency 10 --mode ff+fb")
            modes = self.run_command('rosservice call /xystage/model/get_modes "{payload_mass: 2.0, count: 3}"')
        finally:
            # (Ctrl-C: the recorder closes the bag)
            self.stop(launch)
        # Then each answered, and the report of the recording has both goals without gaps or disagreements
        self.assertIn("SUCCEEDED", step)
        self.assertIn("SUCCEEDED", sine)
        self.assertRegex(modes, r"frequenc")
        self.assertIn("faults: none", status)
        bag = os.path.join(self.home, "deploy.bag")
        self.assertTrue(os.path.isfile(bag), f"no bag {bag}:\n{self.tail()}")
        report = self.run_command("rosrun xystage_bringup stage_report ~/deploy.bag --strict")
        self.assertRegex(report, r"\b0 gaps, 0 duplicate blocks, 2 goals")
        # And the paper comparison reads the installed config/ (found through ROS, not the source tree)
        tables = self.run_command("rosrun xystage_model paper_tables")
        self.assertIn("Table II: output stiffness", tables)

    def test_6_boot_unit_verifies_and_starts_the_stack(self):
        unit = os.path.join(self.prefix, UNIT)
        self.assertTrue(os.path.isfile(unit), f"no boot unit {unit}")
        verify = f"systemd-analyze verify {unit}"
        if shutil.which("systemd-analyze", path="/usr/bin:/bin"):
            self.run_command(verify)
        else:
            self.note("systemd-analyze is not installed: the unit is only parsed")
            self.unavailable.append(verify.replace(self.prefix, README_PREFIX))
        settings, unit_env = unit_service(unit)
        self.assertIn("ExecStart", settings)
        self.assertIn("XYSTAGE_CONFIG_DIR", unit_env)
        self.assertIn("guard:=true", unit_env.get("XYSTAGE_LAUNCH_ARGS", ""),
                      "the unit starts the driver's guard process")
        # Given the unit's own commands with a lab's config directory and the simulator instead of the board
        config = os.path.join(self.home, "unit_config")
        self.run_command(f"rosrun xystage_bringup stage_config init {config}")
        unit_env.update(XYSTAGE_CONFIG_DIR=config, XYSTAGE_LAUNCH_ARGS="backend:=simulator pacing:=lockstep")
        for pre in settings.get("ExecStartPre", []):
            self.run_command(shlex.join(systemd_words(pre, unit_env)))
        start = systemd_words(settings["ExecStart"][0], unit_env)
        launch = self.start(start, shlex.join(start))
        try:
            # When it is up, Then a goal runs, and the unit's stop signal ends it
            self.wait_until_up(launch)
            self.assertIn("SUCCEEDED", self.run_command("rosrun xystage_bringup stage_client step --target-um 12 20"))
        finally:
            status = self.stop(launch, signal.Signals[settings.get("KillSignal", ["SIGTERM"])[0]])
        self.assertEqual(status, 0, f"the unit's ExecStart ended with {status}:\n{self.tail()}")

    def test_7_readme_commands_are_the_ones_run(self):
        readme = os.path.join(self.clone_away, "README.md")
        commands = readme_commands(readme)
        self.assertTrue(commands, f"no commands in {readme}'s '{README_SECTION}'")
        not_run = [c for c in commands if c not in self.ran and c not in self.unavailable]
        self.assertEqual(not_run, [], "README commands the test did not run:\n" + "\n".join(not_run)
                         + "\nthe test ran:\n" + "\n".join(self.ran))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."),
                        help="source tree whose HEAD is cloned (default: the one holding this script)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder (clone, prefix, logs)")
    parser.add_argument("--text", action="store_true", help="plain unittest output instead of JUnit XML")
    args, rest = parser.parse_known_args()
    InstallSpace.source = os.path.realpath(args.source)
    InstallSpace.keep = args.keep
    if args.text:
        unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
    else:
        import rosunit
        sys.argv = [sys.argv[0]] + rest
        rosunit.unitrun("xystage_bringup", "install_space", InstallSpace)


if __name__ == "__main__":
    main()
