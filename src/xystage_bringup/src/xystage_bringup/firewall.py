"""The stack's host firewall: one nftables table of its own, `inet xystage`, that drops inbound TCP except from
loopback, from connections already established, from the allowed hosts and on the kept ports (ssh's).

ROS 1 cannot bind its XML-RPC servers to loopback, and its node ports are ephemeral, so the table filters by
source rather than by port: every master, XML-RPC and TCPROS port is closed to the hosts not allowed, whatever
port the kernel gave it. The table is the only thing apply and remove touch: other tables (the lab's own rules)
stay as they are, and remove deletes the table and nothing else. Apply replaces the table in one nft
transaction, so applying twice leaves the same rules and there is no moment without them."""
import ipaddress
import json
import os
import shutil
import socket
import subprocess

FAMILY = "inet"
TABLE = "xystage"
CHAIN = "input"
SSH_PORT = 22
NFT_TIMEOUT = 10.0  # s for one nft command (it talks to the kernel only)


class FirewallError(RuntimeError):
    """Why the firewall cannot be read or changed, worded for the person at the terminal."""


def nft_path():
    """The nft binary; also found in /usr/sbin for a user whose PATH lacks it."""
    found = shutil.which("nft") or shutil.which("nft", path="/usr/sbin:/sbin")
    if not found:
        raise FirewallError("nftables is not installed (no `nft` command): sudo apt-get install nftables")
    return found


def require_root(action):
    if os.geteuid() != 0:
        raise FirewallError(f"{action} changes the kernel's firewall and needs root: run it from a root shell "
                            f"with the workspace sourced (sudo -i; source <workspace>/devel/setup.bash)")


def _nft(args, script=None):
    try:
        done = subprocess.run([nft_path()] + args, input=script, capture_output=True, text=True,
                              timeout=NFT_TIMEOUT)
    except subprocess.TimeoutExpired as error:
        raise FirewallError(f"nft {' '.join(args)} did not finish within {NFT_TIMEOUT:g} s") from error
    if done.returncode != 0:
        raise FirewallError(f"nft {' '.join(args)} failed: {done.stderr.strip() or done.stdout.strip()}")
    return done.stdout


def parse_allowed(values, resolve=socket.getaddrinfo):
    """--allow values (an address, a CIDR network or a host name) as ipaddress networks. A name is resolved
    now, to every address it has; the rules then hold addresses, so apply again after a renumbering."""
    networks = []
    for value in values:
        try:
            networks.append(ipaddress.ip_network(value, strict=True))
            continue
        except ValueError as error:
            if "/" in value:
                raise FirewallError(f"--allow {value}: not a network ({error})") from error
        try:
            infos = resolve(value, None, proto=socket.IPPROTO_TCP)
        except (socket.gaierror, UnicodeError) as error:
            raise FirewallError(f"--allow {value}: neither an address nor a host name that resolves "
                                f"({error})") from error
        for address in sorted({info[4][0].split("%")[0] for info in infos}):
            networks.append(ipaddress.ip_network(address))
    return sorted(set(networks), key=lambda n: (n.version, n))


def kept_ports(values):
    """The ports that stay open to every host: ssh's and those given (1..65535)."""
    ports = {SSH_PORT}
    for value in values:
        if not 1 <= value <= 65535:
            raise FirewallError(f"--keep-port {value}: a TCP port is 1..65535")
        ports.add(value)
    return sorted(ports)


def ruleset(allowed, ports):
    """The nft script that replaces table inet xystage by one that admits `allowed` (networks) and `ports`."""
    v4 = ", ".join(str(n) for n in allowed if n.version == 4)
    v6 = ", ".join(str(n) for n in allowed if n.version == 6)

    def elements(text):
        return f" elements = {{ {text} }};" if text else ""
    return "\n".join([
        # declaring the table first makes the delete valid when it does not exist yet: one transaction
        f"table {FAMILY} {TABLE} {{}}",
        f"delete table {FAMILY} {TABLE}",
        f"table {FAMILY} {TABLE} {{",
        f"  set allowed_ipv4 {{ type ipv4_addr; flags interval;{elements(v4)} }}",
        f"  set allowed_ipv6 {{ type ipv6_addr; flags interval;{elements(v6)} }}",
        f"  set kept_ports {{ type inet_service;{elements(', '.join(str(p) for p in ports))} }}",
        f"  chain {CHAIN} {{",
        "    type filter hook input priority filter; policy accept;",
        "    iif lo accept",
        "    ct state established,related accept",
        "    ip saddr @allowed_ipv4 accept",
        "    ip6 saddr @allowed_ipv6 accept",
        "    tcp dport @kept_ports accept",
        "    meta l4proto tcp drop",
        "  }",
        "}",
        ""])


def apply(allowed, ports):
    require_root("apply")
    _nft(["-f", "-"], ruleset(allowed, ports))


def remove():
    """Delete the table (only it); False when there was none."""
    require_root("remove")
    if rules_in_force() is None:
        return False
    _nft(["delete", "table", FAMILY, TABLE])
    return True


class Rules:
    """What table inet xystage admits, read back from the kernel."""

    def __init__(self, allowed, ports):
        self.allowed = allowed  # ipaddress networks
        self.ports = ports      # kept TCP ports

    def admits(self, port, source):
        """Does a new connection from `source` (an ipaddress address) to `port` pass?"""
        return port in self.ports or any(source in n for n in self.allowed if n.version == source.version)


def _set_elements(entry):
    for element in entry.get("elem", []):
        if isinstance(element, dict) and "prefix" in element:
            yield f"{element['prefix']['addr']}/{element['prefix']['len']}"
        elif isinstance(element, dict) and "range" in element:
            low, high = element["range"]
            yield from (str(n) for n in ipaddress.summarize_address_range(ipaddress.ip_address(low),
                                                                          ipaddress.ip_address(high)))
        else:
            yield str(element)


def rules_in_force():
    """Rules of table inet xystage, or None when it is absent. Raises FirewallError when it cannot be read."""
    if os.geteuid() != 0:
        raise FirewallError("reading the firewall's rules needs root (run status from a root shell)")
    tables = json.loads(_nft(["-j", "list", "tables"]))["nftables"]
    if not any(t.get("table", {}).get("family") == FAMILY and t["table"].get("name") == TABLE for t in tables):
        return None
    allowed, ports = [], []
    for item in json.loads(_nft(["-j", "list", "table", FAMILY, TABLE]))["nftables"]:
        entry = item.get("set")
        if not entry:
            continue
        values = list(_set_elements(entry))
        if entry["name"] in ("allowed_ipv4", "allowed_ipv6"):
            allowed += [ipaddress.ip_network(v) for v in values]
        elif entry["name"] == "kept_ports":
            ports += [int(v) for v in values]
    return Rules(sorted(allowed, key=lambda n: (n.version, n)), sorted(ports))


def other_tables():
    """`family name` of every nftables table that is not ours (they filter too; status names them)."""
    tables = json.loads(_nft(["-j", "list", "tables"]))["nftables"]
    return [f"{t['table']['family']} {t['table']['name']}" for t in tables
            if "table" in t and (t["table"]["family"], t["table"]["name"]) != (FAMILY, TABLE)]
