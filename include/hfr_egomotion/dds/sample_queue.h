/// @file sample_queue.h
/// @brief A bounded single-producer, single-consumer queue of preallocated samples, for handing
/// messages from a ROS callback to a DDS publishing thread: the producer converts into a free
/// slot in place (or the message is dropped and counted when the queue is full), the consumer
/// writes the oldest slot and then frees it, so a reliable writer's blocking write never stalls
/// the producer and nothing is allocated once the slots' strings have grown.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

namespace hfr_egomotion
{
template <class Sample>
class SampleQueue
{
public:
  explicit SampleQueue(size_t capacity) : slots_(capacity > 0 ? capacity : 1) {}

  /// Producer: `fill(Sample&)` writes the message into the next free slot; false (and one more
  /// drop) when every slot is taken.
  template <class Fill>
  bool push(Fill&& fill)
  {
    size_t slot = 0;
    {
      std::lock_guard<std::mutex> l(mutex_);
      if (count_ == slots_.size())
      {
        ++dropped_;
        return false;
      }
      slot = (tail_ + count_) % slots_.size();
    }
    fill(slots_[slot]);  // the consumer reads only the slots in [tail, tail + count)
    {
      std::lock_guard<std::mutex> l(mutex_);
      ++count_;
      ++pushed_;
    }
    ready_.notify_one();
    return true;
  }

  /// Consumer: waits until a sample is queued or stop() was called; false when stopped and empty.
  /// `use(Sample&)` sees the oldest sample, which is freed when it returns.
  template <class Use>
  bool pop(Use&& use)
  {
    size_t slot = 0;
    {
      std::unique_lock<std::mutex> l(mutex_);
      ready_.wait(l, [this] { return count_ > 0 || stopped_; });
      if (count_ == 0)
        return false;
      slot = tail_;
    }
    use(slots_[slot]);
    {
      std::lock_guard<std::mutex> l(mutex_);
      tail_ = (tail_ + 1) % slots_.size();
      --count_;
    }
    return true;
  }

  void stop()
  {
    {
      std::lock_guard<std::mutex> l(mutex_);
      stopped_ = true;
    }
    ready_.notify_all();
  }

  uint64_t dropped() const
  {
    std::lock_guard<std::mutex> l(mutex_);
    return dropped_;
  }
  uint64_t pushed() const
  {
    std::lock_guard<std::mutex> l(mutex_);
    return pushed_;
  }
  size_t size() const
  {
    std::lock_guard<std::mutex> l(mutex_);
    return count_;
  }
  size_t capacity() const { return slots_.size(); }

private:
  std::vector<Sample> slots_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  size_t tail_ = 0, count_ = 0;
  uint64_t dropped_ = 0, pushed_ = 0;
  bool stopped_ = false;
};
}  // namespace hfr_egomotion
