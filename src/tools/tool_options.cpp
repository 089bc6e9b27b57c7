#include "tool_options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ostream>
#include <set>
#include <sstream>

namespace cdpr_printer
{
namespace tools
{
namespace po = boost::program_options;

namespace
{
std::string formatBound(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

OptionError::OptionError(const std::string& option, const std::string& value,
                         const std::string& reason)
  : std::runtime_error("--" + option + " = " + (value.empty() ? "\"\"" : value) + ": " + reason)
{
}

bool parseFiniteNumber(const std::string& text, double* value)
{
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0])))
  {
    return false;
  }
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
  {
    return false;
  }
  *value = v;
  return true;
}

bool parseInteger(const std::string& text, long* value)
{
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0])))
  {
    return false;
  }
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + text.size() || errno == ERANGE)
  {
    return false;
  }
  *value = v;
  return true;
}

ToolOptions::ToolOptions(std::string program, std::string synopsis, std::string summary)
  : program_(std::move(program)), synopsis_(std::move(synopsis)), options_(std::move(summary))
{
  options_.add_options()("help,h", "print this help and exit");
}

ToolOptions& ToolOptions::value(const std::string& name, const std::string& help)
{
  options_.add_options()(name.c_str(), po::value<std::string>()->value_name("VALUE"),
                         help.c_str());
  return *this;
}

ToolOptions& ToolOptions::value(const std::string& name, const std::string& default_value,
                                const std::string& help)
{
  options_.add_options()(name.c_str(),
                         po::value<std::string>()
                             ->value_name("VALUE")
                             ->default_value(default_value),
                         help.c_str());
  return *this;
}

ToolOptions& ToolOptions::flag(const std::string& name, const std::string& help)
{
  options_.add_options()(name.c_str(), help.c_str());
  return *this;
}

std::string ToolOptions::usage() const
{
  std::ostringstream s;
  s << "usage: " << program_ << " " << synopsis_ << "\n" << options_;
  return s.str();
}

ToolOptions& ToolOptions::oneLineErrors()
{
  one_line_errors_ = true;
  return *this;
}

int ToolOptions::fail(const std::string& message, std::ostream& err) const
{
  err << program_ << ": " << message;
  if (one_line_errors_)
    err << " (--help lists the options)\n" << std::flush;
  else
    err << "\n" << usage() << std::flush;
  return 2;
}

ToolOptions::Outcome ToolOptions::parse(int argc, const char* const* argv, std::ostream& out,
                                        std::ostream& err)
{
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    // roslaunch appends __name:=..., __log:=... and remappings: they are not ours.
    if (!a.empty() && a[0] != '-' && a.find(":=") != std::string::npos)
    {
      continue;
    }
    args.push_back(a);
  }
  try
  {
    // No abbreviations: "--he" must not silently mean "--heartbeat-ms".
    const int style =
        po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
    // No positional arguments: a stray word is an error, not silently dropped.
    const po::positional_options_description none;
    po::store(po::command_line_parser(args).options(options_).positional(none).style(style).run(),
              values_);
    po::notify(values_);
  }
  catch (const po::error& e)
  {
    fail(e.what(), err);
    return Outcome::kError;
  }
  if (values_.count("help") != 0u)
  {
    out << usage() << std::flush;
    return Outcome::kHelp;
  }
  return Outcome::kRun;
}

bool ToolOptions::given(const std::string& name) const
{
  return values_.count(name) != 0u && !values_[name].defaulted();
}

bool ToolOptions::flagSet(const std::string& name) const
{
  return values_.count(name) != 0u;
}

std::string ToolOptions::text(const std::string& name) const
{
  if (values_.count(name) == 0u)
  {
    throw OptionError(name, "(missing)", "required");
  }
  const std::string v = values_[name].as<std::string>();
  if (v.empty())
  {
    throw OptionError(name, v, "must not be empty");
  }
  return v;
}

double ToolOptions::number(const std::string& name, double lo, double hi) const
{
  const std::string t = text(name);
  double v = 0.0;
  if (!parseFiniteNumber(t, &v) || !(v >= lo && v <= hi))
  {
    throw OptionError(name, t,
                      "must be a number in [" + formatBound(lo) + ", " + formatBound(hi) + "]");
  }
  return v;
}

long ToolOptions::integer(const std::string& name, long lo, long hi) const
{
  const std::string t = text(name);
  long v = 0;
  if (!parseInteger(t, &v) || v < lo || v > hi)
  {
    throw OptionError(name, t,
                      "must be an integer in [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "]");
  }
  return v;
}

std::vector<long> ToolOptions::integerList(const std::string& name, long lo, long hi) const
{
  const std::string t = text(name);
  std::vector<long> out;
  std::set<long> seen;
  std::stringstream in(t);
  std::string item;
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  while (std::getline(in, item, ','))
  {
    long v = 0;
    if (!parseInteger(item, &v) || v < lo || v > hi)
    {
      throw OptionError(name, t, "'" + item + "' is not an integer in " + range);
    }
    if (!seen.insert(v).second)
    {
      throw OptionError(name, t, std::to_string(v) + " is given twice");
    }
    out.push_back(v);
  }
  if (out.empty() || t.back() == ',')
  {
    throw OptionError(name, t, "must be a comma-separated list of integers in " + range);
  }
  return out;
}

}  // namespace tools
}  // namespace cdpr_printer
