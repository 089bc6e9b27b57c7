// sim::Plant: reset at a pose, stepping the winches moves B consistently with the pay-outs,
// powder flow and refill, determinism for a seed.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/plant_config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_support.h"

#include <cmath>
#include <string>

using cdpr_printer::sim::CableArray;
using cdpr_printer::sim::Plant;
using cdpr_printer::sim::PlantConfig;

namespace
{
// B inside the triangle of cables 0, 1, 2 (NW, NE, SE): cable 3 (SW) may be slack.
const Eigen::Vector3d kStart(0.8, 0.5, 1.0);
const CableArray kMotorZero{100.0, -50.0, 0.0, 25.0};
}  // namespace

TEST(SimPlant, ResetAtPoseHoldsThePose)
{
  Plant plant(cdpr_printer::test::referenceGeometry(), cdpr_printer::test::shippedPlantConfig());
  const auto r = plant.resetAtPose(kStart, 3, 0.02, kMotorZero);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT((plant.position() - kStart).norm(), 1e-8);
  EXPECT_TRUE(plant.slack(3));
  EXPECT_EQ(plant.slackestCable(), 3);
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_FALSE(plant.slack(i));
    EXPECT_GT(plant.tensionAtB(i), 50.0);
    // The winch reference: the current motor angle gives the equilibrium pay-out.
    EXPECT_NEAR(plant.payout(i), plant.cable(i).payout_m, 1e-9);
  }
  // Vertical balance: sum Fz = -M g (60 kg load with the shipped 50 kg of powder).
  double fz = 0.0;
  for (int i = 0; i < 4; ++i)
  {
    fz += plant.cable(i).force_world.z();
  }
  EXPECT_NEAR(fz, -plant.loadMass() * cdpr_printer::test::referenceGeometry().gravity_m_per_s2,
              1e-3);
  // Unreachable with that triplet: B outside the triangle of cables 1, 2, 3.
  Plant other(cdpr_printer::test::referenceGeometry(), cdpr_printer::test::shippedPlantConfig());
  EXPECT_FALSE(other.resetAtPose(Eigen::Vector3d(-1.5, 2.0, 1.0), 0, 0.02, kMotorZero).ok());
}

// Paying out the same length on every cable lowers B; the plant's free spans stay consistent
// with the winch pay-outs (free span + wrap + vertical run), and the drum barely swings.
TEST(SimPlant, WinchMotionMovesB)
{
  Plant plant(cdpr_printer::test::referenceGeometry(), cdpr_printer::test::shippedPlantConfig());
  ASSERT_TRUE(plant.resetAtPose(kStart, 3, 0.02, kMotorZero).ok());
  const double red = cdpr_printer::test::referenceGeometry().winch.reduction;
  CableArray motors = kMotorZero;
  // 2 cm of cable per second on each winch, for 2 s at 100 Hz.
  for (int k = 0; k < 200; ++k)
  {
    for (int i = 0; i < 4; ++i)
    {
      motors[i] += 0.02 * 0.01 / (red * plant.effectiveDrumRadius(i));
    }
    const auto s = plant.step(0.01, motors, 0.0);
    ASSERT_TRUE(s.ok) << s.message;
    ASSERT_TRUE(s.solved);
  }
  EXPECT_NEAR(plant.time(), 2.0, 1e-9);
  for (int i = 0; i < 4; ++i)
  {
    EXPECT_NEAR(plant.payout(i) - 0.0, plant.cable(i).payout_m, 1e-6);
  }
  // Paying out ~4 cm on all cables drops B (a few cm) and keeps x, y within a few cm.
  EXPECT_LT(plant.position().z(), kStart.z() - 0.01);
  EXPECT_GT(plant.position().z(), kStart.z() - 0.15);
  // Velocity from filtered differences: downwards, of the order of the cable rate.
  EXPECT_LT(plant.velocity().z(), -0.005);
  EXPECT_GT(plant.velocity().z(), -0.1);
  // Slow motion: the pendulum stays within a fraction of a degree of the vertical.
  EXPECT_LT(plant.drumTilt(), 0.5 * M_PI / 180.0);
  // A fresh free-span equilibrium at the plant's free spans gives the same B.
  cdpr_printer::sim::EquilibriumSolver check(cdpr_printer::test::referenceGeometry(),
                                             cdpr_printer::test::shippedPlantConfig().chain);
  CableArray l0{};
  for (int i = 0; i < 4; ++i)
  {
    l0[i] = plant.freeLength(i);
  }
  const auto r = check.solveFreeSpans(l0, plant.loadMass(),
                                      plant.position() + Eigen::Vector3d(0.02, -0.02, 0.02));
  ASSERT_TRUE(r.ok());
  EXPECT_LT((r.pose - plant.position()).norm(), 1e-6);
  // Sensor view of the plant.
  cdpr_printer::sim::DrumKinematics k;
  plant.fillDrumKinematics(&k);
  EXPECT_EQ(k.pose.b_world, plant.position());
  EXPECT_NEAR(k.cables[0].tangent_world.norm(), 1.0, 1e-12);
  EXPECT_GT(k.cables[0].tangent_world.z(), 0.0);
  EXPECT_TRUE(k.cables[3].slack);
}

// Powder: valve 0.5 for 20 s at the shipped flow removes 0.5 * flow * 20 kg exactly; a closed
// valve removes nothing; the load of the equilibrium follows (B rises as the cables unload);
// refill restores the capacity.
TEST(SimPlant, PowderFlowAndRefill)
{
  const PlantConfig c = cdpr_printer::test::shippedPlantConfig();
  Plant plant(cdpr_printer::test::referenceGeometry(), c);
  ASSERT_TRUE(plant.resetAtPose(kStart, 3, 0.02, kMotorZero).ok());
  const double m0 = plant.powderMass();
  const double z0 = plant.position().z();
  for (int k = 0; k < 100; ++k)
  {
    ASSERT_TRUE(plant.step(0.01, kMotorZero, 0.0).ok);
  }
  EXPECT_DOUBLE_EQ(plant.powderMass(), m0);
  for (int k = 0; k < 2000; ++k)
  {
    ASSERT_TRUE(plant.step(0.01, kMotorZero, 0.5).ok);
  }
  EXPECT_NEAR(m0 - plant.powderMass(), 0.5 * c.powder.flow_rate_kg_per_s * 20.0, 1e-9);
  // Lighter load, same pay-outs: the taut cables stretch less, B goes up (a few µm per kg:
  // stiffness ~1e5 N/m; 0.1 kg -> ~1e-5 m).
  EXPECT_GT(plant.position().z(), z0 + 1e-7);
  plant.refill();
  EXPECT_DOUBLE_EQ(plant.powderMass(),
                   cdpr_printer::test::referenceGeometry().platform.powder_capacity_kg);
  plant.refill(12.5);
  EXPECT_DOUBLE_EQ(plant.powderMass(), 12.5);
  // Empty drum: the mass stops at zero.
  plant.refill(0.01);
  for (int k = 0; k < 300; ++k)
  {
    plant.step(0.01, kMotorZero, 1.0);
  }
  EXPECT_EQ(plant.powderMass(), 0.0);
  EXPECT_DOUBLE_EQ(plant.loadMass(),
                   cdpr_printer::test::referenceGeometry().platform.empty_mass_kg);
}

TEST(SimPlant, DeterministicForASeed)
{
  auto run = [](std::uint64_t seed, Eigen::Vector3d* b, Eigen::Quaterniond* q, double* radius)
  {
    PlantConfig c = cdpr_printer::test::shippedPlantConfig();
    c.seed = seed;
    Plant plant(cdpr_printer::test::referenceGeometry(), c);
    ASSERT_TRUE(plant.resetAtPose(kStart, 3, 0.02, kMotorZero).ok());
    CableArray motors = kMotorZero;
    for (int k = 0; k < 300; ++k)
    {
      motors[0] += 0.3 * std::sin(0.01 * k);
      motors[1] -= 0.2;
      motors[2] += 0.1;
      plant.step(0.01, motors, 0.3);
    }
    *b = plant.position();
    *q = plant.drumAttitude();
    *radius = plant.effectiveDrumRadius(1);
  };
  Eigen::Vector3d b1, b2, b3;
  Eigen::Quaterniond q1, q2, q3;
  double r1, r2, r3;
  run(5, &b1, &q1, &r1);
  run(5, &b2, &q2, &r2);
  run(6, &b3, &q3, &r3);
  EXPECT_EQ(b1, b2);
  EXPECT_EQ(q1.coeffs(), q2.coeffs());
  EXPECT_EQ(r1, r2);
  // Another seed: other coils and yaw.
  EXPECT_NE(r1, r3);
  EXPECT_NE(q1.coeffs(), q3.coeffs());
}

TEST(SimPlant, RejectsBadInput)
{
  Plant plant(cdpr_printer::test::referenceGeometry(), cdpr_printer::test::shippedPlantConfig());
  EXPECT_FALSE(plant.step(0.01, kMotorZero, 0.0).ok);  // not reset
  ASSERT_TRUE(plant.resetAtPose(kStart, 3, 0.02, kMotorZero).ok());
  const Eigen::Vector3d b = plant.position();
  CableArray bad = kMotorZero;
  bad[2] = std::nan("");
  EXPECT_FALSE(plant.step(0.01, bad, 0.0).ok);
  EXPECT_FALSE(plant.step(-0.01, kMotorZero, 0.0).ok);
  EXPECT_FALSE(plant.step(0.01, kMotorZero, std::nan("")).ok);
  EXPECT_EQ(plant.position(), b);
  EXPECT_EQ(plant.time(), 0.0);
}

TEST(SimPlantConfig, RejectsBadValues)
{
  const std::string good =
      "plant:\n  seed: 1\n"
      "  chain: {segments: 20, slack_tension_threshold_n: 10, position_tolerance_m: 1e-10,\n"
      "          force_tolerance_n: 1e-3, max_evaluations: 400, max_pulley_iterations: 30,\n"
      "          pulley_tolerance_m: 1e-7}\n"
      "  coiling: {cable_length: 40, layer_fill: 0.55, layer_turns_spread: 0.3, "
      "layer_pitch_factor: 0.87,\n"
      "            layer_pitch_spread: 0.3, layer_bulge_max: 0.3, climb_turns: 1}\n"
      "  drum: {swing_damping_ratio: 0.03, yaw_amplitude_deg: 3, yaw_period_s: 90,\n"
      "         yaw_response_time_s: 3, powder_bulk_density: 1500, integrator_step_s: 0.002}\n"
      "  powder: {flow_rate: 0.01, initial_mass: 50}\n"
      "  equilibrium_every_n_steps: 1\n  motion_filter_time_constant_s: 0.03\n";
  auto load = [](const std::string& text)
  {
    return cdpr_printer::sim::loadPlantConfigString(text, "t.yaml",
                                                    cdpr_printer::test::referenceGeometry());
  };
  EXPECT_NO_THROW(load(good));
  auto with = [&](const std::string& from, const std::string& to)
  {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  using cdpr_printer::core::ConfigError;
  EXPECT_THROW(load(with("segments: 20", "segments: 1")), ConfigError);
  // More cable than the winch capacity (250 m), more powder than the drum holds (50 kg).
  EXPECT_THROW(load(with("cable_length: 40", "cable_length: 400")), ConfigError);
  EXPECT_THROW(load(with("initial_mass: 50", "initial_mass: 51")), ConfigError);
  try
  {
    load(with("flow_rate: 0.01", "flow_rate: -1"));
    FAIL();
  }
  catch (const ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("plant.powder.flow_rate"), std::string::npos) << e.what();
  }
}

TEST(SimPlantConfig, RejectsUnknownAndDuplicateKeys)
{
  const std::string shipped = cdpr_printer::test::shippedConfig("sim/plant.yaml");
  std::ifstream in(shipped);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string good = buffer.str();
  auto load = [](const std::string& text)
  {
    return cdpr_printer::sim::loadPlantConfigString(text, "t.yaml",
                                                    cdpr_printer::test::referenceGeometry());
  };
  auto with = [&](const std::string& from, const std::string& to)
  {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  using cdpr_printer::core::ConfigError;
  EXPECT_NO_THROW(load(good));
  try
  {
    load(with("    climb_turns:", "    climb_turn: 2\n    climb_turns:"));
    FAIL() << "misspelt key accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.key(), "plant.coiling.climb_turn");
    EXPECT_NE(e.reason().find("did you mean \"climb_turns\""), std::string::npos) << e.what();
  }
  try
  {
    load(with("    layer_fill: 0.40", "    layer_fill: 0.40\n    layer_fill: 0.9"));
    FAIL() << "duplicate key accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.key(), "plant.coiling.layer_fill");
    EXPECT_NE(e.reason().find("duplicate"), std::string::npos);
  }
  EXPECT_THROW(load(with("  seed: 20240611", "  seed: \"20240611\"")), ConfigError);
}
