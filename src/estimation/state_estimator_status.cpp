#include "cdpr_printer/estimation/state_estimator.h"

#include <algorithm>
#include <cstdio>

namespace cdpr_printer
{
namespace estimation
{
namespace
{
/// Appends "; text" (or "text") to a fixed buffer.
void appendText(std::array<char, 200>* buffer, std::size_t* used, const char* text)
{
  if (*used >= buffer->size() - 1)
  {
    return;
  }
  const int n = std::snprintf(buffer->data() + *used, buffer->size() - *used, "%s%s",
                              *used > 0 ? "; " : "", text);
  if (n > 0)
  {
    *used = std::min(buffer->size() - 1, *used + static_cast<std::size_t>(n));
  }
}
}  // namespace

const char* toString(StateStatus status)
{
  switch (status)
  {
    case StateStatus::kOk:
      return "ok";
    case StateStatus::kDegraded:
      return "degraded";
    case StateStatus::kInvalid:
      return "invalid";
  }
  return "unknown";
}

const char* toString(FixOutcome outcome)
{
  switch (outcome)
  {
    case FixOutcome::kStored:
      return "stored";
    case FixOutcome::kAnchored:
      return "anchored";
    case FixOutcome::kUpdated:
      return "updated";
    case FixOutcome::kRejected:
      return "rejected";
    case FixOutcome::kTooOld:
      return "too old";
    case FixOutcome::kInvalid:
      return "invalid";
  }
  return "unknown";
}

void StateEstimator::updateStatus(double t)
{
  EstimatedState& st = state_;
  std::uint32_t flags = 0;
  std::size_t used = 0;
  st.text.fill('\0');
  char buf[96];
  if (!anchored_)
  {
    flags |= kFlagNoFix;
    st.lidar_fix_age_s = st.height_fix_age_s = std::numeric_limits<double>::infinity();
    appendText(&st.text, &used,
               pending_pose_   ? "waiting for the first lidar fix (height)"
               : pending_height_ ? "waiting for the first lidar fix (x-y)"
                                 : "waiting for the first lidar fix");
  }
  else
  {
    st.lidar_fix_age_s = std::max(0.0, t - pose_fix_t_);
    st.height_fix_age_s = std::max(0.0, t - height_fix_t_);
    if (st.fk_uncertified_count > static_cast<std::uint32_t>(config_.max_uncertified))
    {
      flags |= kFlagFkInvalid;
      std::snprintf(buf, sizeof(buf), "FK not certified for %u states", st.fk_uncertified_count);
      appendText(&st.text, &used, buf);
    }
    else if (st.fk_uncertified_count > 0)
    {
      flags |= kFlagFkNotCertified;
      std::snprintf(buf, sizeof(buf),
                    "FK not certified or implausible (%u): last certified state kept",
                    st.fk_uncertified_count);
      appendText(&st.text, &used, buf);
    }
    auto age = [&](double a, double invalid_age_s, std::uint32_t silent, std::uint32_t lost,
                   const char* what)
    {
      if (a > invalid_age_s)
      {
        flags |= lost;
        std::snprintf(buf, sizeof(buf), "%s silent for %.1f s: lost", what, a);
        appendText(&st.text, &used, buf);
      }
      else if (a > config_.fix_degraded_age_s)
      {
        flags |= silent;
        std::snprintf(buf, sizeof(buf), "%s silent for %.1f s (encoders only)", what, a);
        appendText(&st.text, &used, buf);
      }
    };
    age(st.lidar_fix_age_s, config_.fix_invalid_age_s, kFlagLidarSilent, kFlagLidarLost,
        "lidar x-y");
    age(st.height_fix_age_s, config_.height_fix_invalid_age_s, kFlagHeightSilent, kFlagHeightLost,
        "lidar height");
    const bool slack_fresh =
        have_slack_ && slack_.confident && std::abs(t - slack_.stamp_s) <= config_.slack_timeout_s;
    if (!slack_fresh)
    {
      flags |= kFlagSlackLost;
      appendText(&st.text, &used,
                 have_slack_ ? "slack detection lost: slack cable from the FK forces"
                             : "no slack detection yet: slack cable from the FK forces");
    }
    if (provisional_)
    {
      flags |= kFlagProvisional;
      appendText(&st.text, &used, "anchored before any slack answer: lengths provisional");
    }
    if (stale_states_ > config_.max_stale_states)
    {
      // One late SYNC reply holds the last angle for 10 ms: harmless. Several are not.
      flags |= kFlagDrivesStale;
      std::snprintf(buf, sizeof(buf), "drive encoders stale for %d SYNCs", stale_states_);
      appendText(&st.text, &used, buf);
    }
    if (t - glitch_t_ < 1.0)
    {
      flags |= kFlagEncoderGlitch;
      appendText(&st.text, &used, "an encoder stepped beyond the motor's speed: step dropped");
    }
    if (last_fix_rejected_[0] || last_fix_rejected_[1])
    {
      flags |= kFlagFixRejected;
      appendText(&st.text, &used, "last lidar fix refused (too far from the estimate)");
    }
  }
  const std::uint32_t invalid = kFlagNoFix | kFlagFkInvalid | kFlagLidarLost | kFlagHeightLost;
  st.flags = flags;
  st.status = (flags & invalid)  ? StateStatus::kInvalid
              : flags != 0       ? StateStatus::kDegraded
                                 : StateStatus::kOk;
  if (used == 0)
  {
    appendText(&st.text, &used, "ok");
  }
}

}  // namespace estimation
}  // namespace cdpr_printer
