#include "hfr_egomotion/dds/dds_config.h"

#include <arpa/inet.h>

#include <limits>

namespace hfr_egomotion
{
namespace
{
bool isIPv4(const std::string& s)
{
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}
}  // namespace

std::vector<std::string> splitList(const std::string& text)
{
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size())
  {
    size_t end = text.find(',', start);
    if (end == std::string::npos)
      end = text.size();
    std::string item = text.substr(start, end - start);
    const size_t a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a != std::string::npos)
      out.push_back(item.substr(a, b - a + 1));
    start = end + 1;
  }
  return out;
}

std::string joinList(const std::vector<std::string>& items)
{
  std::string out;
  for (const std::string& s : items)
    out += (out.empty() ? "" : ",") + s;
  return out;
}

std::string DdsConfig::validate() const
{
  if (domain_id < 0 || domain_id > 232)
    return "domain_id (" + std::to_string(domain_id) + ") must be in [0, 232]";
  if (interfaces.empty())
    return "interfaces must name at least one IPv4 address (127.0.0.1: this host only)";
  for (const std::string& a : interfaces)
    if (!isIPv4(a))
      return "interfaces: '" + a + "' is not an IPv4 address (the allow-list takes addresses, not interface names)";
  for (const std::string& a : initial_peers)
    if (!isIPv4(a))
      return "initial_peers: '" + a + "' is not an IPv4 address";
  if (max_initial_peers_range < 1 || max_initial_peers_range > 256)
    return "max_initial_peers_range (" + std::to_string(max_initial_peers_range) + ") must be in [1, 256]";
  if (topic_namespace.find_first_of(" \t#*?") != std::string::npos || (!topic_namespace.empty() && topic_namespace[0] == '/'))
    return "topic_namespace '" + topic_namespace + "' must be a relative ROS name";
  const std::string* files[] = { &security_identity_ca, &security_certificate, &security_private_key,
                                 &security_permissions_ca, &security_governance, &security_permissions };
  int set = 0;
  for (const std::string* f : files)
    set += f->empty() ? 0 : 1;
  if (set != 0 && set != 6)
    return "DDS-Security needs all six files (security_identity_ca, security_certificate, security_private_key, "
           "security_permissions_ca, security_governance, security_permissions), or none";
  return "";
}

void DdsConfig::useSecurityDirectory(const std::string& dir)
{
  security_identity_ca = dir + "/identity_ca.pem";
  security_certificate = dir + "/cert.pem";
  security_private_key = dir + "/key.pem";
  security_permissions_ca = dir + "/permissions_ca.pem";
  security_governance = dir + "/governance.p7s";
  security_permissions = dir + "/permissions.p7s";
}

std::string DdsConfig::topic(const std::string& name) const
{
  return "rt/" + (topic_namespace.empty() ? std::string() : topic_namespace + "/") + name;
}

std::vector<ParameterSpec> ddsParameters(const DdsConfig& d)
{
  using T = ParameterType;
  std::vector<ParameterSpec> t;
  t.push_back(numberParameter("domain_id", T::Integer, d.domain_id, "", 0, 232, false, false,
                              "DDS domain (ROS 2's ROS_DOMAIN_ID)"));
  t.push_back(textParameter("interfaces", joinList(d.interfaces), {},
                            "comma-separated IPv4 addresses the UDP transport may use (its allow-list; addresses, "
                            "not interface names); 127.0.0.1: this host only"));
  t.push_back(textParameter("initial_peers", joinList(d.initial_peers), {},
                            "comma-separated IPv4 addresses where discovery looks for other participants (unicast; "
                            "no multicast is sent)"));
  t.push_back(numberParameter("max_initial_peers_range", T::Integer, d.max_initial_peers_range, "", 1, 256, false,
                              false, "participants per initial peer that discovery reaches"));
  t.push_back(flagParameter("shared_memory", d.shared_memory, "also use Fast DDS's shared-memory transport"));
  t.push_back(textParameter("topic_namespace", d.topic_namespace, {},
                            "ROS 2 namespace of the DDS topics: rt/<namespace>/egomotion/odom"));
  const char* sec[][2] = { { "security_identity_ca", "identity CA certificate (PEM)" },
                           { "security_certificate", "this participant's identity certificate (PEM)" },
                           { "security_private_key", "its private key (PEM)" },
                           { "security_permissions_ca", "permissions CA certificate (PEM)" },
                           { "security_governance", "signed governance document (S/MIME, .p7s)" },
                           { "security_permissions", "signed permissions document (S/MIME, .p7s)" } };
  for (const auto& s : sec)
    t.push_back(textParameter(s[0], "", {},
                              std::string("DDS-Security: ") + s[1] + "; all six files or none (none: no security)"));
  return t;
}

std::vector<ParameterSpec> ddsTopicQosParameters(const std::string& p, const DdsTopicQos& d)
{
  using T = ParameterType;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return { textParameter(p + "_reliability", d.reliable ? "reliable" : "best_effort", { "reliable", "best_effort" },
                         p + ": DDS reliability"),
           numberParameter(p + "_history_depth", T::Integer, d.history_depth, "", 0, 100000, false, false,
                           p + ": samples kept (keep last); 0: keep all"),
           textParameter(p + "_durability", d.transient_local ? "transient_local" : "volatile",
                         { "volatile", "transient_local" }, p + ": DDS durability"),
           numberParameter(p + "_deadline_ms", T::Real, d.deadline_ms, "ms", 0, kInf, false, false,
                           p + ": DDS deadline (0: none)") };
}
}  // namespace hfr_egomotion
