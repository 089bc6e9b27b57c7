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
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/wall_localizer.h"

#include <nlohmann/json.hpp>

#include "json_lines.h"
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
/// A request that cannot be answered; the message goes to {"error": ...}.
class RequestError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

std::string show(const json& j)
{
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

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

void onlyKeys(const json& j, const std::string& where, std::initializer_list<const char*> allowed)
{
  for (auto it = j.begin(); it != j.end(); ++it)
  {
    bool known = false;
    for (const char* a : allowed)
    {
      known = known || it.key() == a;
    }
    if (!known)
    {
      throw RequestError(where + ": unknown key \"" + it.key() + "\"");
    }
  }
}

const json& field(const json& j, const std::string& where, const char* key)
{
  if (!j.contains(key))
  {
    throw RequestError(where + ": missing \"" + key + "\"");
  }
  return j.at(key);
}

double finiteNumber(const json& j, const std::string& where)
{
  if (!j.is_number())
  {
    throw RequestError(where + " must be a number, not " + show(j));
  }
  const double v = j.get<double>();
  if (!std::isfinite(v))
  {
    throw RequestError(where + " must be finite");
  }
  return v;
}

Eigen::Vector3d gravity(const json& request)
{
  const json& g = field(request, "request", "gravity_drum");
  if (!g.is_array() || g.size() != 3)
  {
    throw RequestError("gravity_drum must be [gx, gy, gz], not " + show(g));
  }
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k)
  {
    v[k] = finiteNumber(g[k], "gravity_drum[" + std::to_string(k) + "]");
  }
  if (!(v.norm() > 1e-9))
  {
    throw RequestError("gravity_drum must not be zero");
  }
  return v;
}

estimation::LaserScan parseScan(const json& j, const std::string& where,
                                const estimation::LidarModelConfig& lidar)
{
  if (!j.is_object())
  {
    throw RequestError(where + " must be an object, not " + show(j));
  }
  onlyKeys(j, where, {"lidar", "angle_min", "angle_increment", "ranges"});
  estimation::LaserScan scan;
  const json& name = field(j, where, "lidar");
  if (!name.is_string() || !estimation::parseLidarName(name.get<std::string>(), &scan.lidar))
  {
    throw RequestError(where + ".lidar must be \"north\", \"south\" or \"vertical\", not " +
                       show(name));
  }
  scan.angle_min = finiteNumber(field(j, where, "angle_min"), where + ".angle_min");
  scan.angle_increment =
      finiteNumber(field(j, where, "angle_increment"), where + ".angle_increment");
  if (scan.angle_increment == 0.0 || std::abs(scan.angle_increment) > M_PI)
  {
    throw RequestError(where + ".angle_increment must be non-zero and at most pi in magnitude");
  }
  const json& ranges = field(j, where, "ranges");
  if (!ranges.is_array() || ranges.empty() || ranges.size() > 100000)
  {
    throw RequestError(where + ".ranges must be an array of 1 to 100000 ranges");
  }
  scan.range_min = lidar.range_min_m;
  scan.range_max = lidar.range_max_m;
  scan.ranges.reserve(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i)
  {
    const json& r = ranges[i];
    if (r.is_null())
    {
      scan.ranges.push_back(std::numeric_limits<float>::quiet_NaN());
    }
    else if (r.is_number())
    {
      scan.ranges.push_back(static_cast<float>(r.get<double>()));
    }
    else if (r.is_string())
    {
      std::string s = r.get<std::string>();
      for (char& c : s)
      {
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      }
      if (s == "inf" || s == "+inf" || s == "infinity" || s == "nan" || s == "-inf")
      {
        scan.ranges.push_back(std::numeric_limits<float>::quiet_NaN());
      }
      else
      {
        throw RequestError(where + ".ranges[" + std::to_string(i) + "] = " + show(r) +
                           ": a range is a number, null, \"inf\" or \"NaN\"");
      }
    }
    else
    {
      throw RequestError(where + ".ranges[" + std::to_string(i) + "] = " + show(r) +
                         ": a range is a number, null, \"inf\" or \"NaN\"");
    }
  }
  return scan;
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
    const json& scans_json = field(request, "localize", "scans");
    if (!scans_json.is_array() || scans_json.empty())
    {
      throw RequestError("scans must be a non-empty array of scans");
    }
    std::vector<estimation::LaserScan> scans;
    scans.reserve(scans_json.size());
    for (std::size_t k = 0; k < scans_json.size(); ++k)
    {
      const std::string where = "scans[" + std::to_string(k) + "]";
      scans.push_back(parseScan(scans_json[k], where, config_.lidar));
      if (scans.back().lidar == estimation::LidarId::kVertical)
      {
        throw RequestError(where + ".lidar: localize takes the horizontal lidars' scans");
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
      const json& y = request.at("yaw_range_deg");
      if (!y.is_array() || y.size() != 2)
      {
        throw RequestError("yaw_range_deg must be [lo, hi], not " + show(y));
      }
      const double lo = finiteNumber(y[0], "yaw_range_deg[0]");
      const double hi = finiteNumber(y[1], "yaw_range_deg[1]");
      if (!(lo < hi) || lo < -180.0 || hi > 180.0)
      {
        throw RequestError("yaw_range_deg must be [lo, hi] with -180 <= lo < hi <= 180");
      }
      options.yaw_range_rad = Eigen::Vector2d(lo, hi) * M_PI / 180.0;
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
        parseScan(field(request, "height", "scan"), "scan", config_.lidar);
    if (scan.lidar != estimation::LidarId::kVertical)
    {
      throw RequestError("scan.lidar: height takes the vertical lidar's scan");
    }
    const estimation::HeightResult r = height_.estimate(scan, g);
    if (!r.ok)
    {
      throw RequestError(r.message);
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
    const json& pose = field(request, "slack", "pose");
    if (!pose.is_array() || pose.size() != 3)
    {
      throw RequestError("pose must be [x, y, z], not " + show(pose));
    }
    const Eigen::Vector3d b(finiteNumber(pose[0], "pose[0]"), finiteNumber(pose[1], "pose[1]"),
                            finiteNumber(pose[2], "pose[2]"));
    const double mass = finiteNumber(field(request, "slack", "mass"), "mass");
    const json& g = field(request, "slack", "gamma_m");
    if (!g.is_array() || g.size() != core::kNumCables)
    {
      throw RequestError("gamma_m must be 4 angles (rad; null: no sensor), not " + show(g));
    }
    estimation::CableArray gamma_m{};
    for (int i = 0; i < core::kNumCables; ++i)
    {
      gamma_m[i] = g[i].is_null() ? std::numeric_limits<double>::quiet_NaN()
                                  : finiteNumber(g[i], "gamma_m[" + std::to_string(i) + "]");
    }
    const estimation::SlackAnswer a = estimation::classifySlack(
        model_, b, mass, gamma_m, slack_.enter_threshold_rad, slack_.max_extra_length_m);
    if (!a.ok)
    {
      throw RequestError(a.message);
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
