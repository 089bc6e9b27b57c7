#include "cdpr_printer/can/pdo_mapping.h"

#include <cmath>

#include "cdpr_printer/can/cia402.h"

namespace cdpr_printer
{
namespace can
{
using canopen::PdoEntry;
namespace cia = cia402;

const std::array<PdoMap, 3> kWinchPdos = {{
    {false, 0, 255, 2, {PdoEntry{cia::kControlword, 0, 16}, PdoEntry{cia::kTargetVelocity, 0, 32}}},
    {true, 0, 1, 2, {PdoEntry{cia::kStatusword, 0, 16}, PdoEntry{cia::kPositionActual, 0, 32}}},
    {true, 1, 1, 1, {PdoEntry{cia::kVelocityActual, 0, 32}}},
}};

int PdoMap::bytes() const
{
  int bits = 0;
  for (int i = 0; i < count; ++i)
  {
    bits += entries[i].bits;
  }
  return bits / 8;
}

namespace
{
uint32_t ms(double s)
{
  return static_cast<uint32_t>(std::lround(s * 1000.0));
}
}  // namespace

std::vector<SdoStep> makeConfigurationSteps(uint8_t n, const WinchDriverConfig& c)
{
  const uint32_t kInvalid = 0x80000000u;
  std::vector<SdoStep> s;
  auto w = [&](uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    s.push_back({true, index, sub, value, size, 0});
  };
  auto r = [&](uint16_t index, uint8_t sub, uint32_t expected, uint32_t mask, uint8_t size) {
    s.push_back({false, index, sub, expected, size, mask});
  };
  r(0x1000, 0, 0x0192, 0xFFFF, 4);  // device type: profile 402
  w(0x1017, 0, ms(c.drive_heartbeat_period_s), 2);
  w(0x1016, 1,
    c.drive_master_timeout_s > 0.0
        ? (static_cast<uint32_t>(c.master_node_id) << 16) | ms(c.drive_master_timeout_s)
        : 0u,
    4);
  w(cia::kTargetVelocity, 0, 0, 4);
  w(cia::kModesOfOperation, 0, static_cast<uint8_t>(cia::kModeProfileVelocity), 1);
  // Each PDO (CiA 301): invalidate, transmission type, clear the mapping, entries, count,
  // valid again.
  std::array<bool, 4> used_rx{}, used_tx{};
  for (const PdoMap& p : kWinchPdos)
  {
    const uint16_t parameter = static_cast<uint16_t>((p.transmit ? 0x1800 : 0x1400) + p.number);
    const uint16_t mapping = static_cast<uint16_t>((p.transmit ? 0x1A00 : 0x1600) + p.number);
    w(parameter, 1, kInvalid | p.cobId(n), 4);
    w(parameter, 2, p.transmission_type, 1);
    w(mapping, 0, 0, 1);
    for (int i = 0; i < p.count; ++i)
    {
      w(mapping, static_cast<uint8_t>(i + 1), p.entries[i].encode(), 4);
    }
    w(mapping, 0, static_cast<uint32_t>(p.count), 1);
    w(parameter, 1, p.cobId(n), 4);
    (p.transmit ? used_tx : used_rx)[p.number] = true;
  }
  for (int i = 0; i < 4; ++i)
  {
    if (!used_rx[i])
      w(static_cast<uint16_t>(0x1400 + i), 1, kInvalid | (canopen::kCobRpdoBase[i] + n), 4);
    if (!used_tx[i])
      w(static_cast<uint16_t>(0x1800 + i), 1, kInvalid | (canopen::kCobTpdoBase[i] + n), 4);
  }
  r(cia::kModesOfOperationDisplay, 0, static_cast<uint8_t>(cia::kModeProfileVelocity), 0xFF, 1);
  return s;
}

Frame makeCommandRpdo(uint8_t node_id, uint16_t controlword, int32_t target_centi_rpm)
{
  const PdoMap& p = kWinchPdos[kRpdoCommand];
  Frame f;
  f.id = p.cobId(node_id);
  f.dlc = static_cast<uint8_t>(p.bytes());
  canopen::putLe(f.data, 0, controlword, 2);
  canopen::putLe(f.data, 2, static_cast<uint32_t>(target_centi_rpm), 4);
  return f;
}

}  // namespace can
}  // namespace cdpr_printer
