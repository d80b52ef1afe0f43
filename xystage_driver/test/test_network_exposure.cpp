// NetworkExposureCheck: bound addresses classified, this process's own listening sockets (sock_diag), the
// decision and its line, and (as root, in a private network namespace) the nf_tables query against a table
// made and deleted with nft.
#include "xystage_driver/network_exposure.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

namespace xystage_driver {
namespace {

ListeningSocket bound(const std::string& address, int port, bool unspecified, bool loopback = false) {
  ListeningSocket s;
  s.address = address;
  s.port = port;
  s.unspecified = unspecified;
  s.loopback = loopback;
  return s;
}

const std::vector<InterfaceAddress> kEth0{{"eth0", "10.1.2.3", 24, false}, {"eth0", "fe80::1", 64, true}};
const FirewallState kAbsent{FirewallTable::kAbsent, ""};

TEST(BoundSocket, addressesAreClassifiedAsLoopbackUnspecifiedOrOther) {
  const unsigned char any4[4] = {0, 0, 0, 0}, local4[4] = {127, 0, 0, 1}, lab4[4] = {192, 0, 2, 1};
  unsigned char any6[16] = {}, local6[16] = {}, mapped6[16] = {};
  local6[15] = 1;
  mapped6[10] = mapped6[11] = 0xff;
  mapped6[12] = 127;
  mapped6[15] = 1;
  const ListeningSocket a = boundSocket(false, any4, 11311, 42);
  EXPECT_EQ(a.address, "0.0.0.0");
  EXPECT_EQ(a.port, 11311);
  EXPECT_EQ(a.inode, 42u);
  EXPECT_TRUE(a.unspecified);
  EXPECT_FALSE(a.loopback);
  EXPECT_TRUE(boundSocket(false, local4, 1, 0).loopback);
  const ListeningSocket lab = boundSocket(false, lab4, 1, 0);
  EXPECT_EQ(lab.address, "192.0.2.1");
  EXPECT_FALSE(lab.loopback || lab.unspecified);
  EXPECT_EQ(boundSocket(true, any6, 22, 0).address, "::");
  EXPECT_TRUE(boundSocket(true, any6, 22, 0).unspecified);
  EXPECT_TRUE(boundSocket(true, local6, 631, 0).loopback);
  EXPECT_TRUE(boundSocket(true, mapped6, 631, 0).loopback);
}

class ListeningSocketHere {
 public:
  explicit ListeningSocketHere(const char* address) {
    if (std::string(address).find(':') != std::string::npos) {
      fd_ = socket(AF_INET6, SOCK_STREAM, 0);
      sockaddr_in6 a{};
      a.sin6_family = AF_INET6;
      inet_pton(AF_INET6, address, &a.sin6_addr);
      bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
      socklen_t length = sizeof a;
      getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &length);
      port_ = ntohs(a.sin6_port);
    } else {
      fd_ = socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      inet_pton(AF_INET, address, &a.sin_addr);
      bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
      socklen_t length = sizeof a;
      getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &length);
      port_ = ntohs(a.sin_port);
    }
    listen(fd_, 1);
  }
  ~ListeningSocketHere() { close(fd_); }
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

TEST(ListeningSockets, thisProcessesOwnListenersAreFoundAndClosedOnesAreNot) {
  int closed_port = 0;
  {
    ListeningSocketHere gone("0.0.0.0");
    closed_port = gone.port();
  }
  // Given listeners on every address and on loopback, IPv4 and IPv6
  ListeningSocketHere everywhere("0.0.0.0");
  ListeningSocketHere local("127.0.0.1");
  ListeningSocketHere everywhere6("::");
  ListeningSocketHere local6("::1");
  // When this process's sockets are listed
  std::string why;
  const std::vector<ListeningSocket> found = listeningSocketsOfThisProcess(&why);
  EXPECT_EQ(why, "");
  auto find = [&](int port) {
    return std::find_if(found.begin(), found.end(), [&](const ListeningSocket& s) { return s.port == port; });
  };
  // Then both are there, with their bind addresses, and the closed one is not
  ASSERT_NE(find(everywhere.port()), found.end());
  EXPECT_TRUE(find(everywhere.port())->unspecified);
  ASSERT_NE(find(local.port()), found.end());
  EXPECT_TRUE(find(local.port())->loopback);
  ASSERT_NE(find(everywhere6.port()), found.end());
  EXPECT_TRUE(find(everywhere6.port())->ipv6 && find(everywhere6.port())->unspecified);
  ASSERT_NE(find(local6.port()), found.end());
  EXPECT_TRUE(find(local6.port())->ipv6 && find(local6.port())->loopback);
  EXPECT_EQ(find(closed_port), found.end());
}

TEST(Describe, xmlrpcOnEveryAddressWithoutTableIsExposedNamingTheInterface) {
  const NetworkExposure e =
      describeExposure("/xystage/manager", 41234, 41235,
                       {bound("127.0.0.1", 41235, false, true), bound("0.0.0.0", 41234, true)}, kEth0, kAbsent);
  EXPECT_TRUE(e.exposed);
  EXPECT_EQ(e.line,
            "XML-RPC of /xystage/manager on 0.0.0.0:41234, no xystage firewall table: any host on eth0 "
            "(10.1.2.3/24) can stop the stage; see docs/security.md");
}

TEST(Describe, tcprosOnEveryAddressIsNamedAfterXmlrpc) {
  const NetworkExposure e = describeExposure(
      "/xystage/manager", 41234, 41235, {bound("0.0.0.0", 41235, true), bound("0.0.0.0", 41234, true)}, kEth0, kAbsent);
  EXPECT_TRUE(e.exposed);
  EXPECT_EQ(e.line.rfind("XML-RPC of /xystage/manager on 0.0.0.0:41234, TCPROS on 0.0.0.0:41235, no xystage", 0), 0u)
      << e.line;
}

TEST(Describe, theFirewallTableClosesTheDoor) {
  const NetworkExposure e = describeExposure("/xystage/manager", 41234, 41235, {bound("0.0.0.0", 41234, true)}, kEth0,
                                             {FirewallTable::kPresent, ""});
  EXPECT_FALSE(e.exposed);
  EXPECT_NE(e.line.find("xystage firewall table in force"), std::string::npos) << e.line;
  EXPECT_EQ(e.line.find("can stop the stage"), std::string::npos) << e.line;
}

TEST(Describe, loopbackOnlyOrNoInterfaceIsNotExposed) {
  const NetworkExposure local =
      describeExposure("/n", 1000, 1001, {bound("127.0.0.1", 1000, false, true)}, kEth0, kAbsent);
  EXPECT_FALSE(local.exposed);
  EXPECT_EQ(local.line, "/n: XML-RPC on 127.0.0.1:1000: bound to loopback, no other host reaches them");
  const NetworkExposure alone = describeExposure("/n", 1000, 1001, {bound("0.0.0.0", 1000, true)}, {}, kAbsent);
  EXPECT_FALSE(alone.exposed);
  EXPECT_NE(alone.line.find("no non-loopback interface is up"), std::string::npos) << alone.line;
}

TEST(Describe, aSocketOnOneAddressNamesOnlyItsInterface) {
  const std::vector<InterfaceAddress> two{{"eth0", "10.1.2.3", 24, false}, {"eth1", "192.0.2.1", 24, false}};
  const NetworkExposure e = describeExposure("/n", 1000, 1001, {bound("192.0.2.1", 1000, false)}, two, kAbsent);
  EXPECT_TRUE(e.exposed);
  EXPECT_NE(e.line.find("any host on eth1 (192.0.2.1/24) can stop"), std::string::npos) << e.line;
  EXPECT_EQ(e.line.find("eth0"), std::string::npos) << e.line;
}

TEST(Describe, anUnreadableFirewallIsReportedAsPossiblyOpenWithTheReason) {
  const NetworkExposure e = describeExposure("/n", 1000, 1001, {bound("0.0.0.0", 1000, true)}, kEth0,
                                             {FirewallTable::kUnknown, "reading nftables needs CAP_NET_ADMIN"});
  EXPECT_TRUE(e.exposed);
  EXPECT_NE(e.line.find("unknown (reading nftables needs CAP_NET_ADMIN)"), std::string::npos) << e.line;
}

// Exit codes of the child below: which step went wrong.
enum ChildResult {
  kOk = 0,
  kNoNamespace = 10,
  kNotAbsentFirst,
  kNftAddFailed,
  kNotPresent,
  kNotAbsentAfter,
  kNotUnknownUnprivileged
};

TEST(FirewallTableQuery, followsTheTableInThisNetworkNamespace) {
  if (geteuid() != 0 || std::system("nft --version > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "needs root and nft (a private network namespace and a table in it)";
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Given a new network namespace of this child only (the machine's rules are never touched)
    if (unshare(CLONE_NEWNET) != 0) _exit(kNoNamespace);
    if (xystageFirewallTable().table != FirewallTable::kAbsent) _exit(kNotAbsentFirst);
    // When stage_firewall's chain is made, then deleted, then read without privileges
    if (std::system("nft add table inet xystage && nft add chain inet xystage input "
                    "'{ type filter hook input priority filter; policy accept; }'") != 0) {
      _exit(kNftAddFailed);
    }
    if (xystageFirewallTable().table != FirewallTable::kPresent) _exit(kNotPresent);
    if (std::system("nft delete table inet xystage") != 0) _exit(kNftAddFailed);
    if (xystageFirewallTable().table != FirewallTable::kAbsent) _exit(kNotAbsentAfter);
    if (setresuid(65534, 65534, 65534) != 0) _exit(kOk);  // cannot drop root here: the rest is not testable
    const FirewallState unprivileged = xystageFirewallTable();
    if (unprivileged.table != FirewallTable::kUnknown ||
        unprivileged.why_unknown.find("CAP_NET_ADMIN") == std::string::npos) {
      _exit(kNotUnknownUnprivileged);
    }
    _exit(kOk);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  // Then the query said absent, present, absent, and unknown without CAP_NET_ADMIN
  EXPECT_EQ(WEXITSTATUS(status), kOk) << "step that failed (ChildResult): " << WEXITSTATUS(status);
}

}  // namespace
}  // namespace xystage_driver
