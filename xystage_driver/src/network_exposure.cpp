// NetworkExposureCheck's readers (/proc, getifaddrs, nf_tables netlink) and its decision (network_exposure.h).
#include "xystage_driver/network_exposure.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <ifaddrs.h>
#include <linux/netfilter.h>
#include <linux/netfilter/nf_tables.h>
#include <linux/netfilter/nfnetlink.h>
#include <linux/netlink.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <sstream>

namespace xystage_driver {

namespace {

constexpr const char* kTcpListen = "0A";  // TCP_LISTEN in /proc/net/tcp's st column
constexpr const char* kFirewallTable = "xystage";
constexpr const char* kFirewallChain = "input";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// /proc/net/tcp prints each 32-bit word of the address as the host-order value of its network-order bytes.
bool parseAddress(const std::string& hex, bool ipv6, ListeningSocket* socket) {
  const std::size_t words = ipv6 ? 4 : 1;
  if (hex.size() != 8 * words) return false;
  std::array<std::uint32_t, 4> raw{};
  for (std::size_t i = 0; i < words; ++i) raw[i] = static_cast<std::uint32_t>(std::stoul(hex.substr(8 * i, 8), nullptr, 16));
  char text[INET6_ADDRSTRLEN] = {};
  if (ipv6) {
    in6_addr a{};
    std::memcpy(&a, raw.data(), sizeof a);
    inet_ntop(AF_INET6, &a, text, sizeof text);
    socket->loopback = IN6_IS_ADDR_LOOPBACK(&a) ||
                       (IN6_IS_ADDR_V4MAPPED(&a) && a.s6_addr[12] == 127);
    socket->unspecified = IN6_IS_ADDR_UNSPECIFIED(&a);
  } else {
    in_addr a{};
    a.s_addr = raw[0];
    inet_ntop(AF_INET, &a, text, sizeof text);
    socket->loopback = (ntohl(a.s_addr) >> 24) == 127;
    socket->unspecified = a.s_addr == 0;
  }
  socket->address = text;
  socket->ipv6 = ipv6;
  return true;
}

std::string endpoint(const ListeningSocket& s) {
  return (s.ipv6 ? "[" + s.address + "]" : s.address) + ":" + std::to_string(s.port);
}

// The interface addresses through which another host reaches `s` (none when it is bound to loopback).
std::vector<InterfaceAddress> reachedThrough(const ListeningSocket& s, const std::vector<InterfaceAddress>& all) {
  std::vector<InterfaceAddress> found;
  if (s.loopback) return found;
  for (const InterfaceAddress& a : all) {
    // a socket on :: also takes IPv4 unless IPV6_V6ONLY, which roscpp does not set
    const bool family = s.ipv6 || !a.ipv6;
    if ((s.unspecified && family) || a.address == s.address) found.push_back(a);
  }
  return found;
}

void appendAttribute(std::vector<char>* message, std::uint16_t type, const std::string& value) {
  const std::size_t payload = value.size() + 1;
  nlattr attribute{};
  attribute.nla_type = type;
  attribute.nla_len = static_cast<std::uint16_t>(NLA_HDRLEN + payload);
  const std::size_t at = message->size();
  message->resize(at + NLA_ALIGN(attribute.nla_len), 0);
  std::memcpy(message->data() + at, &attribute, sizeof attribute);
  std::memcpy(message->data() + at + NLA_HDRLEN, value.c_str(), payload);
}

class NetlinkSocket {
 public:
  NetlinkSocket() : fd_(socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_NETFILTER)) {}
  ~NetlinkSocket() {
    if (fd_ >= 0) close(fd_);
  }
  NetlinkSocket(const NetlinkSocket&) = delete;
  NetlinkSocket& operator=(const NetlinkSocket&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::vector<ListeningSocket> parseProcNetTcp(const std::string& text, bool ipv6) {
  std::vector<ListeningSocket> sockets;
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);  // the header
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout;
    unsigned long inode = 0;
    if (!(fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >> timeout >> inode)) continue;
    if (state != kTcpListen) continue;
    const std::size_t colon = local.find(':');
    if (colon == std::string::npos) continue;
    ListeningSocket s;
    try {
      if (!parseAddress(local.substr(0, colon), ipv6, &s)) continue;
      s.port = static_cast<int>(std::stoul(local.substr(colon + 1), nullptr, 16));
    } catch (const std::exception&) {
      continue;  // a line the kernel would not write
    }
    s.inode = inode;
    sockets.push_back(s);
  }
  return sockets;
}

std::set<unsigned long> socketInodesOfThisProcess() {
  std::set<unsigned long> inodes;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return inodes;
  while (dirent* entry = readdir(dir)) {
    char target[64] = {};
    const std::string path = std::string("/proc/self/fd/") + entry->d_name;
    const ssize_t n = readlink(path.c_str(), target, sizeof target - 1);
    unsigned long inode = 0;
    if (n > 0 && std::sscanf(target, "socket:[%lu]", &inode) == 1) inodes.insert(inode);
  }
  closedir(dir);
  return inodes;
}

std::vector<ListeningSocket> listeningSocketsOfThisProcess() {
  const std::set<unsigned long> mine = socketInodesOfThisProcess();
  std::vector<ListeningSocket> found;
  for (const bool ipv6 : {false, true}) {
    for (const ListeningSocket& s : parseProcNetTcp(readFile(ipv6 ? "/proc/net/tcp6" : "/proc/net/tcp"), ipv6)) {
      if (mine.count(s.inode) != 0) found.push_back(s);
    }
  }
  return found;
}

std::vector<InterfaceAddress> nonLoopbackAddresses() {
  std::vector<InterfaceAddress> found;
  ifaddrs* all = nullptr;
  if (getifaddrs(&all) != 0) return found;
  for (const ifaddrs* i = all; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || (i->ifa_flags & IFF_LOOPBACK) || !(i->ifa_flags & IFF_UP)) continue;
    const int family = i->ifa_addr->sa_family;
    if (family != AF_INET && family != AF_INET6) continue;
    char text[INET6_ADDRSTRLEN] = {};
    int prefix = 0;
    if (family == AF_INET) {
      inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr, text, sizeof text);
      if (i->ifa_netmask) prefix = __builtin_popcount(reinterpret_cast<const sockaddr_in*>(i->ifa_netmask)->sin_addr.s_addr);
    } else {
      inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6*>(i->ifa_addr)->sin6_addr, text, sizeof text);
      if (i->ifa_netmask) {
        for (unsigned char byte : reinterpret_cast<const sockaddr_in6*>(i->ifa_netmask)->sin6_addr.s6_addr)
          prefix += __builtin_popcount(byte);
      }
    }
    found.push_back({i->ifa_name, text, prefix, family == AF_INET6});
  }
  freeifaddrs(all);
  return found;
}

FirewallState xystageFirewallTable() {
  FirewallState state;
  NetlinkSocket netlink;
  if (netlink.fd() < 0) {
    state.why_unknown = std::string("no nf_tables netlink socket: ") + std::strerror(errno);
    return state;
  }
  const timeval timeout{1, 0};  // the kernel answers at once; never wait longer than this
  setsockopt(netlink.fd(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);

  std::vector<char> message(NLMSG_HDRLEN + NLMSG_ALIGN(sizeof(nfgenmsg)), 0);
  appendAttribute(&message, NFTA_CHAIN_TABLE, kFirewallTable);
  appendAttribute(&message, NFTA_CHAIN_NAME, kFirewallChain);
  nlmsghdr header{};
  header.nlmsg_len = static_cast<std::uint32_t>(message.size());
  header.nlmsg_type = (NFNL_SUBSYS_NFTABLES << 8) | NFT_MSG_GETCHAIN;
  header.nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK;
  header.nlmsg_seq = 1;
  nfgenmsg family{};
  family.nfgen_family = NFPROTO_INET;
  family.version = NFNETLINK_V0;
  std::memcpy(message.data(), &header, sizeof header);
  std::memcpy(message.data() + NLMSG_HDRLEN, &family, sizeof family);
  sockaddr_nl kernel{};
  kernel.nl_family = AF_NETLINK;
  if (sendto(netlink.fd(), message.data(), message.size(), 0, reinterpret_cast<sockaddr*>(&kernel), sizeof kernel) < 0) {
    state.why_unknown = std::string("nf_tables query not sent: ") + std::strerror(errno);
    return state;
  }
  bool chain_seen = false;
  std::vector<char> buffer(16384);
  for (int reads = 0; reads < 8; ++reads) {
    const ssize_t n = recv(netlink.fd(), buffer.data(), buffer.size(), 0);
    if (n < 0) {
      state.why_unknown = std::string("no answer from nf_tables: ") + std::strerror(errno);
      return state;
    }
    int left = static_cast<int>(n);
    for (auto* h = reinterpret_cast<nlmsghdr*>(buffer.data()); NLMSG_OK(h, left); h = NLMSG_NEXT(h, left)) {
      if (h->nlmsg_type == ((NFNL_SUBSYS_NFTABLES << 8) | NFT_MSG_NEWCHAIN)) chain_seen = true;
      if (h->nlmsg_type != NLMSG_ERROR) continue;
      const int error = -reinterpret_cast<const nlmsgerr*>(NLMSG_DATA(h))->error;
      if (error == 0) {
        state.table = chain_seen ? FirewallTable::kPresent : FirewallTable::kAbsent;
      } else if (error == ENOENT) {
        state.table = FirewallTable::kAbsent;
      } else if (error == EPERM) {
        state.why_unknown = "reading nftables needs CAP_NET_ADMIN";
      } else {
        state.why_unknown = std::string("nf_tables query failed: ") + std::strerror(error);
      }
      return state;
    }
  }
  state.why_unknown = "nf_tables sent no acknowledgement";
  return state;
}

NetworkExposure describeExposure(const std::string& process, int xmlrpc_port, int tcpros_port,
                                 const std::vector<ListeningSocket>& sockets,
                                 const std::vector<InterfaceAddress>& interfaces, const FirewallState& firewall) {
  auto rank = [&](const ListeningSocket& s) { return s.port == xmlrpc_port ? 0 : s.port == tcpros_port ? 1 : 2; };
  std::vector<ListeningSocket> ordered = sockets;
  std::stable_sort(ordered.begin(), ordered.end(), [&](const ListeningSocket& a, const ListeningSocket& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.port < b.port;
  });
  std::vector<std::string> open, closed;
  std::vector<InterfaceAddress> reached;
  for (const ListeningSocket& s : ordered) {
    const std::string kind = rank(s) == 0 ? "XML-RPC" : rank(s) == 1 ? "TCPROS" : "port";
    const std::vector<InterfaceAddress> through = reachedThrough(s, interfaces);
    (through.empty() ? closed : open).push_back(kind + " on " + endpoint(s));
    for (const InterfaceAddress& a : through) {
      const bool known = std::any_of(reached.begin(), reached.end(), [&](const InterfaceAddress& r) {
        return r.interface == a.interface && r.address == a.address;
      });
      if (!known) reached.push_back(a);
    }
  }
  auto join = [](const std::vector<std::string>& parts) {
    std::string text;
    for (const std::string& p : parts) text += (text.empty() ? "" : ", ") + p;
    return text;
  };
  NetworkExposure result;
  if (open.empty()) {
    if (closed.empty()) {
      result.line = process + " listens on no TCP port";
    } else {
      result.line = process + ": " + join(closed) +
                    (interfaces.empty() ? ": no non-loopback interface is up, only this machine reaches them"
                                        : ": bound to loopback, no other host reaches them");
    }
    return result;
  }
  // "eth0 (10.1.2.3/24, fe80::1/64), wlan0 (...)"
  std::vector<std::string> names;
  for (const InterfaceAddress& a : reached) {
    if (std::find(names.begin(), names.end(), a.interface) == names.end()) names.push_back(a.interface);
  }
  std::vector<std::string> where;
  for (const std::string& name : names) {
    std::vector<std::string> addresses;
    for (const InterfaceAddress& a : reached) {
      if (a.interface == name) addresses.push_back(a.address + "/" + std::to_string(a.prefix));
    }
    where.push_back(name + " (" + join(addresses) + ")");
  }
  std::string head = open.front();
  head.insert(head.find(" on "), " of " + process);
  open.front() = head;
  const std::string sockets_text = join(open);
  switch (firewall.table) {
    case FirewallTable::kPresent:
      result.line = sockets_text + ", xystage firewall table in force: only loopback, the hosts it allows and its "
                                   "kept ports reach this machine (stage_firewall status lists them)";
      break;
    case FirewallTable::kAbsent:
      result.exposed = true;
      result.line = sockets_text + ", no xystage firewall table: any host on " + join(where) +
                    " can stop the stage; see docs/security.md";
      break;
    case FirewallTable::kUnknown:
      result.exposed = true;
      result.line = sockets_text + ", xystage firewall table unknown (" + firewall.why_unknown + "): any host on " +
                    join(where) + " may be able to stop the stage; check with `sudo stage_firewall status`, see "
                                  "docs/security.md";
      break;
  }
  return result;
}

}  // namespace xystage_driver
