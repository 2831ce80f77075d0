/// @file participant.h
/// @brief The package's DDS participant, built in code and never from Fast DDS's defaults: a
/// default-constructed DomainParticipantQos (not the XML default profiles that Fast DDS 2.9 reads
/// from FASTRTPS_DEFAULT_PROFILES_FILE and ./DEFAULT_FASTRTPS_PROFILES.xml), no builtin
/// transports, one UDPv4 transport whose interface allow-list is DdsConfig::interfaces
/// (127.0.0.1), discovery and user traffic on unicast locators of those addresses only (no
/// SPDP multicast), initial peers DdsConfig::initial_peers with a peer range of 32, shared
/// memory only when asked for, and DDS-Security when its files are given. It refuses to start
/// while ROS_DISCOVERY_SERVER is set (Fast DDS would make the participant a client of those
/// servers, at any address).
#pragma once

#include <memory>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "hfr_egomotion/dds/dds_config.h"

namespace hfr_egomotion
{
/// The participant's QoS as createParticipant builds it (for tests and the documentation).
/// Throws std::invalid_argument on an invalid configuration.
eprosima::fastdds::dds::DomainParticipantQos participantQos(const DdsConfig& config, const std::string& name);

/// A participant on config.domain_id with participantQos; deleted (its entities first) when the
/// pointer goes. Throws std::invalid_argument (bad configuration), std::runtime_error
/// (ROS_DISCOVERY_SERVER set, or Fast DDS refused).
std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> createParticipant(const DdsConfig& config,
                                                                             const std::string& name);

/// Writer and reader QoS from a topic's configuration, built from default-constructed QoS.
eprosima::fastdds::dds::DataWriterQos writerQos(const DdsTopicQos& q);
eprosima::fastdds::dds::DataReaderQos readerQos(const DdsTopicQos& q);
}  // namespace hfr_egomotion
