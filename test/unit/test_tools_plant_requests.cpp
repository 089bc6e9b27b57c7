// Requests of cdpr_plant against the real equilibrium solver: physically impossible answers
// are errors naming the limit; a non-converged solve carries no forces; bad fields are named.
#include "plant_requests.h"

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/equilibrium.h"
#include "cdpr_printer/sim/plant_config.h"

#include "test_support.h"

#include <gtest/gtest.h>

using cdpr_printer::test::referenceGeometry;
using cdpr_printer::test::shippedPlantConfig;
using nlohmann::json;
namespace tools = cdpr_printer::tools;
namespace sim = cdpr_printer::sim;

namespace
{
json answer(sim::EquilibriumSolver* solver, const std::string& line)
{
  return json::parse(tools::plantServer(solver).answerLine(line));
}
}  // namespace

TEST(PlantRequests, ImpossibleEquilibriaAreErrorsNamingTheLimit)
{
  sim::EquilibriumSolver solver(referenceGeometry(), shippedPlantConfig().chain);
  const json above = answer(&solver, R"({"op":"equilibrium","L0":[1,1,1,1],"mass":35})");
  EXPECT_NE(above.value("error", "").find("cable.max_tension"), std::string::npos) << above;
  EXPECT_FALSE(above.contains("Fx"));
  const json heavy =
      answer(&solver, R"({"op":"equilibrium","L0":[3.5,3.5,3.5,3.5],"mass":1e6})");
  EXPECT_NE(heavy.value("error", "").find("platform.mass_range [10, 60] kg"), std::string::npos)
      << heavy;
  EXPECT_FALSE(heavy.contains("pose"));
}

TEST(PlantRequests, NonConvergedAnswersCarryNoForces)
{
  sim::ChainConfig chain = shippedPlantConfig().chain;
  chain.max_evaluations = 10;
  chain.max_pulley_iterations = 1;
  chain.force_tolerance_n = 1e-9;
  sim::EquilibriumSolver solver(referenceGeometry(), chain);
  const json a =
      answer(&solver, R"({"op":"equilibrium","L0":[3.2,3.4,3.6,3.9],"mass":35,"guess":[1,1,1.5]})");
  ASSERT_TRUE(a.contains("error")) << a;
  EXPECT_NE(a.value("error", "").find("not converged"), std::string::npos) << a;
  for (const char* key : {"Fx", "Fz", "tensions", "slack", "pose"})
  {
    EXPECT_FALSE(a.contains(key)) << key;
  }
}

TEST(PlantRequests, FieldErrorsNameTheKey)
{
  sim::EquilibriumSolver solver(referenceGeometry(), shippedPlantConfig().chain);
  EXPECT_EQ(answer(&solver, R"({"op":"equilibrium","L0":[1,1,1,1],"mass":"35"})")["error"],
            "\"mass\" must be a number, not \"35\"");
  EXPECT_EQ(answer(&solver, R"({"op":"equilibrium","L0":[1,"a",1,1],"mass":35})")["error"],
            "\"L0\"[1] must be a number, not \"a\"");
  EXPECT_EQ(answer(&solver, R"({"op":"equilibrium","L0":[1,1,1],"mass":35})")["error"],
            "\"L0\" must be an array of 4 numbers, not [1,1,1]");
  EXPECT_EQ(answer(&solver, R"({"op":"equilibrium","mass":35})")["error"],
            "missing \"L0\" (free spans) or \"payout\" (A0 to B)");
  EXPECT_EQ(answer(&solver, R"({"L0":[1,1,1,1],"mass":35})")["error"],
            "missing \"op\" (one of: equilibrium)");
  EXPECT_EQ(answer(&solver, R"({"op":"ik"})")["error"], "unknown op \"ik\" (one of: equilibrium)");
  EXPECT_EQ(answer(&solver, R"([1,2])")["error"], "request must be a JSON object, not array");
  const json bad_utf8 = answer(&solver, "{\"op\":\"equilibrium\",\"mass\":\"\xff\"}");
  EXPECT_NE(bad_utf8.value("error", "").find("malformed JSON"), std::string::npos);
}
