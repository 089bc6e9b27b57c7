// The geometry loader: the shipped file loads with its numbers, and every kind of
// bad file fails with the file, the key, the value and the reason.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <fstream>
#include <sstream>
#include <string>

namespace cdpr_printer
{
namespace core
{
namespace
{
std::string readFile(const std::string& path)
{
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

const std::string kReferencePath = std::string(CDPR_CONFIG_DIR) + "/geometry/reference.yaml";

// Replaces the first occurrence of `from` in the reference file by `to`.
std::string edited(const std::string& from, const std::string& to)
{
  std::string text = readFile(kReferencePath);
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test edit target not found: " << from;
  if (pos != std::string::npos)
  {
    text.replace(pos, from.size(), to);
  }
  return text;
}

// Loads `text` and returns the ConfigError it must raise.
ConfigError expectRejected(const std::string& text)
{
  try
  {
    loadGeometryString(text, "broken.yaml");
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.file(), "broken.yaml");
    EXPECT_NE(std::string(e.what()).find("broken.yaml"), std::string::npos);
    return e;
  }
  ADD_FAILURE() << "file was accepted";
  return ConfigError("", "", "", "");
}

TEST(GeometryConfig, ReferenceFileLoadsWithItsNumbers)
{
  const Geometry g = loadGeometryFile(kReferencePath);
  EXPECT_DOUBLE_EQ(g.gravity_m_per_s2, 9.81);
  EXPECT_NEAR(g.cable.axial_stiffness_n, 706858.3470577034, 1e-6);
  EXPECT_NEAR(g.cable.weight_per_length_n_per_m, 0.066708, 1e-12);
  EXPECT_DOUBLE_EQ(g.pulley_radius_m, 0.0375);
  EXPECT_EQ(g.cables[0].name, "cable1");
  EXPECT_EQ(g.cables[3].name, "cable4");
  EXPECT_TRUE(g.cables[2].pulley_axis_point.isApprox(Eigen::Vector3d(2.40, -2.60, 4.20)));
  EXPECT_TRUE(g.cables[1].winch_point.isApprox(Eigen::Vector3d(2.40, 2.90, 0.40)));
  EXPECT_DOUBLE_EQ(g.winch.reduction, 0.0087145969);
  EXPECT_EQ(g.winch.encoder_counts_per_motor_turn, 4096);
  EXPECT_DOUBLE_EQ(g.motor.max_speed_rpm, 4000.0);
  EXPECT_DOUBLE_EQ(g.platform.cable_sensor_distance_m, 0.20);
  EXPECT_TRUE(g.platform.lidar_vertical.position_m.isApprox(Eigen::Vector3d(0.22, 0.0, -0.45)));
  EXPECT_NEAR(g.walls.north.normal.norm(), 1.0, 1e-12);
  EXPECT_NEAR(g.walls.west.signedDistance(Eigen::Vector3d(-2.60, 0.0, 1.0)), 0.0, 1e-2);
  EXPECT_DOUBLE_EQ(g.walls.east_window.depth_m, 0.05);
  EXPECT_DOUBLE_EQ(g.workspace.nominal_height_m, 1.0);
  EXPECT_TRUE(g.workspace.contains(Eigen::Vector3d(0.0, 0.0, 1.0)));
  EXPECT_FALSE(g.workspace.contains(Eigen::Vector3d(0.0, 0.0, 2.5)));
  EXPECT_EQ(defaultGeometryPath().substr(defaultGeometryPath().size() - 23),
            "geometry/reference.yaml");
}

TEST(GeometryConfig, MissingKeyNamesTheKey)
{
  const ConfigError e = expectRejected(edited("  radius: 0.0375", "  rayon: 0.0375"));
  EXPECT_EQ(e.key(), "pulley.radius");
  EXPECT_EQ(e.value(), "(missing)");
}

TEST(GeometryConfig, NegativeRadiusIsRejected)
{
  const ConfigError e = expectRejected(edited("radius: 0.0375", "radius: -0.0375"));
  EXPECT_EQ(e.key(), "pulley.radius");
  EXPECT_EQ(e.value(), "-0.0375");
  EXPECT_NE(e.reason().find("must be in"), std::string::npos);
}

TEST(GeometryConfig, WrongTypeIsRejected)
{
  const ConfigError e = expectRejected(edited("young_modulus: 1.0e+11", "young_modulus: stiff"));
  EXPECT_EQ(e.key(), "cable.young_modulus");
  EXPECT_EQ(e.value(), "stiff");
}

TEST(GeometryConfig, NonFiniteValueIsRejected)
{
  const ConfigError e = expectRejected(edited("gravity: 9.81", "gravity: .nan"));
  EXPECT_EQ(e.key(), "gravity");
  EXPECT_NE(e.reason().find("finite"), std::string::npos);
}

TEST(GeometryConfig, PulleyBelowWinchIsRejected)
{
  const ConfigError e = expectRejected(edited("A: [ 2.40,  2.90, 4.20], A0: [ 2.40,  2.90, 0.40]",
                                              "A: [ 2.40,  2.90, 0.20], A0: [ 2.40,  2.90, 0.40]"));
  EXPECT_EQ(e.key(), "cables[1].A");
  EXPECT_NE(e.reason().find("above its winch"), std::string::npos);
}

TEST(GeometryConfig, FewerThanFourCablesIsRejected)
{
  const ConfigError e = expectRejected(edited(
      "  - {name: cable4, A: [-2.40, -2.60, 4.20], A0: [-2.40, -2.60, 0.40]}   # south-west", ""));
  EXPECT_EQ(e.key(), "cables");
  EXPECT_EQ(e.value(), "3 cables");
}

TEST(GeometryConfig, DuplicateCableNameIsRejected)
{
  const ConfigError e = expectRejected(edited("name: cable2", "name: cable1"));
  EXPECT_EQ(e.key(), "cables[1].name");
}

TEST(GeometryConfig, WorkspaceOutsideTheWallsIsRejected)
{
  const ConfigError e = expectRejected(edited("x: [-1.80, 1.80]", "x: [-2.70, 1.80]"));
  EXPECT_EQ(e.key(), "workspace");
  EXPECT_NE(e.value().find("-2.7"), std::string::npos);
  EXPECT_NE(e.reason().find("WEST"), std::string::npos);
}

TEST(GeometryConfig, WorkspaceAbovePulleysIsRejected)
{
  const ConfigError e = expectRejected(edited("z: [0.60, 1.80]", "z: [0.80, 4.50]"));
  EXPECT_EQ(e.key(), "workspace");
  EXPECT_NE(e.reason().find("below the pulley"), std::string::npos);
}

TEST(GeometryConfig, NonUnitWallNormalIsRejected)
{
  const ConfigError e =
      expectRejected(edited("normal: [ 1.0,    0.0015, 0.0]", "normal: [ 2.0,    0.0015, 0.0]"));
  EXPECT_EQ(e.key(), "walls.WEST.normal");
}

TEST(GeometryConfig, IntervalOrderIsChecked)
{
  const ConfigError e = expectRejected(edited("y: [-1.80, 2.20]", "y: [2.20, -1.80]"));
  EXPECT_EQ(e.key(), "workspace.y");
}

TEST(GeometryConfig, MissingFileAndSyntaxErrorAreReported)
{
  EXPECT_THROW(loadGeometryFile("/nonexistent/geometry.yaml"), ConfigError);
  const ConfigError e = expectRejected("cable: [unclosed");
  EXPECT_EQ(e.key(), "(file)");
  EXPECT_NE(e.reason().find("syntax"), std::string::npos);
}

TEST(GeometryConfig, ReferenceFileGetsTheDefaultLimits)
{
  const Geometry g = loadGeometryFile(kReferencePath);
  EXPECT_DOUBLE_EQ(g.cable.max_tension_n, kDefaultMaxTensionN);
  EXPECT_DOUBLE_EQ(g.platform.min_load_mass_kg, 10.0);
  EXPECT_DOUBLE_EQ(g.platform.max_load_mass_kg, 60.0);
}

TEST(GeometryConfig, OptionalLimitsAreReadAndChecked)
{
  const Geometry g = loadGeometryString(
      edited("  linear_density: 6.8e-3    # kg/m",
             "  linear_density: 6.8e-3\n  max_tension: 1500") +
          "",
      "limits.yaml");
  EXPECT_DOUBLE_EQ(g.cable.max_tension_n, 1500.0);
  const Geometry m = loadGeometryString(
      edited("  empty_mass: 10.0          # kg", "  empty_mass: 10.0\n  mass_range: [5, 80]"),
      "mass.yaml");
  EXPECT_DOUBLE_EQ(m.platform.min_load_mass_kg, 5.0);
  EXPECT_DOUBLE_EQ(m.platform.max_load_mass_kg, 80.0);
  EXPECT_EQ(expectRejected(edited("  linear_density: 6.8e-3    # kg/m",
                                  "  linear_density: 6.8e-3\n  max_tension: -1"))
                .key(),
            "cable.max_tension");
  EXPECT_EQ(expectRejected(edited("  empty_mass: 10.0          # kg",
                                  "  empty_mass: 10.0\n  mass_range: [0, 80]"))
                .key(),
            "platform.mass_range");
}

TEST(GeometryConfig, UnknownKeyIsRejectedWithAHint)
{
  const ConfigError e = expectRejected("gravty: 9.81\n" + readFile(kReferencePath));
  EXPECT_EQ(e.key(), "gravty");
  EXPECT_EQ(e.value(), "9.81");
  EXPECT_NE(e.reason().find("unknown key"), std::string::npos);
  EXPECT_NE(e.reason().find("did you mean \"gravity\""), std::string::npos);
  const ConfigError nested =
      expectRejected(edited("  drum_width: 0.060", "  drum_widht: 0.060\n  drum_width: 0.060"));
  EXPECT_EQ(nested.key(), "winch.drum_widht");
  const ConfigError in_sequence = expectRejected(
      edited("{name: cable1,", "{name: cable1, colour: red,"));
  EXPECT_EQ(in_sequence.key(), "cables[0].colour");
}

TEST(GeometryConfig, DuplicateKeyIsRejected)
{
  const ConfigError e = expectRejected(edited("gravity: 9.81", "gravity: 9.81\ngravity: 9.78"));
  EXPECT_EQ(e.key(), "gravity");
  EXPECT_NE(e.reason().find("duplicate key"), std::string::npos);
  EXPECT_NE(e.value().find("line"), std::string::npos);
  const ConfigError nested =
      expectRejected(edited("radius: 0.0375", "radius: 0.0375\n  radius: 0.05"));
  EXPECT_EQ(nested.key(), "pulley.radius");
}

TEST(GeometryConfig, QuotedNumberIsRejected)
{
  const ConfigError e = expectRejected(edited("gravity: 9.81", "gravity: \"9.81\""));
  EXPECT_EQ(e.key(), "gravity");
  EXPECT_NE(e.reason().find("quoted"), std::string::npos);
  const ConfigError in_vector =
      expectRejected(edited("A: [-2.40,  2.90, 4.20]", "A: [-2.40,  '2.90', 4.20]"));
  EXPECT_EQ(in_vector.key(), "cables[0].A");
  EXPECT_NE(in_vector.reason().find("quoted"), std::string::npos);
}

TEST(GeometryConfig, TwoCablesOnOnePulleyAreRejected)
{
  const ConfigError e =
      expectRejected(edited("{name: cable2, A: [ 2.40,  2.90, 4.20], A0: [ 2.40,  2.90, 0.40]}",
                            "{name: cable2, A: [-2.40,  2.90, 4.20], A0: [-2.40,  2.90, 0.40]}"));
  EXPECT_EQ(e.key(), "cables[1].A");
  EXPECT_NE(e.reason().find("cable1"), std::string::npos);
}

TEST(GeometryConfig, WinchNotBelowItsPulleyIsRejected)
{
  const ConfigError e =
      expectRejected(edited("A0: [-2.40,  2.90, 0.40]", "A0: [-2.30,  2.90, 0.40]"));
  EXPECT_EQ(e.key(), "cables[0].A0");
  EXPECT_NE(e.reason().find("directly below A"), std::string::npos);
  // Within the tolerance the file loads.
  EXPECT_NO_THROW(loadGeometryString(
      edited("A0: [-2.40,  2.90, 0.40]", "A0: [-2.399,  2.90, 0.40]"),
                                     "ok.yaml"));
}

TEST(GeometryConfig, PulleyOutsideTheWallsIsRejected)
{
  const ConfigError e =
      expectRejected(edited("A: [-2.40,  2.90, 4.20], A0: [-2.40,  2.90, 0.40]",
                            "A: [-99.40,  2.90, 4.20], A0: [-99.40,  2.90, 0.40]"));
  EXPECT_EQ(e.key(), "cables[0].A");
  EXPECT_NE(e.reason().find("WEST"), std::string::npos);
  const ConfigError north =
      expectRejected(edited("A: [ 2.40,  2.90, 4.20], A0: [ 2.40,  2.90, 0.40]",
                            "A: [ 2.40,  3.14, 4.20], A0: [ 2.40,  3.14, 0.40]"));
  EXPECT_EQ(north.key(), "cables[1].A");
  EXPECT_NE(north.reason().find("NORTH"), std::string::npos);
}

TEST(GeometryConfig, PayoutBeyondDrumCapacityIsRejected)
{
  const ConfigError e =
      expectRejected(edited("A: [-2.40,  2.90, 4.20]", "A: [-2.40,  2.90, 1000]"));
  EXPECT_EQ(e.key(), "cables[0].A");
  EXPECT_NE(e.reason().find("winch.capacity"), std::string::npos);
  EXPECT_NE(e.reason().find("pay-out up to 199"), std::string::npos);
}

TEST(GeometryConfig, DirectoryAsFileNamesThePath)
{
  try
  {
    loadGeometryFile(CDPR_CONFIG_DIR);
    ADD_FAILURE() << "a directory was accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.file(), CDPR_CONFIG_DIR);
    EXPECT_NE(std::string(e.what()).find(CDPR_CONFIG_DIR), std::string::npos);
    EXPECT_NE(e.reason().find("directory"), std::string::npos);
  }
}

TEST(YamlReader, UnknownKeysOfOtherLoaders)
{
  const YamlReader r =
      YamlReader::fromString("a: 1\nsub: {b: 2, c: 3}\nlist: [{d: 4}]\n", "t.yaml");
  EXPECT_EQ(r.number("a"), 1.0);
  EXPECT_EQ(r.child("sub").number("b"), 2.0);
  EXPECT_FALSE(r.child("sub").has("e"));
  EXPECT_EQ(r.sequence("list")[0].number("d"), 4.0);
  try
  {
    r.rejectUnknownKeys();
    ADD_FAILURE() << "sub.c was not reported";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.key(), "sub.c");
    EXPECT_EQ(e.value(), "3");
  }
  EXPECT_EQ(r.child("sub").number("c"), 3.0);
  EXPECT_NO_THROW(r.rejectUnknownKeys());
  EXPECT_THROW(YamlReader::fromString("a: 1\nb: {x: 1, x: 2}\n", "t.yaml"), ConfigError);
}

TEST(YamlReader, IntegerAndDefaults)
{
  const YamlReader r = YamlReader::fromString("a: 3\nb: 2.5\nc: true\n", "t.yaml");
  EXPECT_EQ(r.integer("a", 0, 10), 3);
  EXPECT_THROW(r.integer("b", 0, 10), ConfigError);
  EXPECT_THROW(r.integer("a", 4, 10), ConfigError);
  EXPECT_EQ(r.integer("missing", 0, 10, 7), 7);
  EXPECT_DOUBLE_EQ(r.number("missing", 1.5), 1.5);
  EXPECT_TRUE(r.boolean("c"));
  EXPECT_THROW(r.boolean("a"), ConfigError);
  EXPECT_EQ(formatNumber(0.1), "0.1");
  EXPECT_EQ(formatNumber(10.0), "10");
  EXPECT_EQ(formatNumber(3000.0), "3000");
  EXPECT_EQ(formatNumber(-250.0), "-250");
  EXPECT_EQ(formatNumber(1e-7), "1e-07");
  EXPECT_EQ(formatNumber(1e20), "1e+20");
}

TEST(YamlReader, AssigningAReaderRebindsItAndLeavesTheFileAlone)
{
  // YAML::Node's assignment writes through to the node it refers to; a reader's must not:
  // `section = root.child(...)` once turned the file's root into that section.
  const YamlReader root = YamlReader::fromString("a: {x: 1}\nb: {y: 2}\n", "t.yaml");
  YamlReader section = root;
  section = root.child("a");
  EXPECT_DOUBLE_EQ(section.number("x"), 1.0);
  ASSERT_TRUE(root.has("b"));
  section = root.child("b");
  EXPECT_DOUBLE_EQ(section.number("y"), 2.0);
  EXPECT_TRUE(root.has("a"));
  EXPECT_EQ(section.keyPath("y"), "b.y");
}

// Nested aliases: `levels` levels of ten, 10^levels values once expanded.
std::string aliasBomb(int levels)
{
  std::string text = "bomb:\n  l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int level = 1; level < levels; ++level)
  {
    const std::string name = "l" + std::to_string(level);
    const std::string alias = "*l" + std::to_string(level - 1);
    text += "  " + name + ": &" + name + " [" + alias;
    for (int k = 1; k < 10; ++k)
    {
      text += ", " + alias;
    }
    text += "]\n";
  }
  return text;
}

ConfigError parseError(const std::string& text)
{
  try
  {
    YamlReader::fromString(text, "t.yaml");
  }
  catch (const ConfigError& e)
  {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text.substr(0, 200);
  return ConfigError("", "", "", "");
}

TEST(YamlReader, AliasesAreCountedExpandedAndCyclesRefused)
{
  // A million values behind a few lines: refused while parsing, where the alias is.
  const ConfigError bomb = parseError("a: 1\n" + aliasBomb(6));
  EXPECT_EQ(bomb.file(), "t.yaml");
  EXPECT_EQ(bomb.key(), "bomb.l5[0]");
  EXPECT_EQ(bomb.value(), "line 8");
  EXPECT_NE(bomb.reason().find("more than 200000 values"), std::string::npos) << bomb.what();
  // Ordinary aliases stay as they were: a shared section.
  const YamlReader r = YamlReader::fromString(
      "base: &base {x: 1, y: 2}\ncopy: *base\n" + aliasBomb(4), "t.yaml");
  EXPECT_DOUBLE_EQ(r.child("copy").number("y"), 2.0);
  EXPECT_EQ(r.child("bomb").sequence("l3").size(), 10u);
  // An alias inside what it names would make every walk over the tree endless.
  const ConfigError cycle = parseError("a: &a [1, *a]\n");
  EXPECT_EQ(cycle.key(), "a[1]");
  EXPECT_NE(cycle.reason().find("cycle"), std::string::npos) << cycle.what();
  const ConfigError map_cycle = parseError("a: &m {b: {c: *m}}\n");
  EXPECT_EQ(map_cycle.key(), "a.b.c");
}

TEST(YamlReader, OversizedFilesAndDocumentsAreRefusedBeforeWalkingThem)
{
  const ConfigError big = parseError("a: \"" + std::string(5u << 20, 'x') + "\"\n");
  EXPECT_EQ(big.key(), "(file)");
  EXPECT_NE(big.reason().find("too long for a configuration file"), std::string::npos);
  const std::string path = ::testing::TempDir() + "cdpr_big_config.yaml";
  {
    std::ofstream out(path);
    out << "a: [";
    for (int i = 0; i < 2500000; ++i)
    {
      out << "1,";
    }
    out << "1]\n";
  }
  try
  {
    YamlReader::fromFile(path);
    ADD_FAILURE() << "accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.value(), "5000007 bytes");
    EXPECT_NE(e.reason().find("at most 4194304 bytes"), std::string::npos) << e.what();
  }
  // 300000 values in a small file: refused at the 200001st (the map, its key and the list
  // come first).
  std::string many = "a: [";
  for (int i = 0; i < 300000; ++i)
  {
    many += "1,";
  }
  const ConfigError values = parseError(many + "1]\n");
  EXPECT_EQ(values.key(), "a[199997]");
  // A long value quoted in an error is cut: the start says which one it is.
  const YamlReader r = YamlReader::fromString("a: {b: [" + std::string(3000, '7') + "]}\n", "t.yaml");
  try
  {
    r.rejectUnknownKeys();
    ADD_FAILURE() << "a was not reported";
  }
  catch (const ConfigError& e)
  {
    EXPECT_LT(e.value().size(), 250u);
    EXPECT_EQ(e.value().substr(0, 6), "{b: [7");
  }
}

TEST(YamlReader, DuplicateKeysNameBothLines)
{
  const ConfigError e = parseError("a: 1\nsub:\n  x: 1\n  y: 2\n  x: 3\n");
  EXPECT_EQ(e.key(), "sub.x");
  EXPECT_EQ(e.value(), "line 5");
  EXPECT_EQ(e.reason(), "duplicate key (first at line 3)");
  const ConfigError in_list = parseError("l:\n  - {p: 1, p: 2}\n");
  EXPECT_EQ(in_list.key(), "l[0].p");
}

TEST(YamlReader, NumbersAreStrictInVectorsAndSequences)
{
  const YamlReader r =
      YamlReader::fromString("v: [1, \"2\", 3]\npts: [[1, 2], [3, '4'], [5, .nan]]\n", "t.yaml");
  EXPECT_THROW(r.vector("v", 3), ConfigError);
  const std::vector<YamlReader> pts = r.sequence("pts");
  EXPECT_EQ(pts[0].asVector(2), Eigen::Vector2d(1, 2));
  try
  {
    pts[1].asVector(2);
    ADD_FAILURE() << "a quoted '4' was read";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.key(), "pts[1]");
    EXPECT_EQ(e.reason(), "element 1 must be a number, not a quoted string");
  }
  EXPECT_THROW(pts[2].asVector(2), ConfigError);
  EXPECT_THROW(pts[0].asVector(3), ConfigError);
}

}  // namespace
}  // namespace core
}  // namespace cdpr_printer
