// The DDS tools' shared options: --domain, --namespace, --interfaces, --initial-peers and
// --security DIR (scripts/dds_security_example's files), read into the link's DdsConfig.
#pragma once

#include <set>
#include <string>

#include "cli.h"
#include "hfr_egomotion/dds/dds_config.h"

namespace hfr_egomotion
{
namespace cli
{
/// `valued` plus the DDS options.
inline std::set<std::string> withDdsOptions(std::set<std::string> valued)
{
  valued.insert({ "domain", "namespace", "interfaces", "initial-peers", "security" });
  return valued;
}

constexpr const char* kDdsUsage =
    "  --domain D         DDS domain (default 0; ROS 2's ROS_DOMAIN_ID)\n"
    "  --namespace NS     ROS 2 namespace of the topics (rt/NS/...)\n"
    "  --interfaces A,B   IPv4 addresses the transport may use (default 127.0.0.1: this host only)\n"
    "  --initial-peers A  where discovery looks for participants (default 127.0.0.1)\n"
    "  --security DIR     DDS-Security with DIR's files (scripts/dds_security_example)\n";

inline DdsConfig ddsConfigFromArgs(const Args& args)
{
  DdsConfig c;
  c.domain_id = args.integer("domain", 0);
  c.topic_namespace = args.str("namespace");
  if (args.has("interfaces"))
    c.interfaces = splitList(args.str("interfaces"));
  if (args.has("initial-peers"))
    c.initial_peers = splitList(args.str("initial-peers"));
  if (args.has("security"))
    c.useSecurityDirectory(args.str("security"));
  return c;
}
}  // namespace cli
}  // namespace hfr_egomotion
