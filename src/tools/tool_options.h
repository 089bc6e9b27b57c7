// Command-line options of every tool, on Boost.Program_options, with strict values: a number
// must be all number ("0.5x", "abc", "nan" refused), integers have no fraction, lists have
// no duplicates, every value is checked against its range, and the error names the option,
// the value and why. roslaunch's own arguments (__name:=..., remappings a:=b) are skipped.
#ifndef CDPR_PRINTER_TOOLS_TOOL_OPTIONS_H
#define CDPR_PRINTER_TOOLS_TOOL_OPTIONS_H

#include <boost/program_options.hpp>

#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace tools
{
/// A bad option value: what() is "--name = value: reason".
class OptionError : public std::runtime_error
{
public:
  OptionError(const std::string& option, const std::string& value, const std::string& reason);
};

class ToolOptions
{
public:
  /// `program` prefixes messages; `synopsis` is the usage line after the program name;
  /// `summary` says what the tool does.
  ToolOptions(std::string program, std::string synopsis, std::string summary);

  /// --name VALUE (optional unless checked with required()).
  ToolOptions& value(const std::string& name, const std::string& help);
  /// --name VALUE with a default (shown in --help).
  ToolOptions& value(const std::string& name, const std::string& default_value,
                     const std::string& help);
  /// --name without a value.
  ToolOptions& flag(const std::string& name, const std::string& help);
  /// Errors are one line ("program: message (--help lists the options)") without the usage.
  ToolOptions& oneLineErrors();

  enum class Outcome
  {
    kRun,   // go on
    kHelp,  // --help was printed: exit 0
    kError  // the error and the usage were printed: exit 2
  };
  /// Parses argv. Help goes to `out`, errors to `err`.
  Outcome parse(int argc, const char* const* argv, std::ostream& out, std::ostream& err);
  /// Exit status for an outcome other than kRun.
  static int exitStatus(Outcome outcome) { return outcome == Outcome::kHelp ? 0 : 2; }

  bool given(const std::string& name) const;
  bool flagSet(const std::string& name) const;
  /// The text of a value; OptionError when missing (and without default) or empty.
  std::string text(const std::string& name) const;
  /// Finite number in [lo, hi].
  double number(const std::string& name, double lo, double hi) const;
  /// Integer in [lo, hi].
  long integer(const std::string& name, long lo, long hi) const;
  /// Comma-separated distinct integers in [lo, hi], at least one.
  std::vector<long> integerList(const std::string& name, long lo, long hi) const;

  /// Prints "program: message" and the usage (or one line, see oneLineErrors()) on `err`;
  /// returns 2 (the exit status).
  int fail(const std::string& message, std::ostream& err) const;
  std::string usage() const;
  const std::string& program() const { return program_; }

private:
  std::string program_;
  std::string synopsis_;
  boost::program_options::options_description options_;
  boost::program_options::variables_map values_;
  bool one_line_errors_ = false;
};

/// Strict conversions (exposed for the other parsers of the tools, e.g. control commands).
/// False when `text` is not entirely a finite number / a base-10 integer.
bool parseFiniteNumber(const std::string& text, double* value);
bool parseInteger(const std::string& text, long* value);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_TOOL_OPTIONS_H
