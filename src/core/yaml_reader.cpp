#include "cdpr_printer/core/yaml_reader.h"

#include "cdpr_printer/core/yaml_document.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace cdpr_printer
{
namespace core
{
namespace
{
std::string quote(const YAML::Node& node)
{
  if (!node.IsDefined() || node.IsNull())
  {
    return "(missing)";
  }
  if (node.IsScalar())
  {
    return node.Scalar();
  }
  YAML::Emitter out;
  out << YAML::Flow << node;
  // A whole section can be the value of an error: the beginning says which one.
  constexpr std::size_t kMaxQuoted = 200;
  const std::string text = out.c_str();
  return text.size() <= kMaxQuoted ? text : text.substr(0, kMaxQuoted) + "...";
}

std::string joinPath(const std::string& path, const std::string& key)
{
  if (path.empty())
  {
    return key;
  }
  if (!key.empty() && key[0] == '[')
  {
    return path + key;
  }
  return path + "." + key;
}

// yaml-cpp tags a quoted scalar "!" and a plain one "?": "9.81" in quotes is a string.
bool quoted(const YAML::Node& node)
{
  return node.IsScalar() && node.Tag() == "!";
}

// Why a node is not a finite number as the configuration files write one ("" if it is).
std::string numberProblem(const YAML::Node& node, double* value)
{
  if (!node.IsScalar())
  {
    return "must be a number";
  }
  if (quoted(node))
  {
    return "must be a number, not a quoted string";
  }
  // Plain decimal numbers directly (yaml-cpp's decode goes through a stringstream: most of
  // the time of reading 30000 trajectory points); every other spelling through decode.
  const std::string& text = node.Scalar();
  const bool plain_decimal =
      !text.empty() && text.find_first_not_of("0123456789.eE+-") == std::string::npos &&
      text[0] != '+';
  const char* end = text.data() + text.size();
  const std::from_chars_result r =
      plain_decimal ? std::from_chars(text.data(), end, *value) : std::from_chars_result{};
  if (!(plain_decimal && r.ec == std::errc() && r.ptr == end) &&
      !YAML::convert<double>::decode(node, *value))
  {
    return "must be a number";
  }
  // yaml-cpp reads ".nan" and ".inf" as doubles: reject them here.
  if (!std::isfinite(*value))
  {
    return "must be finite";
  }
  return "";
}

std::size_t editDistance(const std::string& a, const std::string& b)
{
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
  {
    row[j] = j;
  }
  for (std::size_t i = 1; i <= a.size(); ++i)
  {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
    {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}
}  // namespace

std::string formatNumber(double value)
{
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  // Prefer the short form when it reads back exactly, without an exponent for ordinary
  // magnitudes ("10", not "1e+01").
  const bool ordinary = std::abs(value) >= 1e-4 && std::abs(value) < 1e15;
  for (int precision = 1; precision < 17; ++precision)
  {
    char shorter[32];
    std::snprintf(shorter, sizeof(shorter), "%.*g", precision, value);
    if (std::strtod(shorter, nullptr) == value &&
        !(ordinary && std::strchr(shorter, 'e') != nullptr))
    {
      return shorter;
    }
  }
  return buffer;
}

ConfigError::ConfigError(const std::string& file, const std::string& key, const std::string& value,
                         const std::string& reason)
  : std::runtime_error(file + ": " + key + " = " + value + ": " + reason)
  , file_(file)
  , key_(key)
  , value_(value)
  , reason_(reason)
{
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string path)
  : YamlReader(std::move(node), std::move(file), std::move(path),
               std::make_shared<std::set<std::string>>())
{
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string path,
                       std::shared_ptr<std::set<std::string>> asked)
  : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), asked_(std::move(asked))
{
}

YamlReader YamlReader::derived(YAML::Node node, const std::string& path) const
{
  return YamlReader(std::move(node), file_, path, asked_);
}

YamlReader& YamlReader::operator=(const YamlReader& other)
{
  if (this != &other)
  {
    node_.reset(other.node_);
    file_ = other.file_;
    path_ = other.path_;
    asked_ = other.asked_;
  }
  return *this;
}

YamlReader YamlReader::fromFile(const std::string& path)
{
  std::error_code error;
  if (std::filesystem::is_directory(path, error))
  {
    throw ConfigError(path, "(file)", path, "is a directory, not a configuration file");
  }
  if (!std::filesystem::exists(path, error))
  {
    throw ConfigError(path, "(file)", path, "cannot be opened: no such file");
  }
  // Refused before reading: the parser would take minutes on a file of millions of values.
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (!error && size > kMaxYamlBytes)
  {
    throw ConfigError(path, "(file)", std::to_string(size) + " bytes",
                      "too long for a configuration file (at most " +
                          std::to_string(kMaxYamlBytes) + " bytes)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (!in || !(text << in.rdbuf()))
  {
    throw ConfigError(path, "(file)", path, "cannot be opened");
  }
  return YamlReader(parseYamlDocument(text.str(), path), path);
}

YamlReader YamlReader::fromString(const std::string& text, const std::string& source_name)
{
  return YamlReader(parseYamlDocument(text, source_name), source_name);
}

std::string YamlReader::keyPath(const std::string& key) const
{
  return joinPath(path_, key);
}

void YamlReader::markAsked(const std::string& key) const
{
  asked_->insert(keyPath(key));
}

void YamlReader::rejectUnknownKeys() const
{
  rejectUnknownBelow(node_, path_);
}

void YamlReader::rejectUnknownBelow(const YAML::Node& node, const std::string& path) const
{
  if (node.IsSequence())
  {
    for (std::size_t i = 0; i < node.size(); ++i)
    {
      rejectUnknownBelow(node[i], path + "[" + std::to_string(i) + "]");
    }
    return;
  }
  if (!node.IsMap())
  {
    return;
  }
  for (const auto& item : node)
  {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : quote(item.first);
    const std::string full = joinPath(path, key);
    if (asked_->count(full) != 0)
    {
      rejectUnknownBelow(item.second, full);
      continue;
    }
    // The keys this loader knows at the same level, for a hint.
    const std::string prefix = path.empty() ? std::string() : path + ".";
    std::string best;
    std::string known;
    std::size_t best_distance = 3;
    for (const std::string& asked : *asked_)
    {
      if (asked.compare(0, prefix.size(), prefix) != 0)
      {
        continue;
      }
      const std::string name = asked.substr(prefix.size());
      if (name.find_first_of(".[") != std::string::npos)
      {
        continue;
      }
      known += (known.empty() ? "" : ", ") + name;
      const std::size_t d = editDistance(key, name);
      if (d < best_distance)
      {
        best_distance = d;
        best = name;
      }
    }
    std::string reason = "unknown key";
    if (!best.empty())
    {
      reason += " (did you mean \"" + best + "\"?)";
    }
    else if (!known.empty())
    {
      reason += " (known here: " + known + ")";
    }
    throw ConfigError(file_, full, quote(item.second), reason);
  }
}

YAML::Node YamlReader::get(const std::string& key) const
{
  markAsked(key);
  if (!node_.IsMap())
  {
    throw ConfigError(file_, path_.empty() ? "(root)" : path_, quote(node_), "must be a map");
  }
  YAML::Node child = node_[key];
  if (!child.IsDefined() || child.IsNull())
  {
    throw ConfigError(file_, keyPath(key), "(missing)", "required key is missing");
  }
  return child;
}

bool YamlReader::has(const std::string& key) const
{
  markAsked(key);
  if (!node_.IsMap())
  {
    return false;
  }
  YAML::Node child = node_[key];
  return child.IsDefined() && !child.IsNull();
}

YamlReader YamlReader::child(const std::string& key) const
{
  YAML::Node child = get(key);
  if (!child.IsMap() && !child.IsSequence())
  {
    fail(key, "must be a map or a sequence");
  }
  return derived(child, keyPath(key));
}

std::vector<YamlReader> YamlReader::sequence(const std::string& key) const
{
  YAML::Node child = get(key);
  if (!child.IsSequence())
  {
    fail(key, "must be a sequence");
  }
  std::vector<YamlReader> items;
  for (std::size_t i = 0; i < child.size(); ++i)
  {
    items.push_back(derived(child[i], keyPath(key) + "[" + std::to_string(i) + "]"));
  }
  return items;
}

void YamlReader::fail(const std::string& key, const std::string& reason) const
{
  YAML::Node child = node_.IsMap() ? node_[key] : YAML::Node();
  throw ConfigError(file_, keyPath(key), quote(child), reason);
}

void YamlReader::fail(const std::string& key, double value, const std::string& reason) const
{
  throw ConfigError(file_, keyPath(key), formatNumber(value), reason);
}

double YamlReader::number(const std::string& key) const
{
  YAML::Node child = get(key);
  double value = 0.0;
  const std::string problem = numberProblem(child, &value);
  if (!problem.empty())
  {
    fail(key, problem);
  }
  return value;
}

double YamlReader::number(const std::string& key, double default_value) const
{
  return has(key) ? number(key) : default_value;
}

double YamlReader::positive(const std::string& key) const
{
  const double value = number(key);
  if (!(value > 0.0))
  {
    fail(key, "must be > 0");
  }
  return value;
}

double YamlReader::nonNegative(const std::string& key) const
{
  const double value = number(key);
  if (!(value >= 0.0))
  {
    fail(key, "must be >= 0");
  }
  return value;
}

double YamlReader::inRange(const std::string& key, double lo, double hi) const
{
  const double value = number(key);
  if (!(value >= lo && value <= hi))
  {
    fail(key, "must be in [" + formatNumber(lo) + ", " + formatNumber(hi) + "]");
  }
  return value;
}

double YamlReader::inRange(const std::string& key, double lo, double hi, double default_value) const
{
  return has(key) ? inRange(key, lo, hi) : default_value;
}

long YamlReader::integer(const std::string& key, long lo, long hi) const
{
  const double value = number(key);
  if (value != std::floor(value))
  {
    fail(key, "must be an integer");
  }
  if (!(value >= static_cast<double>(lo) && value <= static_cast<double>(hi)))
  {
    fail(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<long>(value);
}

long YamlReader::integer(const std::string& key, long lo, long hi, long default_value) const
{
  return has(key) ? integer(key, lo, hi) : default_value;
}

bool YamlReader::boolean(const std::string& key) const
{
  YAML::Node child = get(key);
  bool value = false;
  if (!child.IsScalar() || quoted(child) || !YAML::convert<bool>::decode(child, value))
  {
    fail(key, "must be true or false (unquoted)");
  }
  return value;
}

bool YamlReader::boolean(const std::string& key, bool default_value) const
{
  return has(key) ? boolean(key) : default_value;
}

std::string YamlReader::text(const std::string& key) const
{
  YAML::Node child = get(key);
  if (!child.IsScalar() || child.Scalar().empty())
  {
    fail(key, "must be a non-empty string");
  }
  return child.Scalar();
}

std::string YamlReader::text(const std::string& key, const std::string& default_value) const
{
  return has(key) ? text(key) : default_value;
}

Eigen::VectorXd YamlReader::vector(const std::string& key, int n) const
{
  return derived(get(key), keyPath(key)).asVector(n);
}

Eigen::VectorXd YamlReader::asVector(int n) const
{
  const auto fail_here = [&](const std::string& reason)
  { throw ConfigError(file_, path_.empty() ? "(root)" : path_, quote(node_), reason); };
  if (!node_.IsSequence() || static_cast<int>(node_.size()) != n)
  {
    fail_here("must be a sequence of " + std::to_string(n) + " numbers");
  }
  Eigen::VectorXd values(n);
  int i = 0;
  for (const YAML::Node& element : node_)
  {
    const std::string problem = numberProblem(element, &values[i]);
    if (!problem.empty())
    {
      fail_here("element " + std::to_string(i) + " " + problem);
    }
    ++i;
  }
  return values;
}

Eigen::Vector3d YamlReader::vector3(const std::string& key) const
{
  return vector(key, 3);
}

Eigen::Vector2d YamlReader::interval(const std::string& key) const
{
  Eigen::Vector2d range = vector(key, 2);
  if (!(range[0] < range[1]))
  {
    fail(key, "must be [min, max] with min < max");
  }
  return range;
}

}  // namespace core
}  // namespace cdpr_printer
