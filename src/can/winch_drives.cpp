#include "cdpr_printer/can/winch_drives.h"

namespace cdpr_printer
{
namespace can
{
const char* toString(DriveLink link)
{
  switch (link)
  {
    case DriveLink::kWaitingBootUp:
      return "waiting for boot-up";
    case DriveLink::kConfiguring:
      return "configuring";
    case DriveLink::kStarting:
      return "starting";
    case DriveLink::kOperational:
      return "operational";
    case DriveLink::kFailed:
      return "failed";
  }
  return "invalid";
}

const char* toString(CommandResult result)
{
  switch (result)
  {
    case CommandResult::kAccepted:
      return "accepted";
    case CommandResult::kWrongCount:
      return "wrong number of velocities";
    case CommandResult::kNonFinite:
      return "non-finite velocity";
    case CommandResult::kBeyondLimit:
      return "velocity beyond the motor limit";
    case CommandResult::kStampInFuture:
      return "stamp in the future";
    case CommandResult::kStale:
      return "older than the command timeout";
  }
  return "invalid";
}

const char* toString(SafetyState state)
{
  switch (state)
  {
    case SafetyState::kStarting:
      return "starting";
    case SafetyState::kReady:
      return "ready";
    case SafetyState::kEnabled:
      return "enabled";
    case SafetyState::kStopped:
      return "stopped";
  }
  return "invalid";
}

}  // namespace can
}  // namespace cdpr_printer
