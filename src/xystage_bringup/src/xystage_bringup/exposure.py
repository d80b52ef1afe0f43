"""Who can reach the stack: its processes' listening TCP sockets (`ss -ltnp`), named by ROS node through the
master's getPid, set against this machine's non-loopback interfaces (`ip -j addr`) and the xystage firewall
table's rules (firewall.Rules). Also the driver's own account of it, read from its diagnostics."""
import ipaddress
import json
import re
import subprocess
import time
import xmlrpc.client
from urllib.parse import urlparse

SS_TIMEOUT = 5.0            # s for ss / ip
MASTER_TIMEOUT = 2.0        # s for each XML-RPC call to the master or a node
EXPOSURE_KEY = "network exposure"  # the key of the driver's diagnostics (network_exposure.h)


class Socket:
    """One listening TCP socket: bind address (ipaddress, or None for ss's `*`, every v4 and v6 address),
    port, and the processes holding it as (name, pid)."""

    def __init__(self, address, port, processes):
        self.address = address
        self.port = port
        self.processes = processes

    @property
    def bound_text(self):
        if self.address is None:
            return f"*:{self.port}"
        return f"[{self.address}]:{self.port}" if self.address.version == 6 else f"{self.address}:{self.port}"

    def loopback_only(self):
        return self.address is not None and self.address.is_loopback

    def reached_through(self, interfaces):
        """The (interface, address) pairs a remote host can reach this socket through."""
        if self.loopback_only():
            return []
        if self.address is None:
            return interfaces
        if self.address.is_unspecified:
            return [(name, a) for name, a in interfaces if a.version == self.address.version]
        return [(name, a) for name, a in interfaces if a.ip == self.address]


def parse_ss(text):
    """Sockets of `ss -ltnpH` output."""
    sockets = []
    for line in text.splitlines():
        fields = line.split()
        if len(fields) < 5:
            continue
        address, _, port = fields[3].rpartition(":")
        address = address.strip("[]").split("%")[0]
        processes = [(name, int(pid)) for name, pid in re.findall(r'\("([^"]*)",pid=(\d+)', line)]
        sockets.append(Socket(None if address == "*" else ipaddress.ip_address(address), int(port), processes))
    return sockets


def listening_sockets():
    out = subprocess.run(["ss", "-ltnpH"], check=True, capture_output=True, text=True, timeout=SS_TIMEOUT).stdout
    return parse_ss(out)


def parse_ip_addr(text):
    """(interface name, ipaddress interface) of every address on an up, non-loopback interface in
    `ip -j addr` output."""
    found = []
    for link in json.loads(text):
        flags = link.get("flags", [])
        if "LOOPBACK" in flags or "UP" not in flags:
            continue
        for info in link.get("addr_info", []):
            if info.get("family") in ("inet", "inet6"):
                found.append((link["ifname"], ipaddress.ip_interface(f"{info['local']}/{info['prefixlen']}")))
    return found


def non_loopback_interfaces():
    out = subprocess.run(["ip", "-j", "addr"], check=True, capture_output=True, text=True,
                         timeout=SS_TIMEOUT).stdout
    return parse_ip_addr(out)


def describe_interfaces(pairs):
    """'veth0 (192.0.2.1/24), eth0 (10.1.2.3/24)': the format of the driver's line."""
    by_name = {}
    for name, address in pairs:
        by_name.setdefault(name, []).append(str(address))
    return ", ".join(f"{name} ({', '.join(addresses)})" for name, addresses in by_name.items())


class StackProcesses:
    """pid -> (ROS node names, XML-RPC port) of the nodes the master lists, and the master's own port."""

    def __init__(self, master_uri):
        self.master_uri = master_uri
        self.master_port = urlparse(master_uri).port
        self.nodes = {}   # pid -> [(node, xmlrpc port)]
        self.error = None
        try:
            master = xmlrpc.client.ServerProxy(master_uri, transport=_TimeoutTransport())
            _, _, state = master.getSystemState("/stage_firewall")
            names = sorted({n for group in state for _, nodes in group for n in nodes})
            for name in names:
                code, _, uri = master.lookupNode("/stage_firewall", name)
                if code != 1:
                    continue
                try:
                    code, _, pid = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport()).getPid(
                        "/stage_firewall")
                except OSError:
                    continue  # listed but gone
                if code == 1:
                    self.nodes.setdefault(pid, []).append((name, urlparse(uri).port))
        except (OSError, xmlrpc.client.Error) as error:
            self.error = f"no ROS master at {master_uri} ({error}): sockets are not named by node"

    def label(self, sock):
        """'XML-RPC of /xystage/manager', 'TCPROS of ...', 'ROS master' or '' (not the stack's)."""
        for _, pid in sock.processes:
            nodes = self.nodes.get(pid)
            if nodes:
                names = ", ".join(n for n, _ in nodes)
                kind = "XML-RPC" if any(port == sock.port for _, port in nodes) else "TCPROS"
                return f"{kind} of {names}"
        if sock.port == self.master_port and any(name.startswith("rosmaster") for name, _ in sock.processes):
            return "ROS master"
        return ""


def who_can_reach(sock, interfaces, rules):
    """Who can open a connection to `sock`, in words. `rules` is a firewall.Rules or None (no table)."""
    if sock.loopback_only():
        return "this machine only (bound to loopback)"
    reached = sock.reached_through(interfaces)
    if not reached:
        return "this machine only (no up non-loopback interface carries its address)"
    where = describe_interfaces(reached)
    if rules is None:
        return f"any host on {where} (no xystage firewall table)"
    if sock.port in rules.ports:
        return f"any host on {where} (kept port of the xystage firewall table)"
    if not rules.allowed:
        return "this machine only (the xystage firewall table allows no other host)"
    return f"this machine and {', '.join(str(n) for n in rules.allowed)} (xystage firewall table)"


def status_lines(sockets, interfaces, rules, processes):
    """The report of `stage_firewall status`: the stack's sockets first, then the machine's other ones."""
    lines = []
    stack = [(processes.label(s), s) for s in sockets if processes.label(s)]
    others = [s for s in sockets if not processes.label(s)]
    lines.append("listening sockets of the ROS stack (master at %s):" % processes.master_uri)
    if processes.error:
        lines.append("  " + processes.error)
    # by node, its XML-RPC first ("TCPROS of /n" < "XML-RPC of /n" otherwise)
    for label, sock in sorted(stack, key=lambda p: (p[0].partition(" of ")[2], not p[0].startswith("XML"), p[1].port)):
        owner = ", ".join(f"{n} pid {p}" for n, p in sock.processes)
        lines.append(f"  {label} ({owner}) on {sock.bound_text}: {who_can_reach(sock, interfaces, rules)}")
    if not stack:
        lines.append("  none found")
    lines.append("other listening sockets:")
    for sock in sorted(others, key=lambda s: s.port):
        owner = ", ".join(f"{n} pid {p}" for n, p in sock.processes) or "process not visible"
        lines.append(f"  {owner} on {sock.bound_text}: {who_can_reach(sock, interfaces, rules)}")
    return lines


def driver_line(ns, timeout):
    """The driver's own line on who can reach its process (its latched <ns>/driver/network_exposure, the same
    text as the EXPOSURE_KEY value of its "sample loop" diagnostics), or a line saying it did not arrive within
    `timeout` wall s. Needs rospy initialised."""
    import rospy
    from std_msgs.msg import String
    topic = f"/{ns.strip('/')}/driver/network_exposure"
    found = []
    sub = rospy.Subscriber(topic, String, lambda msg: found.append(msg.data), queue_size=1)
    deadline = time.monotonic() + timeout
    try:
        while not found and time.monotonic() < deadline:
            time.sleep(0.005)
    finally:
        sub.unregister()
    return f"network: {found[0]}" if found else \
        f"network: nothing on {topic} within {timeout:g} s (stage_firewall status tells from this machine)"


class _TimeoutTransport(xmlrpc.client.Transport):
    def make_connection(self, host):
        connection = super().make_connection(host)
        connection.timeout = MASTER_TIMEOUT
        return connection
