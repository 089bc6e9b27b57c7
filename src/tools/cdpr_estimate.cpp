// cdpr_estimate: the estimators on the command line.
//   cdpr_estimate [--config GEOMETRY.yaml] [--estimation ESTIMATION.yaml]
// One JSON request per line on stdin, one JSON answer per line on stdout; a bad line gets
// {"error": ...} and the next line is read.
//   {"op":"localize","scans":[SCAN,...],"gravity_drum":[gx,gy,gz],"yaw_range_deg":[lo,hi]}
//     -> {"candidates":[{"x","y","yaw","walls":["NORTH","WEST"],"variance":[vC,vD],...}]}
//   {"op":"height","scan":SCAN,"gravity_drum":[gx,gy,gz]}
//     -> {"z":..,"fictive_height":..}
//   {"op":"slack","pose":[x,y,z],"mass":M,"gamma_m":[4]}
//     -> {"slack":k,"gamma_t":[4],"dL0":..}      (k = -1 when all four look taut)
// SCAN = {"lidar":"north"|"south"|"vertical","angle_min":a,"angle_increment":da,"ranges":[...]}
// with null, 0, inf, NaN (bare or as strings) meaning no return.
// Impossible inputs are errors naming the limit, in cdpr_kinematics' words and from the same
// geometry file: a pose outside the workspace, a mass outside platform.mass_range, an angle
// gamma_m beyond +-pi/2, a height z outside workspace.z. Unknown keys are refused.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/wall_localizer.h"

#include <nlohmann/json.hpp>

#include "json_lines.h"
#include "kinematics_requests.h"
#include "tool_options.h"

#include <cctype>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

using namespace cdpr_printer;
using nlohmann::json;

namespace
{
/// JSON has no NaN or infinity: bare NaN, nan, inf, -inf, Infinity outside strings become null
/// so that scans written by hand or by another language's printer are accepted.
std::string bareNonFiniteToNull(const std::string& line)
{
  std::string out;
  out.reserve(line.size());
  bool in_string = false;
  for (std::size_t i = 0; i < line.size();)
  {
    const char ch = line[i];
    if (in_string)
    {
      out += ch;
      if (ch == '\\' && i + 1 < line.size())
      {
        out += line[i + 1];
        i += 2;
        continue;
      }
      in_string = ch != '"';
      ++i;
      continue;
    }
    if (ch == '"')
    {
      in_string = true;
      out += ch;
      ++i;
      continue;
    }
    if (std::isalpha(static_cast<unsigned char>(ch)) || ch == '-' || ch == '+')
    {
      std::size_t j = i + ((ch == '-' || ch == '+') ? 1 : 0);
      std::size_t k = j;
      while (k < line.size() && std::isalpha(static_cast<unsigned char>(line[k])))
      {
        ++k;
      }
      std::string word = line.substr(j, k - j);
      for (char& c : word)
      {
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      }
      if (word == "nan" || word == "inf" || word == "infinity")
      {
        out += "null";
        i = k;
        continue;
      }
    }
    out += ch;
    ++i;
  }
  return out;
}

using tools::finiteNumber;
using tools::finiteNumbers;
using tools::onlyKeys;
using tools::requestField;
using tools::shown;

Eigen::Vector3d gravity(const json& request)
{
  const std::vector<double> g = finiteNumbers(requestField(request, "", "gravity_drum"),
                                              "\"gravity_drum\" ([gx, gy, gz])", 3);
  const Eigen::Vector3d v(g[0], g[1], g[2]);
  if (!(v.norm() > 1e-9))
  {
    throw std::invalid_argument("\"gravity_drum\" must not be zero");
  }
  return v;
}

float parseRange(const json& r, const std::string& name)
{
  if (r.is_null())
  {
    return std::numeric_limits<float>::quiet_NaN();
  }
  if (r.is_number())
  {
    return static_cast<float>(r.get<double>());
  }
  if (r.is_string())
  {
    std::string s = r.get<std::string>();
    for (char& c : s)
    {
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    if (s == "inf" || s == "+inf" || s == "infinity" || s == "nan" || s == "-inf")
    {
      return std::numeric_limits<float>::quiet_NaN();
    }
  }
  throw std::invalid_argument(name + " = " + shown(r) +
                              ": a range is a number, null, \"inf\" or \"NaN\"");
}

estimation::LaserScan parseScan(const json& j, const std::string& where,
                                const estimation::LidarModelConfig& lidar)
{
  if (!j.is_object())
  {
    throw std::invalid_argument(where + " must be an object, not " + shown(j));
  }
  onlyKeys(j, where, {"lidar", "angle_min", "angle_increment", "ranges"});
  estimation::LaserScan scan;
  const json& name = requestField(j, where, "lidar");
  if (!name.is_string() || !estimation::parseLidarName(name.get<std::string>(), &scan.lidar))
  {
    throw std::invalid_argument(where + ".lidar must be \"north\", \"south\" or \"vertical\", not " +
                                shown(name));
  }
  scan.angle_min = finiteNumber(requestField(j, where, "angle_min"), where + ".angle_min");
  scan.angle_increment =
      finiteNumber(requestField(j, where, "angle_increment"), where + ".angle_increment");
  if (scan.angle_increment == 0.0 || std::abs(scan.angle_increment) > M_PI)
  {
    throw std::invalid_argument(where +
                                ".angle_increment must be non-zero and at most pi in magnitude");
  }
  const json& ranges = requestField(j, where, "ranges");
  if (!ranges.is_array() || ranges.empty() || ranges.size() > 100000)
  {
    throw std::invalid_argument(where + ".ranges must be an array of 1 to 100000 ranges");
  }
  scan.range_min = lidar.range_min_m;
  scan.range_max = lidar.range_max_m;
  scan.ranges.reserve(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i)
  {
    scan.ranges.push_back(parseRange(ranges[i], where + ".ranges[" + std::to_string(i) + "]"));
  }
  return scan;
}

/// A cable accelerometer's angle with the horizontal: asin of a ratio, so within +-pi/2.
double measuredAngle(const json& value, int cable)
{
  const std::string name = "\"gamma_m\"[" + std::to_string(cable) + "]";
  const double gamma = finiteNumber(value, name);
  if (!(std::abs(gamma) <= 0.5 * M_PI))
  {
    throw std::invalid_argument(name + " = " + core::formatNumber(gamma) +
                                " rad is outside [-pi/2, pi/2] rad: the angle of the cable "
                                "with the horizontal");
  }
  return gamma;
}

class Estimators
{
public:
  Estimators(const core::Geometry& geometry, const estimation::LidarEstimationConfig& config,
             const estimation::SlackDetectorConfig& slack_config)
    : config_(config)
    , slack_(slack_config)
    , model_(core::KinematicsModel::fromGeometry(geometry))
    , localizer_(geometry, config.lidar, config.wall_localizer)
    , height_(geometry, config.lidar, config.height_estimator)
  {
    // One entry per op: adding an op is a function and a line here.
    ops_["localize"] = [this](const json& r) { return localize(r); };
    ops_["height"] = [this](const json& r) { return height(r); };
    ops_["slack"] = [this](const json& r) { return slack(r); };
  }

  std::vector<std::string> opNames() const
  {
    std::vector<std::string> names;
    for (const auto& kv : ops_)
    {
      names.push_back(kv.first);
    }
    return names;
  }

  /// The JSON-lines server checked that the request is an object with a known string op.
  json handle(const std::string& op, const json& request) { return ops_.at(op)(request); }

private:
  json localize(const json& request)
  {
    onlyKeys(request, "localize", {"op", "scans", "gravity_drum", "yaw_range_deg"});
    const Eigen::Vector3d g = gravity(request);
    const json& scans_json = requestField(request, "localize", "scans");
    if (!scans_json.is_array() || scans_json.empty())
    {
      throw std::invalid_argument("\"scans\" must be a non-empty array of scans");
    }
    std::vector<estimation::LaserScan> scans;
    scans.reserve(scans_json.size());
    for (std::size_t k = 0; k < scans_json.size(); ++k)
    {
      const std::string where = "scans[" + std::to_string(k) + "]";
      scans.push_back(parseScan(scans_json[k], where, config_.lidar));
      if (scans.back().lidar == estimation::LidarId::kVertical)
      {
        throw std::invalid_argument(where + ".lidar: localize takes the horizontal lidars' scans");
      }
    }
    std::vector<estimation::ScanInput> inputs;
    for (const estimation::LaserScan& s : scans)
    {
      inputs.push_back(estimation::ScanInput{&s, g});
    }
    estimation::LocalizeOptions options;
    if (request.contains("yaw_range_deg"))
    {
      const std::vector<double> y =
          finiteNumbers(request.at("yaw_range_deg"), "\"yaw_range_deg\" ([lo, hi])", 2);
      if (!(y[0] < y[1]) || y[0] < -180.0 || y[1] > 180.0)
      {
        throw std::invalid_argument(
            "\"yaw_range_deg\" must be [lo, hi] with -180 <= lo < hi <= 180 (deg)");
      }
      options.yaw_range_rad = Eigen::Vector2d(y[0], y[1]) * M_PI / 180.0;
    }
    const estimation::LocalizeResult r = localizer_.localize(inputs, options);
    json candidates = json::array();
    for (const estimation::Candidate& c : r.candidates)
    {
      candidates.push_back({
          {"x", c.pose.x},
          {"y", c.pose.y},
          {"yaw", c.pose.yaw},
          {"walls", {estimation::wallName(c.c.wall), estimation::wallName(c.d.wall)}},
          {"lidars", {estimation::lidarName(c.c.lidar), estimation::lidarName(c.d.lidar)}},
          {"variance", {c.c.variance, c.d.variance}},
          {"sigma",
           {std::sqrt(c.covariance(0, 0)), std::sqrt(c.covariance(1, 1)),
            std::sqrt(c.covariance(2, 2))}},
          {"points", c.points_used},
          {"plausible", c.plausible},
      });
    }
    const estimation::DropCounts& d = r.stats.drops;
    return json{{"candidates", candidates},
                {"message", r.message},
                {"dropped",
                 {{"no_return", d.no_return},
                  {"below_min", d.below_min},
                  {"above_max", d.above_max},
                  {"on_drum", d.on_drum}}}};
  }

  json height(const json& request)
  {
    onlyKeys(request, "height", {"op", "scan", "gravity_drum"});
    const Eigen::Vector3d g = gravity(request);
    const estimation::LaserScan scan =
        parseScan(requestField(request, "height", "scan"), "scan", config_.lidar);
    if (scan.lidar != estimation::LidarId::kVertical)
    {
      throw std::invalid_argument("scan.lidar: height takes the vertical lidar's scan");
    }
    const estimation::HeightResult r = height_.estimate(scan, g);
    if (!r.ok)
    {
      throw std::invalid_argument(r.message);
    }
    // A floor that far from the lidar puts B where the cables cannot hold it.
    const std::string outside = tools::workspaceAxisText(model_, 2, r.z_m);
    if (!outside.empty())
    {
      throw std::invalid_argument("outside workspace (from the floor points): " + outside);
    }
    return json{{"z", r.z_m},
                {"fictive_height", r.fictive_height_m},
                {"sigma_z", std::sqrt(r.variance_m2)},
                {"floor_points", r.floor_points},
                {"structure_points", r.structure_points}};
  }

  json slack(const json& request)
  {
    onlyKeys(request, "slack", {"op", "pose", "mass", "gamma_m"});
    const std::vector<double> pose =
        finiteNumbers(requestField(request, "slack", "pose"), "\"pose\" ([x, y, z])", 3);
    const Eigen::Vector3d b(pose[0], pose[1], pose[2]);
    const std::string outside = tools::workspaceViolationText(model_, b);
    if (!outside.empty())
    {
      throw std::invalid_argument("outside workspace: " + outside);
    }
    const double mass = tools::requestNumber(request, "mass");
    if (!model_.massInRange(mass))
    {
      throw std::invalid_argument("beyond limits: " + tools::massLimitText(model_, mass));
    }
    const json& g = requestField(request, "slack", "gamma_m");
    if (!g.is_array() || g.size() != core::kNumCables)
    {
      throw std::invalid_argument("\"gamma_m\" must be 4 angles (rad; null: no sensor), not " +
                                  shown(g));
    }
    estimation::CableArray gamma_m{};
    for (int i = 0; i < core::kNumCables; ++i)
    {
      gamma_m[i] = g[i].is_null() ? std::numeric_limits<double>::quiet_NaN()
                                  : measuredAngle(g[i], i);
    }
    const estimation::SlackAnswer a = estimation::classifySlack(
        model_, b, mass, gamma_m, slack_.enter_threshold_rad, slack_.max_extra_length_m);
    if (!a.ok)
    {
      throw std::invalid_argument(a.message);
    }
    return json{{"slack", a.slack_cable},
                {"gamma_t", a.gamma_t_rad},
                {"gamma_error", a.gamma_error_rad},
                {"dL0", a.extra_length_m}};
  }

  estimation::LidarEstimationConfig config_;
  estimation::SlackDetectorConfig slack_;
  core::KinematicsModel model_;
  estimation::WallLocalizer localizer_;
  estimation::HeightEstimator height_;
  std::map<std::string, std::function<json(const json&)>> ops_;
};
}  // namespace

int main(int argc, char** argv)
{
  tools::ToolOptions options(
      "cdpr_estimate", "[--config GEOMETRY.yaml] [--estimation ESTIMATION.yaml] < requests.jsonl",
      "The estimators on JSON lines: ops localize, height and slack (see the README).");
  options.value("config", core::defaultGeometryPath(), "geometry file")
      .value("estimation", estimation::defaultEstimationConfigPath(), "estimators' file");
  const tools::ToolOptions::Outcome outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  std::unique_ptr<Estimators> estimators;
  try
  {
    const std::string estimation_path = options.text("estimation");
    const core::Geometry geometry = core::loadGeometryFile(options.text("config"));
    // In file order: the lidar sections, then the slack detector's.
    const estimation::LidarEstimationConfig lidar =
        estimation::loadLidarEstimationConfigFile(estimation_path);
    const estimation::SlackDetectorConfig slack =
        estimation::loadSlackDetectorConfigFile(estimation_path);
    estimators = std::make_unique<Estimators>(geometry, lidar, slack);
  }
  catch (const std::exception& e)
  {
    return options.fail(e.what(), std::cerr);
  }
  const tools::JsonLinesServer server(
      estimators->opNames(),
      [&](const std::string& op, const json& request) { return estimators->handle(op, request); },
      bareNonFiniteToNull);
  server.run(std::cin, std::cout);
  return 0;
}
