// NetworkExposureCheck: the /proc/net/tcp parser on known lines, this process's own listening sockets, the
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

#include <gtest/gtest.h>

namespace xystage_driver {
namespace {

// Lines as the kernel writes them: 0.0.0.0:11311 and 127.0.0.1:8090 listening, one established connection.
const char* kProcNetTcp =
    "  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout inode\n"
    "   0: 00000000:2C2F 00000000:0000 0A 00000000:00000000 00:00000000 00000000     0        0 4242 1 0 100 0\n"
    "   1: 0100007F:1F9A 00000000:0000 0A 00000000:00000000 00:00000000 00000000  1000        0 4343 1 0 100 0\n"
    "   2: 0100007F:2C2F 0100007F:A1B2 01 00000000:00000000 00:00000000 00000000  1000        0 4444 1 0 20 4\n";
// [::]:22 and [::1]:631 listening.
const char* kProcNetTcp6 =
    "  sl  local_address                         remote_address                        st tx_queue rx_queue tr "
    "tm->when retrnsmt   uid  timeout inode\n"
    "   0: 00000000000000000000000000000000:0016 00000000000000000000000000000000:0000 0A 00000000:00000000 "
    "00:00000000 00000000     0        0 5151 1 0 100 0\n"
    "   1: 00000000000000000000000001000000:0277 00000000000000000000000000000000:0000 0A 00000000:00000000 "
    "00:00000000 00000000     0        0 5252 1 0 100 0\n";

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

TEST(ProcNetTcp, listeningLinesAreParsedWithAddressPortAndInode) {
  const std::vector<ListeningSocket> v4 = parseProcNetTcp(kProcNetTcp, false);
  ASSERT_EQ(v4.size(), 2u);  // the established line is not a listener
  EXPECT_EQ(v4[0].address, "0.0.0.0");
  EXPECT_EQ(v4[0].port, 11311);
  EXPECT_EQ(v4[0].inode, 4242u);
  EXPECT_TRUE(v4[0].unspecified);
  EXPECT_EQ(v4[1].address, "127.0.0.1");
  EXPECT_EQ(v4[1].port, 8090);
  EXPECT_TRUE(v4[1].loopback);

  const std::vector<ListeningSocket> v6 = parseProcNetTcp(kProcNetTcp6, true);
  ASSERT_EQ(v6.size(), 2u);
  EXPECT_EQ(v6[0].address, "::");
  EXPECT_EQ(v6[0].port, 22);
  EXPECT_TRUE(v6[0].unspecified);
  EXPECT_EQ(v6[1].address, "::1");
  EXPECT_EQ(v6[1].port, 631);
  EXPECT_TRUE(v6[1].loopback);
}

TEST(ProcNetTcp, malformedLinesAreSkipped) {
  EXPECT_TRUE(parseProcNetTcp("header\n   0: zz:yy 0:0 0A\n   1: 0100007F:XYZ 0:0 0A 0 0 0 0 0 1\n", false).empty());
}

class ListeningSocketHere {
 public:
  explicit ListeningSocketHere(const char* address) : fd_(socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    inet_pton(AF_INET, address, &a.sin_addr);
    bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    listen(fd_, 1);
    socklen_t length = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &length);
    port_ = ntohs(a.sin_port);
  }
  ~ListeningSocketHere() { close(fd_); }
  int port() const { return port_; }

 private:
  int fd_;
  int port_ = 0;
};

TEST(ListeningSockets, thisProcessesOwnListenersAreFoundAndClosedOnesAreNot) {
  int closed_port = 0;
  {
    ListeningSocketHere gone("0.0.0.0");
    closed_port = gone.port();
  }
  // Given a listener on every address and one on loopback
  ListeningSocketHere everywhere("0.0.0.0");
  ListeningSocketHere local("127.0.0.1");
  // When this process's sockets are listed
  const std::vector<ListeningSocket> found = listeningSocketsOfThisProcess();
  auto find = [&](int port) {
    return std::find_if(found.begin(), found.end(), [&](const ListeningSocket& s) { return s.port == port; });
  };
  // Then both are there, with their bind addresses, and the closed one is not
  ASSERT_NE(find(everywhere.port()), found.end());
  EXPECT_TRUE(find(everywhere.port())->unspecified);
  ASSERT_NE(find(local.port()), found.end());
  EXPECT_TRUE(find(local.port())->loopback);
  EXPECT_EQ(find(closed_port), found.end());
}

TEST(Describe, xmlrpcOnEveryAddressWithoutTableIsExposedNamingTheInterface) {
  const NetworkExposure e = describeExposure(
      "/xystage/manager", 41234, 41235, {bound("127.0.0.1", 41235, false, true), bound("0.0.0.0", 41234, true)},
      kEth0, kAbsent);
  EXPECT_TRUE(e.exposed);
  EXPECT_EQ(e.line,
            "XML-RPC of /xystage/manager on 0.0.0.0:41234, no xystage firewall table: any host on eth0 "
            "(10.1.2.3/24) can stop the stage; see docs/security.md");
}

TEST(Describe, tcprosOnEveryAddressIsNamedAfterXmlrpc) {
  const NetworkExposure e = describeExposure("/xystage/manager", 41234, 41235,
                                             {bound("0.0.0.0", 41235, true), bound("0.0.0.0", 41234, true)}, kEth0,
                                             kAbsent);
  EXPECT_TRUE(e.exposed);
  EXPECT_EQ(e.line.rfind("XML-RPC of /xystage/manager on 0.0.0.0:41234, TCPROS on 0.0.0.0:41235, no xystage", 0), 0u)
      << e.line;
}

TEST(Describe, theFirewallTableClosesTheDoor) {
  const NetworkExposure e = describeExposure("/xystage/manager", 41234, 41235, {bound("0.0.0.0", 41234, true)},
                                             kEth0, {FirewallTable::kPresent, ""});
  EXPECT_FALSE(e.exposed);
  EXPECT_NE(e.line.find("xystage firewall table in force"), std::string::npos) << e.line;
  EXPECT_EQ(e.line.find("can stop the stage"), std::string::npos) << e.line;
}

TEST(Describe, loopbackOnlyOrNoInterfaceIsNotExposed) {
  const NetworkExposure local = describeExposure("/n", 1000, 1001, {bound("127.0.0.1", 1000, false, true)}, kEth0,
                                                 kAbsent);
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
enum ChildResult { kOk = 0, kNoNamespace = 10, kNotAbsentFirst, kNftAddFailed, kNotPresent, kNotAbsentAfter,
                   kNotUnknownUnprivileged };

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
