// The SYNC cycle: what one SYNC sends (the RPDOs, the master's heartbeat), when a cycle
// closes, and the state it publishes.
#include "cdpr_printer/can/canopen_winch_master.h"

#include <algorithm>
#include <cstdio>

#include "cdpr_printer/can/pdo_mapping.h"

namespace cdpr_printer
{
namespace can
{
using namespace canopen;
namespace cia = cia402;

void CanopenWinchMaster::syncCycle(int64_t wake, int64_t deadline)
{
  const int64_t hb_period = toNs(config_.master_heartbeat_period_s);
  if (next_heartbeat_ns_ < 0)
  {
    next_heartbeat_ns_ = deadline;
  }
  const Frame sync = makeSync();
  // Paced, the cycle is open before the SYNC goes out: a reply can never beat its own cycle
  // (a SYNC thread preempted right after the send would otherwise lose it).
  if (!pacer_)
  {
    bus_->send(sync);
  }
  const int64_t real = stepped_clock_ ? wake : stamp_clock_ ? stamp_clock_() : detail::realtimeNowNs();
  FrameBatch out;
  bool publish_late = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (cycle_open_)
    {
      // The receive thread did not get to close the last cycle (stuck on a dead bus?):
      // publish it from here, incomplete, so that the state never goes quiet.
      cycle_overruns_++;
      publish_late = closeCycleIfDue(wake, true, publish_sync_);
    }
    sync_sequence_++;
    sync_mono_ns_ = wake;
    sync_real_ns_ = real;
    last_reply_ns_ = wake;
    cycle_open_ = true;
    for (auto& d : drives_)
    {
      d.got_tpdo1 = d.got_tpdo2 = false;
    }
    if (previous_sync_ns_ != 0)
    {
      jitter_.add((wake - previous_sync_ns_) * 1e-9, (wake - deadline) * 1e-9);
    }
    buildRpdos(wake, out, true);
    master_heartbeat_ = hb_period > 0 && heartbeatAllowed(wake);
    if (hb_period > 0 && wake >= next_heartbeat_ns_)
    {
      if (master_heartbeat_)
      {
        out.push(makeHeartbeat(config_.master_node_id, NmtState::kOperational));
      }
      next_heartbeat_ns_ += hb_period;
      if (next_heartbeat_ns_ <= wake)
      {
        next_heartbeat_ns_ = wake + hb_period;
      }
    }
  }
  if (pacer_)
  {
    bus_->send(sync);
  }
  sendAll(out);
  if (publish_late)
  {
    publish(publish_sync_);
  }
  previous_sync_ns_ = wake;
}

void CanopenWinchMaster::buildRpdos(int64_t now_ns, FrameBatch& out, bool from_sync)
{
  bool all_enabled = true;
  for (const auto& d : drives_)
  {
    all_enabled = all_enabled && d.node.link() == DriveLink::kOperational &&
                  d.profile.state() == cia::State::kOperationEnabled;
  }
  const bool command_valid = have_command_ && command_ns_ >= commands_valid_from_ns_ &&
                             now_ns - command_ns_ <= toNs(commandTimeoutS());
  rpdo_command_valid_ = command_valid;
  const double limit = maxSpeedRadS();
  for (std::size_t i = 0; i < drives_.size(); ++i)
  {
    Drive& d = drives_[i];
    // Stopped: every drive that may hear its RPDO gets the stop, the lost one included.
    const DriveLink link = d.node.link();
    const bool addressed =
        latched_ ? link != DriveLink::kWaitingBootUp : link == DriveLink::kOperational;
    if (!addressed)
    {
      d.commanded_rad_s = 0.0;
      continue;
    }
    uint16_t cw;
    double target = 0.0;
    if (latched_)
    {
      cw = d.profile.stopControlword(d.stop_step);
    }
    else
    {
      cw = d.profile.controlword(enable_requested_, from_sync);
      if (enable_requested_ && all_enabled && command_valid && command_enable_)
      {
        // setCommand rejected anything beyond the margin: this only trims the margin.
        target = std::clamp(command_rad_s_[i], -limit, limit);
      }
    }
    const int32_t centi_rpm = cia::radPerSecToCentiRpm(target);
    d.commanded_rad_s = cia::centiRpmToRadPerSec(centi_rpm);
    out.push(makeCommandRpdo(d.node.id(), cw, centi_rpm));
  }
}

bool CanopenWinchMaster::closeCycleIfDue(int64_t now_ns, bool force, CycleState& out)
{
  if (!cycle_open_)
  {
    return false;
  }
  bool all_in = true;  // every operational drive answered
  bool all_operational = true;
  for (const auto& d : drives_)
  {
    if (d.node.link() != DriveLink::kOperational)
    {
      all_operational = false;
    }
    else if (!(d.got_tpdo1 && d.got_tpdo2))
    {
      all_in = false;
    }
  }
  if (!all_in && !force && now_ns < sync_mono_ns_ + toNs(config_.sync_reply_timeout_s))
  {
    return false;
  }
  cycle_open_ = false;
  if (all_in)
  {
    last_reply_ns_ = std::max(last_reply_ns_, sync_mono_ns_);
    if (pacer_)
    {
      pacer_->report(drives_consumer_, sync_sequence_);
    }
  }
  else
  {
    last_reply_ns_ = now_ns;
  }
  for (auto& d : drives_)
  {
    if (d.node.link() != DriveLink::kOperational)
    {
      continue;
    }
    if (d.got_tpdo1 && d.got_tpdo2)
    {
      d.missed_syncs = 0;
    }
    else if (++d.missed_syncs > static_cast<uint32_t>(config_.max_missed_syncs * lossScale()))
    {
      char text[64];
      std::snprintf(text, sizeof(text), "no TPDO answer to %u consecutive SYNCs", d.missed_syncs);
      char failure[64];
      std::snprintf(failure, sizeof(failure), "drive %u stopped answering SYNC", d.node.id());
      d.node.fail(text, failure);
      latch("%s", failure);
    }
  }
  fillState(out);
  out.complete = all_in && all_operational;
  latest_ = out;
  return true;
}

void CanopenWinchMaster::fillState(CycleState& s) const
{
  s.sync_sequence = sync_sequence_;
  s.sync_stamp_ns = sync_real_ns_;
  s.reply_delay_s = (last_reply_ns_ - sync_mono_ns_) * 1e-9;
  bool all_operational = true;
  bool all_enabled = true;
  for (const auto& d : drives_)
  {
    all_operational = all_operational && d.node.link() == DriveLink::kOperational;
    all_enabled = all_enabled && d.node.link() == DriveLink::kOperational &&
                  d.profile.state() == cia::State::kOperationEnabled;
  }
  s.safety = latched_ ? SafetyState::kStopped
                      : (all_enabled && enable_requested_
                             ? SafetyState::kEnabled
                             : (all_operational ? SafetyState::kReady : SafetyState::kStarting));
  s.enable_requested = enable_requested_;
  // What the RPDOs of this cycle did, not the clock at publishing: a state never says
  // "timed out" beside the non-zero speeds its SYNC still sent.
  s.command_timeout = !rpdo_command_valid_;
  s.bus_off = bus_off_;
  s.bus_error_passive = bus_error_passive_;
  s.stop_reason = stop_reason_;
  s.bus_text = bus_text_;
  s.sync_jitter = jitter_.get();
  const BusCounters& c = bus_->counters();
  s.tx_frames = c.tx_frames;
  s.rx_frames = c.rx_frames;
  s.rx_error_frames = c.rx_error_frames;
  s.tx_failures = c.tx_failures;
  s.rx_malformed = c.rx_malformed;
  s.cycle_overruns = cycle_overruns_;
  s.master_heartbeat = master_heartbeat_;
  s.rejected_commands = rejected_commands_;
  s.last_rejection = last_rejection_;
  s.drive_count = static_cast<int>(drives_.size());
  const double rad_per_count = 2.0 * cia::kPi / config_.encoder_counts_per_turn;
  for (std::size_t i = 0; i < drives_.size(); ++i)
  {
    const Drive& d = drives_[i];
    DriveStatus& o = s.drives[i];
    o.node_id = d.node.id();
    o.link = d.node.link();
    o.nmt = d.node.nmt();
    o.state = d.profile.state();
    o.statusword = d.profile.statusword();
    o.encoder_count = d.profile.lastCount();
    o.motor_angle_rad = static_cast<double>(d.profile.totalCounts()) * rad_per_count;
    o.velocity_rad_s = d.profile.velocityRadS();
    o.commanded_rad_s = d.commanded_rad_s;
    o.fresh = d.got_tpdo1 && d.got_tpdo2;
    o.fault =
        d.node.link() == DriveLink::kFailed || d.profile.faulted() || d.node.emcyCode() != 0;
    o.emcy_code = d.node.emcyCode();
    o.missed_syncs = d.missed_syncs;
    o.rx_frames = d.node.rxFrames();
    o.rejected_samples = d.profile.rejected();
    o.stop_confirmed = latched_ && d.stop_confirmed;
    o.fault_text = d.node.faultText();
  }
}

}  // namespace can
}  // namespace cdpr_printer
