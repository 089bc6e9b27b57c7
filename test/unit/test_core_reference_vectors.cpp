// Every vector of the shared reference file (computed by an independent float64 solver on
// the reference geometry) within its own tolerance.
#include "cdpr_printer/core/catenary.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

using namespace cdpr_printer::core;
using nlohmann::json;

namespace
{
std::vector<json> loadVectors(const std::string& op)
{
  std::ifstream in(std::string(CDPR_REFERENCE_DIR) + "/kinematics_vectors.jsonl");
  EXPECT_TRUE(in.good()) << "cannot open the reference vectors in " << CDPR_REFERENCE_DIR;
  std::vector<json> out;
  std::string line;
  while (std::getline(in, line))
  {
    if (line.empty())
    {
      continue;
    }
    json v = json::parse(line);
    if (v["request"]["op"] == op)
    {
      out.push_back(v);
    }
  }
  return out;
}

KinematicsModel referenceModel()
{
  return KinematicsModel::fromGeometry(
      loadGeometryFile(std::string(CDPR_REFERENCE_DIR) + "/geometry.yaml"));
}
}  // namespace

TEST(ReferenceVectors, ShippedGeometryIsTheReference)
{
  const KinematicsModel shipped =
      KinematicsModel::fromGeometry(loadGeometryFile(defaultGeometryPath()));
  const KinematicsModel ref = referenceModel();
  for (int i = 0; i < kNumCables; ++i)
  {
    EXPECT_EQ(shipped.axis_points[i], ref.axis_points[i]);
  }
  EXPECT_EQ(shipped.cable.axial_stiffness_n, ref.cable.axial_stiffness_n);
}

TEST(ReferenceVectors, Cable)
{
  const std::vector<json> vectors = loadVectors("cable");
  ASSERT_GE(vectors.size(), 40u);
  for (const json& v : vectors)
  {
    const json& rq = v["request"];
    const CableParameters cable{rq["EA"].get<double>(), rq["w"].get<double>()};
    const CatenarySolution sol = solveCatenaryTwoPoint(
        rq["span"][0].get<double>(), rq["span"][1].get<double>(), rq["L0"].get<double>(), cable);
    ASSERT_TRUE(sol.ok()) << rq.dump() << ": " << sol.message;
    const double rel = v["tolerance"]["relative"].get<double>();
    const double abs_n = v["tolerance"]["absolute_N"].get<double>();
    const double fx = v["expect"]["Fx"].get<double>();
    const double fz = v["expect"]["Fz"].get<double>();
    EXPECT_NEAR(sol.fx_n, fx, abs_n + rel * std::abs(fx)) << rq.dump();
    EXPECT_NEAR(sol.fz_n, fz, abs_n + rel * std::abs(fz)) << rq.dump();
  }
}

TEST(ReferenceVectors, InverseKinematics)
{
  const KinematicsModel model = referenceModel();
  const std::vector<json> vectors = loadVectors("ik");
  ASSERT_GE(vectors.size(), 20u);
  for (const json& v : vectors)
  {
    const json& rq = v["request"];
    const Eigen::Vector3d b(rq["pose"][0].get<double>(), rq["pose"][1].get<double>(),
                            rq["pose"][2].get<double>());
    const IkResult ik = solveIk(model, b, rq["mass"].get<double>());
    ASSERT_TRUE(ik.ok()) << rq.dump() << ": " << ik.message;
    const json& expected = v["expect"]["solutions"];
    ASSERT_EQ(ik.count, static_cast<int>(expected.size())) << rq.dump();
    const double tol_l = v["tolerance"]["L0_m"].get<double>();
    const double tol_f = v["tolerance"]["force_N"].get<double>();
    const double tol_a = v["tolerance"]["angle_rad"].get<double>();
    for (int s = 0; s < ik.count; ++s)
    {
      const json& e = expected[s];
      const TripletIkSolution& sol = ik.solutions[s];
      for (int k = 0; k < 3; ++k)
      {
        ASSERT_EQ(sol.taut[k], e["taut"][k].get<int>()) << rq.dump();
        const CableState& c = sol.cables[k];
        EXPECT_NEAR(c.l0_m, e["L0"][k].get<double>(), tol_l) << rq.dump() << " cable " << k;
        EXPECT_NEAR(c.fx_n, e["Fx"][k].get<double>(), tol_f) << rq.dump() << " cable " << k;
        EXPECT_NEAR(c.fz_n, e["Fz"][k].get<double>(), tol_f) << rq.dump() << " cable " << k;
        EXPECT_NEAR(c.alpha_rad, e["alpha"][k].get<double>(), tol_a) << rq.dump();
        EXPECT_NEAR(c.gamma_sensor_rad, e["gamma_sensor"][k].get<double>(), tol_a) << rq.dump();
      }
    }
  }
}

TEST(ReferenceVectors, ForwardKinematics)
{
  const KinematicsModel model = referenceModel();
  const std::vector<json> vectors = loadVectors("fk");
  ASSERT_GE(vectors.size(), 10u);
  for (const json& v : vectors)
  {
    const json& rq = v["request"];
    CableArray l0;
    for (int i = 0; i < kNumCables; ++i)
    {
      l0[i] = rq["L0"][i].get<double>();
    }
    const Eigen::Vector3d guess(rq["guess"][0].get<double>(), rq["guess"][1].get<double>(),
                                rq["guess"][2].get<double>());
    const FkResult fk = solveFkFromPose(model, l0, rq["mass"].get<double>(), guess);
    ASSERT_TRUE(fk.ok()) << rq.dump() << ": " << fk.message;
    EXPECT_TRUE(fk.certificate.certified);
    const double tol_p = v["tolerance"]["pose_m"].get<double>();
    const double tol_f = v["tolerance"]["force_N"].get<double>();
    for (int k = 0; k < 3; ++k)
    {
      EXPECT_NEAR(fk.state.b_m(k), v["expect"]["pose"][k].get<double>(), tol_p) << rq.dump();
    }
    for (int i = 0; i < kNumCables; ++i)
    {
      EXPECT_NEAR(fk.state.fx_n[i], v["expect"]["Fx"][i].get<double>(), tol_f) << rq.dump();
      EXPECT_NEAR(fk.state.fz_n[i], v["expect"]["Fz"][i].get<double>(), tol_f) << rq.dump();
    }
    // The certified box must contain the reference root (it is computed independently).
    const Eigen::Vector3d ref(v["expect"]["pose"][0].get<double>(),
                              v["expect"]["pose"][1].get<double>(),
                              v["expect"]["pose"][2].get<double>());
    // Reference values are printed to 17 digits from a solver with residuals < 1e-12.
    EXPECT_LE((fk.state.b_m - ref).lpNorm<Eigen::Infinity>(), fk.certificate.radius_m + 1e-10);
  }
}
