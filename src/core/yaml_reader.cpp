#include "cdpr_printer/core/yaml_reader.h"

#include <cmath>
#include <cstdio>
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
  return out.c_str();
}
}  // namespace

std::string formatNumber(double value)
{
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  // Prefer the short form when it reads back exactly.
  for (int precision = 1; precision < 17; ++precision)
  {
    char shorter[32];
    std::snprintf(shorter, sizeof(shorter), "%.*g", precision, value);
    if (std::strtod(shorter, nullptr) == value)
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
  : node_(std::move(node)), file_(std::move(file)), path_(std::move(path))
{
}

YamlReader YamlReader::fromFile(const std::string& path)
{
  try
  {
    return YamlReader(YAML::LoadFile(path), path);
  }
  catch (const YAML::BadFile&)
  {
    throw ConfigError(path, "(file)", path, "cannot be opened");
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(path, "(file)", "line " + std::to_string(e.mark.line + 1),
                      "YAML syntax error: " + e.msg);
  }
}

YamlReader YamlReader::fromString(const std::string& text, const std::string& source_name)
{
  try
  {
    return YamlReader(YAML::Load(text), source_name);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(source_name, "(file)", "line " + std::to_string(e.mark.line + 1),
                      "YAML syntax error: " + e.msg);
  }
}

std::string YamlReader::keyPath(const std::string& key) const
{
  if (path_.empty())
  {
    return key;
  }
  if (!key.empty() && key[0] == '[')
  {
    return path_ + key;
  }
  return path_ + "." + key;
}

YAML::Node YamlReader::get(const std::string& key) const
{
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
  return YamlReader(child, file_, keyPath(key));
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
    items.emplace_back(child[i], file_, keyPath(key) + "[" + std::to_string(i) + "]");
  }
  return items;
}

std::vector<std::string> YamlReader::keys() const
{
  std::vector<std::string> names;
  if (node_.IsMap())
  {
    for (const auto& item : node_)
    {
      names.push_back(item.first.as<std::string>());
    }
  }
  return names;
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
  if (!child.IsScalar())
  {
    fail(key, "must be a number");
  }
  double value = 0.0;
  if (!YAML::convert<double>::decode(child, value))
  {
    fail(key, "must be a number");
  }
  // yaml-cpp reads ".nan" and ".inf" as doubles: reject them here.
  if (!std::isfinite(value))
  {
    fail(key, "must be finite");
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
  if (!child.IsScalar() || !YAML::convert<bool>::decode(child, value))
  {
    fail(key, "must be true or false");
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
  YAML::Node child = get(key);
  if (!child.IsSequence() || static_cast<int>(child.size()) != n)
  {
    fail(key, "must be a sequence of " + std::to_string(n) + " numbers");
  }
  Eigen::VectorXd values(n);
  for (int i = 0; i < n; ++i)
  {
    double value = 0.0;
    if (!child[i].IsScalar() || !YAML::convert<double>::decode(child[i], value))
    {
      fail(key, "element " + std::to_string(i) + " must be a number");
    }
    if (!std::isfinite(value))
    {
      fail(key, "element " + std::to_string(i) + " must be finite");
    }
    values[i] = value;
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
