/// @file dds_config.h
/// @brief The Fast DDS link's parameters and their table (the one source of names, defaults,
/// units and ranges for the bridge nodelet, the tools and the documentation), and the
/// loopback-only participant they make.
#pragma once

#include <string>
#include <vector>

#include "hfr_egomotion/runtime/parameters.h"

namespace hfr_egomotion
{
/// QoS of one DDS topic the link writes or reads (ROS 2's defaults: reliable, keep last 10,
/// volatile, no deadline).
struct DdsTopicQos
{
  bool reliable = true;
  int history_depth = 10;   ///< keep last this many; 0: keep all
  bool transient_local = false;
  double deadline_ms = 0.0;  ///< 0: none
};

/// The participant and its topics. Safe by default: UDPv4 on 127.0.0.1 only, unicast
/// discovery with 127.0.0.1 as the initial peer, no multicast, no shared memory.
struct DdsConfig
{
  int domain_id = 0;
  std::vector<std::string> interfaces{ "127.0.0.1" };     ///< IPv4 addresses the transport may use
  std::vector<std::string> initial_peers{ "127.0.0.1" };  ///< where discovery looks for participants
  int max_initial_peers_range = 32;  ///< participants per host that discovery reaches (Fast DDS's default is 4)
  bool shared_memory = false;        ///< also Fast DDS's shared-memory transport (same host only)
  std::string topic_namespace;       ///< "" or "robot1": rt/robot1/egomotion/odom
  /// DDS-Security: all six files or none (file paths; the PKI-DH, access control and AES-GCM
  /// plugins of the DDS Security specification).
  std::string security_identity_ca, security_certificate, security_private_key, security_permissions_ca,
      security_governance, security_permissions;

  /// Empty when valid, else what is wrong (naming the parameter).
  std::string validate() const;
  bool secure() const { return !security_identity_ca.empty(); }
  /// The six security files as scripts/dds_security_example names them in `dir`.
  void useSecurityDirectory(const std::string& dir);
  /// "rt/" + namespace + "/" + name: the DDS topic of ROS 2 topic `name` (no leading slash).
  std::string topic(const std::string& name) const;
};

/// The participant's parameters (DdsConfig) with the defaults of `defaults`.
std::vector<ParameterSpec> ddsParameters(const DdsConfig& defaults = DdsConfig());
/// A topic's QoS parameters, named `<prefix>_reliability`, `_history_depth`, `_durability`,
/// `_deadline_ms`.
std::vector<ParameterSpec> ddsTopicQosParameters(const std::string& prefix, const DdsTopicQos& defaults = DdsTopicQos());

/// A comma-separated list ("127.0.0.1, 10.0.0.2") split and trimmed; empty items dropped.
std::vector<std::string> splitList(const std::string& text);
std::string joinList(const std::vector<std::string>& items);
}  // namespace hfr_egomotion
