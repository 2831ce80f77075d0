/// @file endpoints.h
/// @brief A typed DDS writer and reader of one topic on a participant (participant.h), with
/// QoS built in code (DdsTopicQos) and topic, publisher and subscriber QoS default-constructed,
/// never Fast DDS's XML defaults. `PubSubType` is a fastddsgen-generated type support class
/// (ros2_*PubSubTypes.h); its type name is ROS 2's (`geometry_msgs::msg::dds_::Twist_`).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastcdr/exceptions/Exception.h>

#include "hfr_egomotion/dds/participant.h"

namespace hfr_egomotion
{
/// The type support the package registers: fastddsgen's `PubSubType`, whose deserialize catches
/// only NotEnoughMemoryException, with every other Fast CDR exception (a payload with a
/// malformed encapsulation throws BadParamException) turned into a refused sample as well, so a
/// malformed payload from a peer cannot throw into Fast DDS's threads and end the process
/// (found by fuzz/fuzz_dds_camera.cpp, which decodes through this class).
template <class PubSubType>
class CheckedPubSubType : public PubSubType
{
public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override
  {
    try
    {
      return PubSubType::deserialize(payload, data);
    }
    catch (const eprosima::fastcdr::exception::Exception&)
    {
      return false;
    }
  }
};

namespace detail
{
/// The topic `name` of type `PubSubType` on `p`, its type registered (once per participant).
template <class PubSubType>
eprosima::fastdds::dds::Topic* ddsTopic(eprosima::fastdds::dds::DomainParticipant& p, const std::string& name)
{
  namespace dds = eprosima::fastdds::dds;
  dds::TypeSupport type(new CheckedPubSubType<PubSubType>());
  type.register_type(&p);  // RETCODE_PRECONDITION_NOT_MET when registered already: the same type
  if (dds::TopicDescription* d = p.lookup_topicdescription(name))
    return dynamic_cast<dds::Topic*>(d);
  dds::Topic* t = p.create_topic(name, type.get_type_name(), dds::TopicQos());
  if (!t)
    throw std::runtime_error("cannot create DDS topic " + name);
  return t;
}
}  // namespace detail

/// A writer of `Sample` on one topic; counts its matched readers.
template <class PubSubType, class Sample>
class DdsWriter : private eprosima::fastdds::dds::DataWriterListener
{
public:
  DdsWriter(std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> p, const std::string& topic,
            const DdsTopicQos& qos)
    : participant_(std::move(p))
  {
    namespace dds = eprosima::fastdds::dds;
    dds::Topic* t = detail::ddsTopic<PubSubType>(*participant_, topic);
    publisher_ = participant_->create_publisher(dds::PublisherQos());
    if (!publisher_)
      throw std::runtime_error("cannot create a DDS publisher for " + topic);
    writer_ = publisher_->create_datawriter(t, writerQos(qos), this);
    if (!writer_)
      throw std::runtime_error("cannot create a DDS writer for " + topic + " (check its QoS)");
  }
  ~DdsWriter() override
  {
    publisher_->delete_datawriter(writer_);
    participant_->delete_publisher(publisher_);
  }
  DdsWriter(const DdsWriter&) = delete;
  DdsWriter& operator=(const DdsWriter&) = delete;

  /// Blocks while a reliable writer's history is full (up to its max_blocking_time).
  bool write(Sample& s) { return writer_->write(&s); }
  int matched() const { return matched_.load(); }

private:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override
  {
    matched_.store(s.current_count);
  }

  std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> participant_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::atomic<int> matched_{ 0 };
};

/// A reader of `Sample` on one topic: `on_sample` is called on Fast DDS's listener thread for
/// each valid sample taken.
template <class PubSubType, class Sample>
class DdsReader : private eprosima::fastdds::dds::DataReaderListener
{
public:
  DdsReader(std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> p, const std::string& topic,
            const DdsTopicQos& qos, std::function<void(const Sample&)> on_sample)
    : participant_(std::move(p)), on_sample_(std::move(on_sample))
  {
    namespace dds = eprosima::fastdds::dds;
    dds::Topic* t = detail::ddsTopic<PubSubType>(*participant_, topic);
    subscriber_ = participant_->create_subscriber(dds::SubscriberQos());
    if (!subscriber_)
      throw std::runtime_error("cannot create a DDS subscriber for " + topic);
    reader_ = subscriber_->create_datareader(t, readerQos(qos), this);
    if (!reader_)
      throw std::runtime_error("cannot create a DDS reader for " + topic + " (check its QoS)");
  }
  ~DdsReader() override
  {
    subscriber_->delete_datareader(reader_);
    participant_->delete_subscriber(subscriber_);
  }
  DdsReader(const DdsReader&) = delete;
  DdsReader& operator=(const DdsReader&) = delete;

  int matched() const { return matched_.load(); }

private:
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override
  {
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data)
        on_sample_(sample_);
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override
  {
    matched_.store(s.current_count);
  }

  std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> participant_;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::function<void(const Sample&)> on_sample_;
  Sample sample_;
  std::atomic<int> matched_{ 0 };
};
}  // namespace hfr_egomotion
