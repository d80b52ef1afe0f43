#!/usr/bin/python3
"""Two machines on one link, the stage computer and a lab, with and without stage_firewall.

Two network namespaces joined by a veth pair (TEST-NET-1 addresses, only inside them; nothing else is
addressed): the stage computer, 192.0.2.1, runs `roslaunch xystage_bringup stage.launch pacing:=lockstep` with
ROS_IP on the veth; the lab side has two hosts on one veth, an allowed workstation 192.0.2.10 and a stranger
192.0.2.20 (its probes bind that source address). In order:
  1. no firewall: the driver's start-up WARN and its diagnostics (printed by `stage_client status`) say the
     door is open; `stage_firewall status` names each open port with its process; the stranger reaches the
     master, a node's XML-RPC (getPid, and shutdown, which really ends robot_state_publisher) and a TCPROS
     port: the test of step 2 can fail;
  2. `stage_firewall apply --allow 192.0.2.10` twice (the same rules, another lab table untouched): the
     workstation runs `stage_client status` and a step goal over the veth; while a sine goal runs, the
     stranger fails to reach the master, the manager's XML-RPC (getPid, shutdown) and the TCPROS port, but
     reaches the kept ssh port; the goal completes, the manager is alive with the same pid, and the
     diagnostics and `stage_firewall status` say the door is closed;
  3. one machine: `stage_firewall apply` with no host allowed: the workstation is out too, `stage_client
     status` on the stage computer itself still answers, and a driver started now logs no WARN (its
     start-up line says the table is in force);
  4. `stage_firewall remove` leaves the ruleset as before apply, and the stranger reaches the master again;
  5. every namespace (with its veth and rules) is gone, and this machine's own ruleset is unchanged.
Needs root, ip and nft (Debian: iproute2, nftables). Registered with ctest by xystage_bringup's CMakeLists
(catkin_run_tests_target); by hand, after a build:

    /usr/bin/python3 test/security/firewall_two_hosts.py --text
"""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import xmlrpc.client

STAGE_ADDRESS = "192.0.2.1"
ALLOWED_ADDRESS = "192.0.2.10"
STRANGER_ADDRESS = "192.0.2.20"
PREFIX = 24
MASTER_URI = f"http://{STAGE_ADDRESS}:11311"
STAGE_LINK, LAB_LINK = "stage0", "lab0"
NS_PATTERN = re.compile(r"^xyfw(\d+)(stage|lab)$")
PROBE_TIMEOUT = 2.0      # s for one connection attempt of the stranger (a dropped SYN is never answered)
STACK_TIMEOUT = 90.0     # s for the stack to come up on a loaded 2-core machine
SSH_PORT = 22            # the kept port the stranger must still reach
SECOND_MASTER_PORT = 11312  # a driver started after apply, under a master of its own
LINE_BUFFERED = ["stdbuf", "-oL"]  # the nodes inherit it: their log lines reach the pipe as they are written


def run(cmd, timeout=30.0, check=True, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)
    if check and done.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {done.returncode}: {done.stderr.strip()}{done.stdout[-2000:]}")
    return done


# ---- what the stranger and the workstation do, inside the lab namespace (this file run with --probe) ----

class SourceTransport(xmlrpc.client.Transport):
    """XML-RPC from a chosen source address, giving up after PROBE_TIMEOUT s."""

    def __init__(self, source):
        super().__init__()
        self.source = source

    def make_connection(self, host):
        import http.client
        self._connection = host, http.client.HTTPConnection(host, timeout=PROBE_TIMEOUT,
                                                            source_address=(self.source, 0))
        return self._connection[1]


def xmlrpc_call(source, uri, method, *args):
    """('reached', reply) or ('failed', why)."""
    try:
        reply = getattr(xmlrpc.client.ServerProxy(uri, transport=SourceTransport(source)), method)(*args)
        return "reached", reply
    except (OSError, xmlrpc.client.Error) as error:
        return "failed", f"{type(error).__name__}: {error}"


def tcpros_subscribe(source, host, port, topic):
    """Open a TCPROS subscription to `topic` at host:port (a connection header) and read the publisher's
    header: ('reached', its fields) or ('failed', why)."""
    def field(text):
        data = text.encode()
        return len(data).to_bytes(4, "little") + data
    fields = b"".join(field(f) for f in ("callerid=/stranger", f"topic={topic}", "md5sum=*", "type=*",
                                         "tcp_nodelay=1"))
    try:
        with socket.socket() as s:
            s.settimeout(PROBE_TIMEOUT)
            s.bind((source, 0))
            s.connect((host, port))
            s.sendall(len(fields).to_bytes(4, "little") + fields)
            length = int.from_bytes(s.recv(4), "little")
            data = b""
            while len(data) < length:
                chunk = s.recv(length - len(data))
                if not chunk:
                    break
                data += chunk
        found = {}
        while len(data) >= 4:
            n = int.from_bytes(data[:4], "little")
            key, _, value = data[4:4 + n].decode(errors="replace").partition("=")
            found[key] = value
            data = data[4 + n:]
        return ("reached", found) if "type" in found else ("failed", f"no publisher header: {found}")
    except OSError as error:
        return "failed", f"{type(error).__name__}: {error}"


def tcp_connect(source, host, port):
    try:
        with socket.create_connection((host, port), timeout=PROBE_TIMEOUT, source_address=(source, 0)):
            return "reached", "connected"
    except OSError as error:
        return "failed", f"{type(error).__name__}: {error}"


def probe(request):
    """Run the probes of `request` (a dict) in parallel, from its source address; a dict of results."""
    source = request["source"]
    jobs = {
        "master getPid": lambda: xmlrpc_call(source, MASTER_URI, "getPid", "/stranger"),
    }
    if "node" in request:
        jobs["node getPid"] = lambda: xmlrpc_call(source, request["node"], "getPid", "/stranger")
    if "shutdown" in request:
        jobs["node shutdown"] = lambda: xmlrpc_call(source, request["shutdown"], "shutdown", "/stranger",
                                                    "stopped by a host on the network")
    if "tcpros" in request:
        host, port, topic = request["tcpros"]
        jobs["TCPROS subscribe"] = lambda: tcpros_subscribe(source, host, port, topic)
    if "port" in request:
        jobs[f"port {request['port']}"] = lambda: tcp_connect(source, STAGE_ADDRESS, request["port"])
    results = {}

    def one(name, job):
        results[name] = job()
    threads = [threading.Thread(target=one, args=item) for item in jobs.items()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results


def lookup(source):
    """From the workstation: the XML-RPC URIs of the stack's nodes, a TCPROS endpoint of /xystage/state."""
    master = xmlrpc.client.ServerProxy(MASTER_URI, transport=SourceTransport(source))
    publishers = {topic: nodes for topic, nodes in master.getSystemState("/workstation")[2][0]}
    uris = {n: master.lookupNode("/workstation", n)[2] for n in ("/xystage/manager", "/xystage/robot_state_publisher")}
    state_node = publishers["/xystage/state"][0]
    state_uri = master.lookupNode("/workstation", state_node)[2]
    node = xmlrpc.client.ServerProxy(state_uri, transport=SourceTransport(source))
    _, _, (_, host, port) = node.requestTopic("/workstation", "/xystage/state", [["TCPROS"]])
    pids = {n: xmlrpc.client.ServerProxy(u, transport=SourceTransport(source)).getPid("/workstation")[2]
            for n, u in uris.items()}
    return {"uris": uris, "pids": pids, "tcpros": [host, port, "/xystage/state"]}


# ---- the two machines ----

class TwoHosts:
    """The stage and lab namespaces, their veth pair and addresses; everything in them ends with them."""

    def __init__(self):
        self.stage = f"xyfw{os.getpid()}stage"
        self.lab = f"xyfw{os.getpid()}lab"

    @staticmethod
    def remove_stale():
        """Namespaces left by an earlier run of this test that was killed (its pid is gone)."""
        for line in run(["ip", "netns", "list"]).stdout.splitlines():
            m = NS_PATTERN.match(line.split()[0]) if line.strip() else None
            if m and not os.path.exists(f"/proc/{m.group(1)}"):
                TwoHosts.delete(line.split()[0])

    @staticmethod
    def delete(name):
        pids = run(["ip", "netns", "pids", name], check=False).stdout.split()
        for sig, wait in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 5.0)):
            alive = [int(p) for p in pids if os.path.exists(f"/proc/{p}")]
            for pid in alive:
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            while alive and time.monotonic() < deadline:
                alive = [p for p in alive if os.path.exists(f"/proc/{p}") and not _zombie(p)]
                time.sleep(0.05)
        run(["ip", "netns", "delete", name], check=False)

    def create(self):
        self.remove_stale()
        for ns in (self.stage, self.lab):
            run(["ip", "netns", "add", ns])
            run(["ip", "-n", ns, "link", "set", "lo", "up"])
        run(["ip", "-n", self.stage, "link", "add", STAGE_LINK, "type", "veth", "peer", "name", LAB_LINK,
             "netns", self.lab])
        run(["ip", "-n", self.stage, "addr", "add", f"{STAGE_ADDRESS}/{PREFIX}", "dev", STAGE_LINK])
        # the allowed workstation first: the lab side's connections leave from it unless a probe binds another
        run(["ip", "-n", self.lab, "addr", "add", f"{ALLOWED_ADDRESS}/{PREFIX}", "dev", LAB_LINK])
        run(["ip", "-n", self.lab, "addr", "add", f"{STRANGER_ADDRESS}/{PREFIX}", "dev", LAB_LINK])
        for ns, link in ((self.stage, STAGE_LINK), (self.lab, LAB_LINK)):
            run(["ip", "-n", ns, "link", "set", link, "up"])

    def destroy(self):
        for ns in (self.stage, self.lab):
            self.delete(ns)

    def names_left(self):
        return [line.split()[0] for line in run(["ip", "netns", "list"]).stdout.splitlines()
                if line.strip() and line.split()[0] in (self.stage, self.lab)]

    def in_stage(self, cmd):
        return ["ip", "netns", "exec", self.stage] + cmd

    def in_lab(self, cmd):
        return ["ip", "netns", "exec", self.lab] + cmd


def say(text):
    print(text, file=sys.stderr, flush=True)


def _zombie(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except (FileNotFoundError, IndexError):
        return True


def ros_env(own_address, home):
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_HOSTNAME", "ROS_IP", "ROS_MASTER_URI")}
    env.update(ROS_MASTER_URI=MASTER_URI, ROS_IP=own_address, ROS_HOME=home, ROS_LOG_DIR=os.path.join(home, "log"))
    return env


@unittest.skipUnless(os.geteuid() == 0 and shutil.which("nft", path=os.environ.get("PATH", "") + ":/usr/sbin"),
                     "needs root and nft (network namespaces, firewall rules in them)")
class FirewallTwoHosts(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.home = tempfile.mkdtemp(prefix="firewall_two_hosts_")
        cls.host_ruleset = run(["nft", "list", "ruleset"]).stdout   # this machine's: must be the same at the end
        cls.hosts = TwoHosts()
        cls.launch = None
        # ctest's timeout or a Ctrl-C elsewhere: the namespaces go with the test (a SIGKILL leaves them to the
        # next run's remove_stale)
        signal.signal(signal.SIGTERM, lambda *_: (cls.cleanup(), os._exit(1)))
        try:
            cls.hosts.create()
            cls.log_path = os.path.join(cls.home, "roslaunch.log")
            cls.log = open(cls.log_path, "w")
            cls.launch = subprocess.Popen(
                cls.hosts.in_stage(LINE_BUFFERED + ["roslaunch", "xystage_bringup", "stage.launch",
                                                    "pacing:=lockstep"]),
                stdout=cls.log, stderr=subprocess.STDOUT, env=ros_env(STAGE_ADDRESS, cls.home),
                start_new_session=True)
            deadline = time.monotonic() + STACK_TIMEOUT
            while True:
                status = cls.client(["status", "--timeout", "5"], check=False)
                if status.returncode == 0:
                    break
                if time.monotonic() > deadline or cls.launch.poll() is not None:
                    raise AssertionError(f"the stack did not answer stage_client status within {STACK_TIMEOUT:.0f} s:"
                                         f" {status.stdout}{status.stderr}\n{cls.roslaunch_log()[-3000:]}")
                time.sleep(1.0)
            cls.targets = cls.lab_python({"lookup": ALLOWED_ADDRESS})
        except BaseException:
            cls.cleanup()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.cleanup()

    @classmethod
    def cleanup(cls):
        if cls.launch is not None and cls.launch.poll() is None:
            os.killpg(cls.launch.pid, signal.SIGINT)
            try:
                cls.launch.wait(20.0)
            except subprocess.TimeoutExpired:
                os.killpg(cls.launch.pid, signal.SIGKILL)
                cls.launch.wait()
        cls.hosts.destroy()
        if getattr(cls, "log", None) is not None:
            cls.log.close()

    @classmethod
    def roslaunch_log(cls):
        with open(cls.log_path) as f:
            return f.read()

    @classmethod
    def client(cls, args, check=True, timeout=60.0):
        """stage_client on the allowed workstation."""
        return run(cls.hosts.in_lab(["rosrun", "xystage_bringup", "stage_client"] + args), timeout=timeout,
                   check=check, env=ros_env(ALLOWED_ADDRESS, cls.home))

    @classmethod
    def lab_python(cls, request):
        out = run(cls.hosts.in_lab([sys.executable, os.path.abspath(__file__), "--probe", json.dumps(request)]),
                  timeout=60.0).stdout
        return json.loads(out.strip().splitlines()[-1])

    @classmethod
    def stage_run(cls, cmd, check=True):
        return run(cls.hosts.in_stage(cmd), check=check, env=ros_env(STAGE_ADDRESS, cls.home))

    def firewall(self, *args, check=True):
        done = self.stage_run(["rosrun", "xystage_bringup", "stage_firewall"] + list(args), check=check)
        say(f"stage_firewall {' '.join(args)}:\n  " + done.stdout.strip().replace("\n", "\n  "))
        return done

    def stranger(self, **targets):
        found = self.lab_python(dict(source=STRANGER_ADDRESS, **targets))
        for name, (verdict, detail) in sorted(found.items()):
            say(f"stranger {STRANGER_ADDRESS}, {name}: {verdict} ({str(detail)[:120]})")
        return found

    def manager_pid(self):
        verdict, reply = self.lab_python({"source": ALLOWED_ADDRESS,
                                          "node": self.targets["uris"]["/xystage/manager"]})["node getPid"]
        return reply[2] if verdict == "reached" else None

    def network_line(self):
        out = self.client(["status", "--timeout", "5"]).stdout
        lines = [line for line in out.splitlines() if line.startswith("network: ")]
        self.assertEqual(len(lines), 1, out)
        say("stage_client status (workstation): " + lines[0])
        return lines[0]

    def test_1_without_the_firewall_every_door_is_open(self):
        manager = self.targets["uris"]["/xystage/manager"]
        port = manager.rstrip("/").rpartition(":")[2]
        open_line = (f"XML-RPC of /xystage/manager on 0.0.0.0:{port}")
        door = f"no xystage firewall table: any host on {STAGE_LINK} ({STAGE_ADDRESS}/{PREFIX}) can stop the stage"
        # the start-up WARN and the diagnostics, as stage_client status prints them
        log = self.roslaunch_log()
        self.assertRegex(log, r"WARN.*" + re.escape(open_line) + r".*" + re.escape(door), log[-3000:])
        line = self.network_line()
        self.assertIn(open_line, line)
        self.assertIn(door, line)
        # stage_firewall status names each open port with its process
        status = self.firewall("status").stdout
        reach = f"any host on {STAGE_LINK} ({STAGE_ADDRESS}/{PREFIX}) (no xystage firewall table)"
        self.assertRegex(status, r"XML-RPC of /xystage/manager \(nodelet pid \d+\) on 0\.0\.0\.0:%s: %s"
                         % (port, re.escape(reach)), status)
        self.assertRegex(status, r"ROS master \(rosmaster pid \d+\) on 0\.0\.0\.0:11311: " + re.escape(reach), status)
        self.assertIn("no table inet xystage", status)
        # the stranger reaches everything, and shutdown really ends a node
        victim = self.targets["uris"]["/xystage/robot_state_publisher"]
        found = self.stranger(node=manager, shutdown=victim, tcpros=self.targets["tcpros"])
        for name in ("master getPid", "node getPid", "node shutdown", "TCPROS subscribe"):
            self.assertEqual(found[name][0], "reached", f"{name}: {found[name]}")
        self.assertEqual(found["node getPid"][1][2], self.targets["pids"]["/xystage/manager"])
        self.assertEqual(found["TCPROS subscribe"][1]["type"], "xystage_msgs/StageState")
        victim_pid = self.targets["pids"]["/xystage/robot_state_publisher"]
        deadline = time.monotonic() + 15.0
        while os.path.exists(f"/proc/{victim_pid}") and not _zombie(victim_pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        self.assertTrue(_zombie(victim_pid), "robot_state_publisher still runs after the stranger's shutdown")

    def test_2_with_the_firewall_only_the_allowed_host_gets_in(self):
        # a lab's own table, which apply and remove must leave alone; and an ssh server on the kept port
        run(self.hosts.in_stage(["nft", "add table inet lab; add chain inet lab input "
                                 "{ type filter hook input priority 10; policy accept; }; "
                                 "add rule inet lab input tcp dport 9 counter accept"]))
        ssh = subprocess.Popen(self.hosts.in_stage([sys.executable, "-c", "import socket,time; s=socket.socket(); "
                                                    f"s.bind(('0.0.0.0', {SSH_PORT})); s.listen(5); time.sleep(120)"]))
        try:
            before = run(self.hosts.in_stage(["nft", "list", "ruleset"])).stdout
            type(self).before_apply = before
            self.firewall("apply", "--allow", ALLOWED_ADDRESS)
            first = run(self.hosts.in_stage(["nft", "list", "table", "inet", "xystage"])).stdout
            self.firewall("apply", "--allow", ALLOWED_ADDRESS)
            after = run(self.hosts.in_stage(["nft", "list", "ruleset"])).stdout
            self.assertEqual(run(self.hosts.in_stage(["nft", "list", "table", "inet", "xystage"])).stdout, first,
                             "apply twice changed the rules")
            self.assertEqual(after.replace(first, ""), before, "apply changed another table")

            # the allowed workstation: status and a step goal over the veth; the door is closed now
            line = self.network_line()
            self.assertIn("xystage firewall table in force", line)
            self.assertNotIn("can stop the stage", line)
            step = self.client(["step", "--axes", "xy", "--target-um", "20.5", "20.5"], check=False)
            self.assertEqual(step.returncode, 0, step.stdout + step.stderr)
            self.assertIn("SUCCEEDED", step.stdout)
            status = self.firewall("status").stdout
            self.assertRegex(status, r"XML-RPC of /xystage/manager \(nodelet pid \d+\) on 0\.0\.0\.0:\d+: this machine"
                             r" and %s/32 \(xystage firewall table\)" % re.escape(ALLOWED_ADDRESS), status)

            # the stranger, while a sine runs: nothing of the stack, the kept port yes
            pid = self.manager_pid()
            self.assertEqual(pid, self.targets["pids"]["/xystage/manager"])
            sine = subprocess.Popen(self.hosts.in_lab(["rosrun", "xystage_bringup", "stage_client", "sine",
                                                       "--amplitude-um", "2.5", "--frequency", "2", "--cycles", "12"]),
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                    env=ros_env(ALLOWED_ADDRESS, self.home))
            time.sleep(1.0)
            manager = self.targets["uris"]["/xystage/manager"]
            found = self.stranger(node=manager, shutdown=manager, tcpros=self.targets["tcpros"], port=SSH_PORT)
            for name in ("master getPid", "node getPid", "node shutdown", "TCPROS subscribe"):
                self.assertEqual(found[name][0], "failed", f"{name}: {found[name]}")
                self.assertIn("timed out", found[name][1], f"{name}: dropped, so the connection times out")
            self.assertEqual(found[f"port {SSH_PORT}"][0], "reached", found[f"port {SSH_PORT}"])
            out, _ = sine.communicate(timeout=90.0)
            self.assertEqual(sine.returncode, 0, out)
            self.assertIn("SUCCEEDED", out)
            self.assertEqual(self.manager_pid(), pid, "the manager is not the same process after the stranger's try")
        finally:
            ssh.kill()
            ssh.wait()

    def test_3_one_machine_no_host_allowed(self):
        self.firewall("apply")
        # the workstation is out as well now; the stage computer itself still reaches its stack (loopback)
        found = self.lab_python({"source": ALLOWED_ADDRESS})["master getPid"]
        say(f"workstation {ALLOWED_ADDRESS}, master getPid: {found}")
        self.assertEqual(found[0], "failed", found)
        local = self.stage_run(["rosrun", "xystage_bringup", "stage_client", "status", "--timeout", "5"], check=False)
        self.assertEqual(local.returncode, 0, local.stdout + local.stderr)
        self.assertIn("xystage firewall table in force", local.stdout)
        self.assertIn("this machine only (the xystage firewall table allows no other host)",
                      self.firewall("status").stdout)
        # a driver started now (its own master, so the running stack is not touched) does not warn
        second_launch = LINE_BUFFERED + ["roslaunch", "-p", str(SECOND_MASTER_PORT), "xystage_bringup",
                                         "driver.launch", "ns:=second"]
        second = subprocess.Popen(self.hosts.in_stage(second_launch),
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
                                  env=dict(ros_env(STAGE_ADDRESS, self.home),
                                           ROS_MASTER_URI=f"http://{STAGE_ADDRESS}:{SECOND_MASTER_PORT}"))
        lines = []
        reader = threading.Thread(target=lambda: lines.extend(second.stdout), daemon=True)
        reader.start()
        deadline = time.monotonic() + STACK_TIMEOUT
        try:
            while not any("xystage firewall table in force" in line for line in lines):
                self.assertLess(time.monotonic(), deadline, "no start-up line from the second driver:\n" +
                                "".join(lines)[-3000:])
                self.assertIsNone(second.poll(), "".join(lines)[-3000:])
                time.sleep(0.1)
        finally:
            os.killpg(second.pid, signal.SIGINT)
            second.wait(20.0)
        start_up = [line for line in lines if "XML-RPC of /second/manager" in line]
        say("second driver at start-up: " + "".join(start_up).strip())
        self.assertRegex(start_up[0], r"INFO.*XML-RPC of /second/manager on 0\.0\.0\.0:\d+.*xystage firewall table "
                                      r"in force")
        self.assertFalse(any("can stop the stage" in line for line in lines), "".join(start_up))

    def test_4_remove_restores_the_previous_rules(self):
        self.assertIn("removed table inet xystage", self.firewall("remove").stdout)
        self.assertEqual(run(self.hosts.in_stage(["nft", "list", "ruleset"])).stdout, self.before_apply)
        self.assertIn("nothing to remove", self.firewall("remove").stdout)
        self.assertEqual(self.stranger()["master getPid"][0], "reached")

    def test_5_nothing_is_left_behind(self):
        type(self).cleanup()
        self.assertEqual(self.hosts.names_left(), [], "network namespaces left")
        self.assertEqual(run(["nft", "list", "ruleset"]).stdout, self.host_ruleset, "this machine's rules changed")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--probe":
        request = json.loads(sys.argv[2])
        print(json.dumps(lookup(request["lookup"]) if "lookup" in request else probe(request)))
        sys.exit(0)
    if "--text" in sys.argv:
        unittest.main(argv=[sys.argv[0]], verbosity=2)
    else:
        import rosunit
        rosunit.unitrun("xystage_bringup", "firewall_two_hosts", FirewallTwoHosts)
