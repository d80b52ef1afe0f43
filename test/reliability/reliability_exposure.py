#!/usr/bin/python3
"""rostest (issue 11 item 4): docs/security.md cannot go stale. Its "exposure" table (node, socket, bind
address) must equal the listening TCP sockets that `ss -ltnp` shows for the stack's processes (matched by pid
through each node's XML-RPC getPid), and its "commands" table must match what the running stack offers:
every interface marked present is there, every one marked absent (inject_fault) is not."""
import os
import re
import subprocess
import sys
import time
import unittest
import xmlrpc.client

import rosgraph
import rospkg
import rospy
import rostest

import stage_testing as st

STACK_NODES = ["/xystage/manager", "/xystage/driver", "/xystage/controller", "/xystage/model",
               "/xystage/robot_state_publisher", "/xystage/viz"]


def doc_path():
    # test/ is linked into xystage_bringup; the doc sits beside test/ in the repository
    here = os.path.realpath(os.path.dirname(os.path.abspath(__file__)))
    return os.path.join(here, "..", "..", "docs", "security.md")


def doc_table(tag):
    """Rows (lists of cell strings, backticks stripped) between <!-- tag:begin --> and <!-- tag:end -->."""
    with open(doc_path()) as f:
        text = f.read()
    m = re.search(r"<!-- %s:begin.*?-->(.*?)<!-- %s:end -->" % (tag, tag), text, re.S)
    if not m:
        raise AssertionError(f"docs/security.md has no '{tag}' table")
    rows = []
    for line in m.group(1).splitlines():
        line = line.strip()
        if not line.startswith("|") or set(line) <= set("|- "):
            continue
        rows.append([c.strip().strip("`") for c in line.strip("|").split("|")])
    return rows[1:]  # without the header


def normalise(address):
    return {"*": "0.0.0.0", "[::]": "::", "[::1]": "::1"}.get(address, address.strip("[]"))


def listening_sockets():
    """{pid: [(bind address, port)]} of every listening TCP socket `ss -ltnp` can attribute."""
    out = subprocess.run(["ss", "-ltnpH"], check=True, capture_output=True, text=True).stdout
    sockets = {}
    for line in out.splitlines():
        fields = line.split()
        if len(fields) < 6:
            continue
        address, _, port = fields[3].rpartition(":")
        for pid in re.findall(r"pid=(\d+)", line):
            sockets.setdefault(int(pid), []).append((normalise(address), int(port)))
    return sockets


class Exposure(unittest.TestCase):
    def test_listening_sockets_are_the_ones_docs_security_lists(self):
        st.trajectory_client(timeout=60.0)  # the whole stack is up
        master = rosgraph.Master(rospy.get_name())
        st.wait_for(lambda: all(self._uri(master, n) for n in STACK_NODES), 60.0, "every node of the stack")
        measured = set()
        sockets = listening_sockets()
        for node in STACK_NODES:
            uri = self._uri(master, node)
            code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
            self.assertEqual(code, 1)
            xmlrpc_port = int(uri.rstrip("/").rpartition(":")[2])
            for address, port in sockets.get(pid, []):
                measured.add((node, "XML-RPC" if port == xmlrpc_port else "TCPROS", address))
        rows = doc_table("exposure")
        documented = {(r[0], r[1], r[2]) for r in rows if r[0] in STACK_NODES}
        for optional in {r[0] for r in rows} - set(STACK_NODES):   # the live view: off by default
            self.assertIsNone(self._uri(master, optional), f"{optional} runs in the default bring-up")
        rospy.loginfo("measured sockets: %s", sorted(measured))
        self.assertEqual(measured - documented, set(), "listening but not in docs/security.md")
        self.assertEqual(documented - measured, set(), "in docs/security.md but not listening")

    def test_commanding_interfaces_are_the_ones_docs_security_lists(self):
        st.trajectory_client(timeout=60.0)
        publishers, subscribers, services = rosgraph.Master(rospy.get_name()).getSystemState()
        offered = {("service", name) for name, _ in services}
        offered |= {("topic", name) for name, _ in subscribers}
        offered |= {("action", name[:-len("/goal")]) for name, _ in subscribers if name.endswith("/goal")}
        rows = doc_table("commands")
        self.assertGreater(len(rows), 5)
        for name, kind, _, default in (r[:4] for r in rows):
            present = not default.startswith("absent")
            self.assertEqual((kind, name) in offered, present,
                             f"docs/security.md says {kind} {name} is '{default}' in the default bring-up")

    @staticmethod
    def _uri(master, node):
        try:
            return master.lookupNode(node)
        except rosgraph.MasterError:
            return None


if __name__ == "__main__":
    rospy.init_node("reliability_exposure", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_exposure", Exposure, sys.argv)
