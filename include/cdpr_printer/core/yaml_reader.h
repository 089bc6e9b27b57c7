// Checked access to YAML configuration files. Every loader of the project
// (geometry, driver, simulator) reads through this, so every bad value is
// reported the same way: file, key, value, reason (ConfigError). Parsing (yaml_document.h)
// rejects duplicate keys, alias cycles, files over kMaxYamlBytes and documents of more than
// kMaxYamlValues values with the aliases expanded (an alias bomb is refused while parsing);
// rejectUnknownKeys() rejects every key that no accessor asked for (a misspelt key would
// otherwise silently leave a default in place). Numbers are strict everywhere: a quoted
// "1.6" is a string, not a number.
#ifndef CDPR_PRINTER_CORE_YAML_READER_H
#define CDPR_PRINTER_CORE_YAML_READER_H

#include "cdpr_printer/core/config.h"

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace core
{
/// A YAML node with the file it came from and its dotted key path.
class YamlReader
{
public:
  YamlReader(YAML::Node node, std::string file, std::string path = "");
  YamlReader(const YamlReader&) = default;
  /// Rebinds this reader to other's node. (YAML::Node's own assignment writes other's content
  /// into the node this reader refers to: `section = root.child(...)` would overwrite the
  /// file's root with one of its sections.)
  YamlReader& operator=(const YamlReader& other);

  /// Parses a file / a string (ConfigError on I/O or syntax errors, a directory, duplicate
  /// keys in a map, the limits of yaml_document.h).
  static YamlReader fromFile(const std::string& path);
  static YamlReader fromString(const std::string& text, const std::string& source_name);

  bool has(const std::string& key) const;
  /// Child map or sequence (ConfigError when missing).
  YamlReader child(const std::string& key) const;
  /// Elements of a sequence child.
  std::vector<YamlReader> sequence(const std::string& key) const;

  /// Finite double. Missing key, wrong type (a quoted "1.0" is a string), NaN or inf:
  /// ConfigError.
  double number(const std::string& key) const;
  double number(const std::string& key, double default_value) const;
  /// number() > 0, >= 0, in [lo, hi].
  double positive(const std::string& key) const;
  double nonNegative(const std::string& key) const;
  double inRange(const std::string& key, double lo, double hi) const;
  double inRange(const std::string& key, double lo, double hi, double default_value) const;
  /// Integer (no fractional part), in [lo, hi].
  long integer(const std::string& key, long lo, long hi) const;
  long integer(const std::string& key, long lo, long hi, long default_value) const;
  bool boolean(const std::string& key) const;
  bool boolean(const std::string& key, bool default_value) const;
  std::string text(const std::string& key) const;
  std::string text(const std::string& key, const std::string& default_value) const;
  /// Sequence of exactly n finite numbers.
  Eigen::VectorXd vector(const std::string& key, int n) const;
  /// This node itself as such a sequence (an element of sequence(), e.g. one [x, y] point).
  Eigen::VectorXd asVector(int n) const;
  Eigen::Vector3d vector3(const std::string& key) const;
  /// [lo, hi] with lo < hi.
  Eigen::Vector2d interval(const std::string& key) const;

  /// ConfigError for the first key below this node (depth first, file order) that no
  /// accessor of this reader or of a reader derived from it has asked for (has() counts).
  /// Call it on the root once a loader has read everything it knows.
  void rejectUnknownKeys() const;

  /// ConfigError for `key` of this node with the value as written in the file.
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;
  /// Same, for a value computed from the file (no node to quote).
  [[noreturn]] void fail(const std::string& key, double value, const std::string& reason) const;

  const std::string& file() const { return file_; }
  /// Dotted path of `key` below this node, e.g. "platform.lidar_north.position".
  std::string keyPath(const std::string& key) const;
  const YAML::Node& node() const { return node_; }

private:
  YamlReader(YAML::Node node, std::string file, std::string path,
             std::shared_ptr<std::set<std::string>> asked);
  YAML::Node get(const std::string& key) const;
  void markAsked(const std::string& key) const;
  void rejectUnknownBelow(const YAML::Node& node, const std::string& path) const;
  YamlReader derived(YAML::Node node, const std::string& path) const;
  YAML::Node node_;
  std::string file_;
  std::string path_;
  /// Key paths asked for, shared by every reader derived from the same root.
  std::shared_ptr<std::set<std::string>> asked_;
};

/// Shortest text that reads back as the same double (for messages).
std::string formatNumber(double value);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_YAML_READER_H
