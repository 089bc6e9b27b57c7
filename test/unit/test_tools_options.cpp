// The option parser of the tools: strict values, named errors, --help, roslaunch arguments.
#include "tool_options.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

using cdpr_printer::tools::OptionError;
using cdpr_printer::tools::ToolOptions;

namespace
{
struct Parsed
{
  ToolOptions::Outcome outcome;
  std::string out, err;
};

ToolOptions makeOptions()
{
  ToolOptions o("tool", "[options]", "a test tool");
  o.value("rate", "0.5", "a probability").value("count", "a count").value("ids", "node IDs").flag(
      "verbose", "talk");
  return o;
}

Parsed parse(ToolOptions& o, std::vector<const char*> args)
{
  args.insert(args.begin(), "tool");
  std::ostringstream out, err;
  const ToolOptions::Outcome outcome =
      o.parse(static_cast<int>(args.size()), args.data(), out, err);
  return {outcome, out.str(), err.str()};
}
}  // namespace

TEST(ToolOptions, ValuesAreStrict)
{
  ToolOptions o = makeOptions();
  ASSERT_EQ(parse(o, {"--rate", "0.25", "--count=7", "--ids", "3,1,2", "--verbose"}).outcome,
            ToolOptions::Outcome::kRun);
  EXPECT_DOUBLE_EQ(o.number("rate", 0.0, 1.0), 0.25);
  EXPECT_EQ(o.integer("count", 0, 10), 7);
  EXPECT_EQ(o.integerList("ids", 1, 127), (std::vector<long>{3, 1, 2}));
  EXPECT_TRUE(o.flagSet("verbose"));
  EXPECT_TRUE(o.given("rate"));

  for (const char* bad : {"abc", "0.5x", "nan", "inf", "-0.1", "1.5", "", " 0.5", "1e999"})
  {
    ToolOptions p = makeOptions();
    ASSERT_EQ(parse(p, {"--rate", bad}).outcome, ToolOptions::Outcome::kRun);
    EXPECT_THROW(p.number("rate", 0.0, 1.0), OptionError) << bad;
  }
  for (const char* bad : {"abc", "1.0", "-1", "11", "7x", "0x7"})
  {
    ToolOptions p = makeOptions();
    ASSERT_EQ(parse(p, {"--count", bad}).outcome, ToolOptions::Outcome::kRun);
    EXPECT_THROW(p.integer("count", 0, 10), OptionError) << bad;
  }
  for (const char* bad : {"1,1", "1,,2", "1,", ",1", "0", "128", "a,b", ""})
  {
    ToolOptions p = makeOptions();
    ASSERT_EQ(parse(p, {"--ids", bad}).outcome, ToolOptions::Outcome::kRun);
    EXPECT_THROW(p.integerList("ids", 1, 127), OptionError) << bad;
  }
}

TEST(ToolOptions, ErrorsNameTheOptionAndTheValue)
{
  ToolOptions o = makeOptions();
  ASSERT_EQ(parse(o, {"--ids", "1,1"}).outcome, ToolOptions::Outcome::kRun);
  try
  {
    o.integerList("ids", 1, 127);
    ADD_FAILURE();
  }
  catch (const OptionError& e)
  {
    EXPECT_STREQ(e.what(), "--ids = 1,1: 1 is given twice");
  }
  ToolOptions d = makeOptions();
  ASSERT_EQ(parse(d, {}).outcome, ToolOptions::Outcome::kRun);
  EXPECT_DOUBLE_EQ(d.number("rate", 0.0, 1.0), 0.5);
  EXPECT_FALSE(d.given("rate"));
  EXPECT_THROW(d.text("count"), OptionError);
}

TEST(ToolOptions, UnknownMissingRepeatedAndAbbreviatedOptionsAreErrors)
{
  const std::vector<std::vector<const char*>> bad = {
      {"--colour", "red"}, {"--count"}, {"--count", "1", "--count", "2"},
      {"--cou", "1"}, {"stray"}};
  for (const auto& args : bad)
  {
    ToolOptions o = makeOptions();
    const Parsed p = parse(o, args);
    EXPECT_EQ(p.outcome, ToolOptions::Outcome::kError) << args[0] << " " << args.size();
    EXPECT_EQ(ToolOptions::exitStatus(p.outcome), 2);
    EXPECT_NE(p.err.find("tool: "), std::string::npos);
    EXPECT_NE(p.err.find("usage: tool [options]"), std::string::npos);
  }
}

TEST(ToolOptions, HelpPrintsUsageAndRoslaunchArgumentsAreSkipped)
{
  ToolOptions o = makeOptions();
  const Parsed p = parse(o, {"__name:=tool", "--help", "__log:=/tmp/x.log", "a:=b"});
  EXPECT_EQ(p.outcome, ToolOptions::Outcome::kHelp);
  EXPECT_EQ(ToolOptions::exitStatus(p.outcome), 0);
  EXPECT_NE(p.out.find("usage: tool [options]"), std::string::npos);
  EXPECT_NE(p.out.find("--rate"), std::string::npos);
  EXPECT_TRUE(p.err.empty());
}

TEST(ToolOptions, OneLineErrorsLeaveTheUsageToHelp)
{
  ToolOptions o = makeOptions();
  o.oneLineErrors();
  const Parsed p = parse(o, {"--colour", "red"});
  EXPECT_EQ(p.outcome, ToolOptions::Outcome::kError);
  EXPECT_EQ(p.err, "tool: unrecognised option '--colour' (--help lists the options)\n");
  std::ostringstream err;
  EXPECT_EQ(o.fail("--rate = 2: must be a number in [0, 1]", err), 2);
  EXPECT_EQ(err.str(), "tool: --rate = 2: must be a number in [0, 1] (--help lists the options)\n");
}
