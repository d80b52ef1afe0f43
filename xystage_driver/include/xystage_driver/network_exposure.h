// NetworkExposureCheck: can a host on the network reach this process's ports? It lists the process's
// listening TCP sockets (a sock_diag netlink dump of the listening sockets, as `ss -lt` makes, matched to
// /proc/self/fd by socket inode; /proc/net/tcp would walk every connection's hash bucket), the addresses of
// the up, non-loopback interfaces (getifaddrs), and whether the chain `inet xystage input` that
// stage_firewall installs is present in this network namespace (one nf_tables netlink query, no subprocess).
// The result is one line for a log WARN and the driver's diagnostics, e.g.
//   "XML-RPC of /xystage/manager on 0.0.0.0:41234, no xystage firewall table: any host on eth0
//    (10.1.2.3/24) can stop the stage; see docs/security.md".
// ROS-free: the caller names the process and its XML-RPC and TCPROS ports. Not real-time safe (reads /proc,
// allocates; about 0.3 ms): run it at start-up and from the diagnostics timer, never from the loop.
#ifndef XYSTAGE_DRIVER_NETWORK_EXPOSURE_H
#define XYSTAGE_DRIVER_NETWORK_EXPOSURE_H

#include <set>
#include <string>
#include <utility>
#include <vector>

namespace xystage_driver {

/// A listening TCP socket: its bind address as text ("0.0.0.0", "127.0.0.1", "::"), port and inode.
struct ListeningSocket {
  std::string address;
  int port = 0;
  unsigned long inode = 0;
  bool ipv6 = false;
  bool loopback = false;     ///< bound to 127.0.0.0/8 or ::1
  bool unspecified = false;  ///< bound to 0.0.0.0 or ::
};

/// An address of an up, non-loopback interface, "eth0" and "10.1.2.3/24".
struct InterfaceAddress {
  std::string interface;
  std::string address;  ///< without the prefix
  int prefix = 0;
  bool ipv6 = false;
};

enum class FirewallTable { kPresent, kAbsent, kUnknown };

struct FirewallState {
  FirewallTable table = FirewallTable::kUnknown;
  std::string why_unknown;  ///< e.g. "reading nftables needs CAP_NET_ADMIN"
};

struct NetworkExposure {
  bool exposed = false;  ///< some port of the process is reachable from another host (or may be)
  std::string line;      ///< the account, one line
};

/// A socket bound to `address` (4 bytes of an in_addr, or 16 of an in6_addr when ipv6), network byte order.
ListeningSocket boundSocket(bool ipv6, const void* address, int port, unsigned long inode);

/// Every listening TCP socket of this network namespace (IPv4 and IPv6); `why` says what failed, if anything.
std::vector<ListeningSocket> listeningTcpSockets(std::string* why);

/// The socket inodes open in /proc/self/fd.
std::set<unsigned long> socketInodesOfThisProcess();

/// The listening TCP sockets of this process; `why` says what failed, if anything.
std::vector<ListeningSocket> listeningSocketsOfThisProcess(std::string* why);

/// The addresses of this network namespace's up, non-loopback interfaces.
std::vector<InterfaceAddress> nonLoopbackAddresses();

/// Whether chain `inet xystage input` exists in this network namespace (netlink, bounded by a 1 s timeout).
FirewallState xystageFirewallTable();

/// The decision, from what was found: exposed when a socket is bound to an address another host can reach
/// (unspecified, or a non-loopback address of an interface) and the firewall table is not present.
NetworkExposure describeExposure(const std::string& process, int xmlrpc_port, int tcpros_port,
                                 const std::vector<ListeningSocket>& sockets,
                                 const std::vector<InterfaceAddress>& interfaces, const FirewallState& firewall);

/// Runs the readers above for one process and describes what they found.
class NetworkExposureCheck {
 public:
  NetworkExposureCheck(std::string process, int xmlrpc_port, int tcpros_port)
      : process_(std::move(process)), xmlrpc_port_(xmlrpc_port), tcpros_port_(tcpros_port) {}

  // not real-time safe
  NetworkExposure check() const;

 private:
  std::string process_;
  int xmlrpc_port_;
  int tcpros_port_;
};

}  // namespace xystage_driver

#endif  // XYSTAGE_DRIVER_NETWORK_EXPOSURE_H
