// The cdpr_kinematics request handling (library function) and the binary itself (popen).
#include "kinematics_requests.h"

#include "cdpr_printer/core/config.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

using namespace cdpr_printer;
using nlohmann::json;

namespace
{
core::KinematicsModel model()
{
  return core::KinematicsModel::fromGeometry(core::loadGeometryFile(core::defaultGeometryPath()));
}

json answer(const std::string& line)
{
  return json::parse(tools::handleKinematicsLine(line, model()));
}
}  // namespace

TEST(KinematicsCli, CableRequestMatchesReferenceVector)
{
  // Third cable vector of the reference file.
  const json a = answer(R"({"op": "cable", "span": [1.2602337880453585, -2.1452528283588608],)"
                        R"( "L0": 2.487081619524847, "EA": 706858.3470577034, "w": 0.066708})");
  ASSERT_FALSE(a.contains("error")) << a.dump();
  EXPECT_NEAR(a["Fx"].get<double>(), 136.69149123983422, 1e-4);
  EXPECT_NEAR(a["Fz"].get<double>(), -232.60229857563377, 1e-4);
}

TEST(KinematicsCli, IkAndFkRequests)
{
  const json ik = answer(R"({"op":"ik","pose":[0.2,0.4,1.0],"mass":35})");
  ASSERT_TRUE(ik.contains("solutions")) << ik.dump();
  ASSERT_EQ(ik["solutions"].size(), 2u);
  for (const char* key : {"taut", "L0", "Fx", "Fz", "alpha", "gamma_sensor", "payout"})
  {
    ASSERT_EQ(ik["solutions"][0][key].size(), 3u) << key;
  }
  // FK on the first triplet's lengths, the fourth cable 10 cm longer than in the second.
  const json& s0 = ik["solutions"][0];
  const json& s1 = ik["solutions"][1];
  std::vector<double> l0(4, 0.0);
  for (int k = 0; k < 3; ++k)
  {
    l0[s0["taut"][k].get<int>()] = s0["L0"][k].get<double>();
  }
  for (int k = 0; k < 3; ++k)
  {
    const int c = s1["taut"][k].get<int>();
    if (l0[c] == 0.0)
    {
      l0[c] = s1["L0"][k].get<double>() + 0.1;
    }
  }
  json rq = {{"op", "fk"}, {"L0", l0}, {"mass", 35}, {"guess", {0.22, 0.38, 1.02}}};
  const json fk = answer(rq.dump());
  ASSERT_TRUE(fk.contains("pose")) << fk.dump();
  EXPECT_TRUE(fk["certified"].get<bool>());
  EXPECT_LT(fk["radius"].get<double>(), 1e-9);
  EXPECT_GT(fk["iterations"].get<int>(), 0);
  // The slack cable's ~1 N moves B by micrometres only.
  EXPECT_NEAR(fk["pose"][0].get<double>(), 0.2, 1e-3);
  EXPECT_NEAR(fk["pose"][1].get<double>(), 0.4, 1e-3);
  EXPECT_NEAR(fk["pose"][2].get<double>(), 1.0, 1e-3);
  EXPECT_EQ(fk["Fx"].size(), 4u);
}

TEST(KinematicsCli, ErrorsAreReportedNotThrown)
{
  const std::vector<std::string> bad = {
      "not json",
      "[1,2,3]",
      R"({"op":"teleport"})",
      R"({"pose":[0,0,1]})",
      R"({"op":"ik","pose":[0,0],"mass":30})",
      R"({"op":"ik","pose":[0,0,1],"mass":-3})",
      R"({"op":"ik","pose":[0,0,9],"mass":30})",
      R"({"op":"ik","pose":["a",0,1],"mass":30})",
      R"({"op":"fk","L0":[1,2,3,-4],"mass":30,"guess":[0,0,1]})",
      R"({"op":"cable","span":[1,-1],"L0":0,"EA":7e5,"w":0.07})",
      "{\"op\":\"\xff\"}",
  };
  for (const std::string& line : bad)
  {
    const json a = answer(line);
    EXPECT_TRUE(a.contains("error")) << line << " -> " << a.dump();
    EXPECT_FALSE(a["error"].get<std::string>().empty());
  }
}

TEST(KinematicsCli, BinaryAnswersLineByLineAndGoesOnAfterErrors)
{
  const std::string input = std::string(::testing::TempDir()) + "/cdpr_kinematics_input.jsonl";
  {
    std::ofstream f(input);
    f << R"({"op":"cable","span":[2.0,-1.0],"L0":2.3,"EA":706858.3,"w":0.0667})"
      << "\n"
      << "garbage line\n"
      << "\n"
      << R"({"op":"ik","pose":[0.0,0.3,1.0],"mass":30})"
      << "\n";
  }
  const std::string cmd =
      std::string(CDPR_KINEMATICS_CLI) + " --config " + core::defaultGeometryPath() + " < " + input;
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::vector<json> lines;
  char buffer[65536];
  while (std::fgets(buffer, sizeof(buffer), pipe))
  {
    lines.push_back(json::parse(buffer));
  }
  EXPECT_EQ(pclose(pipe), 0);
  ASSERT_EQ(lines.size(), 3u);  // the empty line is skipped
  EXPECT_TRUE(lines[0].contains("Fx"));
  EXPECT_TRUE(lines[1].contains("error"));
  EXPECT_TRUE(lines[2].contains("solutions"));
}
