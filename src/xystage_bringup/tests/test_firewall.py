#!/usr/bin/python3
"""Unit test of stage_firewall's pieces that need no root (tests/firewall.test): --allow and --keep-port
parsing and their refusals, the nft script, the refusals without root or nft, reading `ss` and `ip -j addr`,
and who can reach a socket. Applying the rules to a kernel is test/security/firewall_two_hosts.py's."""
import ipaddress
import json
import unittest
from unittest import mock

from xystage_bringup import exposure, firewall

SS_OUTPUT = """LISTEN 0 4096 0.0.0.0:11311 0.0.0.0:* users:(("rosmaster",pid=101,fd=6))
LISTEN 0 128 127.0.0.1:8090 0.0.0.0:* users:(("live_view",pid=102,fd=9))
LISTEN 0 128 [::]:22 [::]:* users:(("sshd",pid=1,fd=4))
LISTEN 0 128 *:5353 *:* users:(("a",pid=7,fd=3),("b",pid=8,fd=3))
LISTEN 0 10 127.0.0.53%lo:53 0.0.0.0:*
"""
IP_OUTPUT = json.dumps([
    {"ifname": "lo", "flags": ["LOOPBACK", "UP"], "addr_info": [{"family": "inet", "local": "127.0.0.1",
                                                                 "prefixlen": 8}]},
    {"ifname": "eth0", "flags": ["BROADCAST", "UP"], "addr_info": [
        {"family": "inet", "local": "192.0.2.1", "prefixlen": 24},
        {"family": "inet6", "local": "2001:db8::1", "prefixlen": 64}]},
    {"ifname": "eth1", "flags": ["BROADCAST"], "addr_info": [{"family": "inet", "local": "198.51.100.1",
                                                              "prefixlen": 24}]},
])


def fake_resolver(addresses):
    return lambda name, port, proto=0: [(None, None, None, None, (a, 0)) for a in addresses]


class AllowAndKeep(unittest.TestCase):
    def test_addresses_networks_and_names_become_networks(self):
        got = firewall.parse_allowed(["192.0.2.10", "192.0.2.0/28", "2001:db8::/32", "workstation.lab"],
                                     resolve=fake_resolver(["198.51.100.7", "2001:db8::7"]))
        self.assertEqual([str(n) for n in got], ["192.0.2.0/28", "192.0.2.10/32", "198.51.100.7/32",
                                                 "2001:db8::/32", "2001:db8::7/128"])

    def test_a_network_with_host_bits_is_refused_naming_it(self):
        with self.assertRaisesRegex(firewall.FirewallError, r"--allow 192\.0\.2\.5/24: not a network"):
            firewall.parse_allowed(["192.0.2.5/24"])

    def test_a_name_that_does_not_resolve_is_refused_naming_it(self):
        def fails(*_args, **_kw):
            raise firewall.socket.gaierror("Name or service not known")
        with self.assertRaisesRegex(firewall.FirewallError, "--allow nosuchhost: neither an address nor"):
            firewall.parse_allowed(["nosuchhost"], resolve=fails)

    def test_ssh_is_always_kept_and_bad_ports_are_refused(self):
        self.assertEqual(firewall.kept_ports([]), [22])
        self.assertEqual(firewall.kept_ports([8443, 22]), [22, 8443])
        with self.assertRaisesRegex(firewall.FirewallError, "--keep-port 70000: a TCP port is 1..65535"):
            firewall.kept_ports([70000])


class Ruleset(unittest.TestCase):
    def test_the_script_replaces_only_its_table_and_drops_tcp_after_the_accepts(self):
        script = firewall.ruleset([ipaddress.ip_network("192.0.2.10"), ipaddress.ip_network("2001:db8::/32")],
                                  [22, 8443])
        lines = [line.strip() for line in script.splitlines()]
        self.assertEqual(lines[:3], ["table inet xystage {}", "delete table inet xystage", "table inet xystage {"])
        self.assertTrue(all("inet xystage" in line for line in lines if line.startswith(("table", "delete"))))
        self.assertIn("elements = { 192.0.2.10/32 };", script)
        self.assertIn("elements = { 2001:db8::/32 };", script)
        self.assertIn("elements = { 22, 8443 };", script)
        order = [lines.index(rule) for rule in ("iif lo accept", "ct state established,related accept",
                                                 "ip saddr @allowed_ipv4 accept", "tcp dport @kept_ports accept",
                                                 "meta l4proto tcp drop")]
        self.assertEqual(order, sorted(order), "the drop must come after every accept")

    def test_no_allowed_host_gives_empty_sets(self):
        script = firewall.ruleset([], [22])
        self.assertIn("set allowed_ipv4 { type ipv4_addr; flags interval; }", script)


class Refusals(unittest.TestCase):
    def test_not_root_is_refused_before_anything_runs(self):
        with mock.patch("os.geteuid", return_value=1000), mock.patch("subprocess.run") as run:
            with self.assertRaisesRegex(firewall.FirewallError, "apply changes the kernel's firewall and needs root"):
                firewall.apply([], [22])
            with self.assertRaisesRegex(firewall.FirewallError, "needs root"):
                firewall.remove()
            run.assert_not_called()

    def test_missing_nft_names_the_package(self):
        with mock.patch("shutil.which", return_value=None):
            with self.assertRaisesRegex(firewall.FirewallError, "apt-get install nftables"):
                firewall.nft_path()


class Reach(unittest.TestCase):
    def setUp(self):
        self.sockets = {s.port: s for s in exposure.parse_ss(SS_OUTPUT)}
        self.interfaces = exposure.parse_ip_addr(IP_OUTPUT)

    def test_ss_lines_give_address_port_and_processes(self):
        self.assertEqual(self.sockets[11311].bound_text, "0.0.0.0:11311")
        self.assertEqual(self.sockets[11311].processes, [("rosmaster", 101)])
        self.assertTrue(self.sockets[8090].loopback_only())
        self.assertEqual(self.sockets[22].bound_text, "[::]:22")
        self.assertIsNone(self.sockets[5353].address)
        self.assertEqual(self.sockets[5353].processes, [("a", 7), ("b", 8)])
        self.assertTrue(self.sockets[53].loopback_only())   # the %lo scope is not part of the address

    def test_only_up_non_loopback_interfaces_count(self):
        self.assertEqual(exposure.describe_interfaces(self.interfaces), "eth0 (192.0.2.1/24, 2001:db8::1/64)")

    def test_who_can_reach_without_and_with_the_table(self):
        master = self.sockets[11311]
        self.assertEqual(exposure.who_can_reach(master, self.interfaces, None),
                         "any host on eth0 (192.0.2.1/24) (no xystage firewall table)")
        rules = firewall.Rules([ipaddress.ip_network("192.0.2.10")], [22])
        self.assertEqual(exposure.who_can_reach(master, self.interfaces, rules),
                         "this machine and 192.0.2.10/32 (xystage firewall table)")
        self.assertIn("kept port", exposure.who_can_reach(self.sockets[22], self.interfaces, rules))
        self.assertIn("allows no other host", exposure.who_can_reach(master, self.interfaces,
                                                                     firewall.Rules([], [22])))
        self.assertIn("bound to loopback", exposure.who_can_reach(self.sockets[8090], self.interfaces, None))
        self.assertIn("this machine only", exposure.who_can_reach(master, [], None))

    def test_rules_admit_the_allowed_hosts_and_the_kept_ports_only(self):
        rules = firewall.Rules([ipaddress.ip_network("192.0.2.0/28")], [22])
        self.assertTrue(rules.admits(11311, ipaddress.ip_address("192.0.2.10")))
        self.assertFalse(rules.admits(11311, ipaddress.ip_address("192.0.2.20")))
        self.assertTrue(rules.admits(22, ipaddress.ip_address("192.0.2.20")))
        self.assertFalse(rules.admits(11311, ipaddress.ip_address("2001:db8::1")))


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("xystage_bringup", "firewall", "__main__")
