// One publisher per steering input. /cdpr/state is the kinematics node's alone: a second node
// publishing it (a stray `rostopic pub`, a second kinematics started by mistake) would steer
// the drives and mislead the localiser's de-skew and prediction. The consumers take the topic
// from the first publisher they hear (or the one a parameter names) and count the others'
// messages, which their diagnostics report.
#ifndef CDPR_PRINTER_ROS_SINGLE_PUBLISHER_H
#define CDPR_PRINTER_ROS_SINGLE_PUBLISHER_H

#include <diagnostic_updater/DiagnosticStatusWrapper.h>

#include <cstdint>
#include <mutex>
#include <string>

namespace cdpr_printer
{
namespace ros_io
{
class SinglePublisher
{
public:
  /// `expected`: the publisher's node name ("/kinematics"); empty: the first one heard.
  explicit SinglePublisher(std::string expected = "") : accepted_(std::move(expected)) {}
  /// Names the publisher to accept (before any message); empty: the first one heard.
  void expect(const std::string& expected)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    accepted_ = expected;
  }

  /// true when a message from `publisher` (its caller id) is to be used.
  bool accept(const std::string& publisher)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (accepted_.empty())
    {
      accepted_ = publisher;
    }
    if (publisher == accepted_)
    {
      return true;
    }
    ++foreign_messages_;
    last_foreign_ = publisher;
    return false;
  }

  struct Report
  {
    std::string accepted;       // empty: none heard yet
    std::string last_foreign;   // empty: none
    std::uint64_t foreign_messages = 0;
  };
  Report report() const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return Report{accepted_, last_foreign_, foreign_messages_};
  }

private:
  mutable std::mutex mutex_;
  std::string accepted_;
  std::string last_foreign_;
  std::uint64_t foreign_messages_ = 0;
};

/// Diagnostics of `topic`'s guard: who publishes it, and a warning when another node did.
inline void addPublisherDiagnostics(const SinglePublisher& guard, const std::string& topic,
                                    diagnostic_updater::DiagnosticStatusWrapper& d)
{
  const SinglePublisher::Report r = guard.report();
  d.add(topic + " publisher", r.accepted.empty() ? std::string("(none heard yet)") : r.accepted);
  d.add(topic + " messages of other publishers (ignored)", r.foreign_messages);
  if (r.foreign_messages > 0)
  {
    d.mergeSummaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                    "%s from a second publisher (%s): %llu messages ignored", topic.c_str(),
                    r.last_foreign.c_str(), static_cast<unsigned long long>(r.foreign_messages));
  }
}

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_SINGLE_PUBLISHER_H
