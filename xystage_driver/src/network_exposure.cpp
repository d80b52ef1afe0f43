// NetworkExposureCheck: its readers (sock_diag and nf_tables netlink, /proc/self/fd, getifaddrs) and its
// decision (network_exposure.h).
#include "xystage_driver/network_exposure.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <ifaddrs.h>
#include <linux/netfilter.h>
#include <linux/netfilter/nf_tables.h>
#include <linux/netfilter/nfnetlink.h>
#include <linux/inet_diag.h>
#include <linux/netlink.h>
#include <linux/sock_diag.h>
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

namespace xystage_driver {

namespace {

constexpr int kTcpListen = 10;  // TCP_LISTEN (include/net/tcp_states.h)
constexpr const char* kFirewallTable = "xystage";
constexpr const char* kFirewallChain = "input";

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
  explicit NetlinkSocket(int protocol) : fd_(socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, protocol)) {}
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

ListeningSocket boundSocket(bool ipv6, const void* address, int port, unsigned long inode) {
  ListeningSocket s;
  char text[INET6_ADDRSTRLEN] = {};
  if (ipv6) {
    in6_addr a{};
    std::memcpy(&a, address, sizeof a);
    inet_ntop(AF_INET6, &a, text, sizeof text);
    s.loopback = IN6_IS_ADDR_LOOPBACK(&a) || (IN6_IS_ADDR_V4MAPPED(&a) && a.s6_addr[12] == 127);
    s.unspecified = IN6_IS_ADDR_UNSPECIFIED(&a);
  } else {
    in_addr a{};
    std::memcpy(&a, address, sizeof a);
    inet_ntop(AF_INET, &a, text, sizeof text);
    s.loopback = (ntohl(a.s_addr) >> 24) == 127;
    s.unspecified = a.s_addr == 0;
  }
  s.address = text;
  s.port = port;
  s.inode = inode;
  s.ipv6 = ipv6;
  return s;
}

std::vector<ListeningSocket> listeningTcpSockets(std::string* why) {
  std::vector<ListeningSocket> found;
  NetlinkSocket netlink(NETLINK_SOCK_DIAG);
  if (netlink.fd() < 0) {
    *why = std::string("no sock_diag netlink socket: ") + std::strerror(errno);
    return found;
  }
  const timeval timeout{1, 0};
  setsockopt(netlink.fd(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  for (const int family : {AF_INET, AF_INET6}) {
    struct {
      nlmsghdr header;
      inet_diag_req_v2 request;
    } message{};
    message.header.nlmsg_len = sizeof message;
    message.header.nlmsg_type = SOCK_DIAG_BY_FAMILY;
    message.header.nlmsg_flags = NLM_F_REQUEST | NLM_F_DUMP;
    message.header.nlmsg_seq = static_cast<std::uint32_t>(family);
    message.request.sdiag_family = static_cast<std::uint8_t>(family);
    message.request.sdiag_protocol = IPPROTO_TCP;
    message.request.idiag_states = 1u << kTcpListen;  // the kernel walks only the listening sockets
    sockaddr_nl kernel{};
    kernel.nl_family = AF_NETLINK;
    if (sendto(netlink.fd(), &message, sizeof message, 0, reinterpret_cast<sockaddr*>(&kernel), sizeof kernel) < 0) {
      *why = std::string("sock_diag query not sent: ") + std::strerror(errno);
      return found;
    }
    std::vector<char> buffer(32768);
    for (bool done = false; !done;) {
      const ssize_t n = recv(netlink.fd(), buffer.data(), buffer.size(), 0);
      if (n <= 0) {
        *why = std::string("no answer from sock_diag: ") + std::strerror(errno);
        return found;
      }
      int left = static_cast<int>(n);
      for (auto* h = reinterpret_cast<nlmsghdr*>(buffer.data()); NLMSG_OK(h, left); h = NLMSG_NEXT(h, left)) {
        if (h->nlmsg_type == NLMSG_DONE || h->nlmsg_type == NLMSG_ERROR) {
          done = true;
          break;
        }
        if (h->nlmsg_type != SOCK_DIAG_BY_FAMILY) continue;
        const auto* diag = reinterpret_cast<const inet_diag_msg*>(NLMSG_DATA(h));
        found.push_back(boundSocket(diag->idiag_family == AF_INET6, diag->id.idiag_src, ntohs(diag->id.idiag_sport),
                                    diag->idiag_inode));
      }
    }
  }
  return found;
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

std::vector<ListeningSocket> listeningSocketsOfThisProcess(std::string* why) {
  const std::set<unsigned long> mine = socketInodesOfThisProcess();
  std::vector<ListeningSocket> found;
  for (const ListeningSocket& s : listeningTcpSockets(why)) {
    if (mine.count(s.inode) != 0) found.push_back(s);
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
      if (i->ifa_netmask)
        prefix = __builtin_popcount(reinterpret_cast<const sockaddr_in*>(i->ifa_netmask)->sin_addr.s_addr);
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
  NetlinkSocket netlink(NETLINK_NETFILTER);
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
  if (sendto(netlink.fd(), message.data(), message.size(), 0, reinterpret_cast<sockaddr*>(&kernel), sizeof kernel) <
      0) {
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
      result.line = sockets_text +
                    ", xystage firewall table in force: only loopback, the hosts it allows and its "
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
                    join(where) +
                    " may be able to stop the stage; check with `sudo stage_firewall status`, see "
                    "docs/security.md";
      break;
  }
  return result;
}

NetworkExposure NetworkExposureCheck::check() const {
  std::string why;
  const std::vector<ListeningSocket> sockets = listeningSocketsOfThisProcess(&why);
  if (!why.empty()) return {true, process_ + ": its listening sockets are unknown (" + why + "); see docs/security.md"};
  return describeExposure(process_, xmlrpc_port_, tcpros_port_, sockets, nonLoopbackAddresses(),
                          xystageFirewallTable());
}

}  // namespace xystage_driver
