#include "hfr_egomotion/dds/participant.h"

#include <cstdlib>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace hfr_egomotion
{
namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

namespace
{
Locator_t udpLocator(const std::string& address)
{
  Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(l, address);
  l.port = 0;  // Fast DDS fills in the domain's well-known ports
  return l;
}

std::string fileUri(const std::string& path)
{
  return "file://" + path;
}
}  // namespace

dds::DomainParticipantQos participantQos(const DdsConfig& c, const std::string& name)
{
  const std::string bad = c.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
  dds::DomainParticipantQos q;  // default-constructed: no XML profile's values
  q.name(name);
  q.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = c.interfaces;
  udp->maxInitialPeersRange = static_cast<uint32_t>(c.max_initial_peers_range);
  q.transport().user_transports.push_back(udp);
  if (c.shared_memory)
    q.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  auto& builtin = q.wire_protocol().builtin;
  // Unicast metatraffic locators given: Fast DDS then adds no multicast ones (no SPDP multicast).
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficMulticastLocatorList.clear();
  q.wire_protocol().default_unicast_locator_list.clear();
  q.wire_protocol().default_multicast_locator_list.clear();
  for (const std::string& a : c.interfaces)
  {
    builtin.metatrafficUnicastLocatorList.push_back(udpLocator(a));
    q.wire_protocol().default_unicast_locator_list.push_back(udpLocator(a));
  }
  builtin.initialPeersList.clear();
  for (const std::string& a : c.initial_peers)
    builtin.initialPeersList.push_back(udpLocator(a));
  builtin.discovery_config.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE;
  if (c.secure())
  {
    auto& p = q.properties().properties();
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", fileUri(c.security_identity_ca));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", fileUri(c.security_certificate));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", fileUri(c.security_private_key));
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", fileUri(c.security_permissions_ca));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", fileUri(c.security_governance));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", fileUri(c.security_permissions));
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  return q;
}

std::shared_ptr<dds::DomainParticipant> createParticipant(const DdsConfig& c, const std::string& name)
{
  const char* server = std::getenv("ROS_DISCOVERY_SERVER");
  if (server && *server)
    throw std::runtime_error("ROS_DISCOVERY_SERVER is set ('" + std::string(server) +
                             "'): Fast DDS would make this participant a client of those servers instead of the "
                             "loopback-only discovery it is configured for; unset it");
  const dds::DomainParticipantQos q = participantQos(c, name);
  dds::DomainParticipantFactory* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipant* p = factory->create_participant(static_cast<dds::DomainId_t>(c.domain_id), q);
  if (!p)
    throw std::runtime_error("Fast DDS could not create a participant on domain " + std::to_string(c.domain_id) +
                             (c.secure() ? " (check the DDS-Security files)" : ""));
  return std::shared_ptr<dds::DomainParticipant>(p, [factory](dds::DomainParticipant* x) {
    x->delete_contained_entities();
    factory->delete_participant(x);
  });
}

namespace
{
template <class Qos>
void applyTopicQos(Qos& q, const DdsTopicQos& c)
{
  q.reliability().kind = c.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = c.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  if (c.history_depth == 0)
    q.history().kind = dds::KEEP_ALL_HISTORY_QOS;
  else
  {
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = c.history_depth;
  }
  if (c.deadline_ms > 0.0)
    q.deadline().period = eprosima::fastrtps::Duration_t(c.deadline_ms * 1e-3);
}
}  // namespace

dds::DataWriterQos writerQos(const DdsTopicQos& c)
{
  dds::DataWriterQos q;
  applyTopicQos(q, c);
  return q;
}

dds::DataReaderQos readerQos(const DdsTopicQos& c)
{
  dds::DataReaderQos q;
  applyTopicQos(q, c);
  return q;
}
}  // namespace hfr_egomotion
