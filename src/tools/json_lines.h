// The JSON-lines loop of the command-line tools (cdpr_kinematics, cdpr_plant, cdpr_estimate):
// one JSON request per input line, one JSON answer per output line, flushed at once. A line
// that is not JSON (invalid UTF-8 included), nested deeper than kMaxJsonDepth, with a key
// given twice in one object, a request that is not an object, a missing "op" or a handler
// that throws all give {"error":"..."} on that line (at most kMaxErrorChars characters), and
// the next line is read.
// Below the loop, the one validator of request fields: every error names the field, quotes at
// most kMaxShownChars characters of the value and says why.
#ifndef CDPR_PRINTER_TOOLS_JSON_LINES_H
#define CDPR_PRINTER_TOOLS_JSON_LINES_H

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <iosfwd>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace tools
{
/// Arrays and objects inside each other, the request object counting as 1. The requests
/// need 4; the limit keeps the recursive parts of the JSON library (copy, dump) far from
/// the end of the stack.
constexpr int kMaxJsonDepth = 64;
/// Length of a value quoted in an error, and of a whole error message.
constexpr std::size_t kMaxShownChars = 200;
constexpr std::size_t kMaxErrorChars = 600;

/// Answers one request object that has a string "op". May throw (std::exception): the
/// message becomes the error answer.
using JsonRequestHandler = std::function<nlohmann::json(const std::string& op,
                                                        const nlohmann::json& request)>;

/// Rewrites a raw input line before it is parsed (e.g. bare NaN tokens into null).
using JsonLineFilter = std::function<std::string(const std::string& line)>;

class JsonLinesServer
{
public:
  /// `ops` are the operations the handler knows (named in the "missing op" error).
  JsonLinesServer(std::vector<std::string> ops, JsonRequestHandler handler,
                  JsonLineFilter filter = nullptr);

  /// Answer to one input line, as one line of JSON without the newline. Never throws.
  std::string answerLine(const std::string& line) const;
  /// Answers every non-blank line of `in` on `out` until end of input. Returns the number of
  /// error answers.
  long run(std::istream& in, std::ostream& out) const;

private:
  nlohmann::json answer(const nlohmann::json& request) const;
  std::vector<std::string> ops_;
  JsonRequestHandler handler_;
  JsonLineFilter filter_;
};

/// Parses one JSON text, refusing more than kMaxJsonDepth levels and a key given twice in an
/// object (std::invalid_argument naming the problem; JSON syntax errors too).
nlohmann::json parseRequest(const std::string& text);

/// {"error": message}, serialisable whatever bytes the message holds; cut to kMaxErrorChars.
nlohmann::json errorAnswer(const std::string& message);

/// A request value as compact JSON for an error, cut to kMaxShownChars.
std::string shown(const nlohmann::json& value);

/// Request fields. `where` names the object ("" for the request itself, "scans[0]", ...);
/// every check throws std::invalid_argument with the field's name and the reason.
/// The member `key` of `object` ("missing \"key\"" otherwise).
const nlohmann::json& requestField(const nlohmann::json& object, const std::string& where,
                                   const char* key);
/// Refuses a key of `object` that is not in `allowed` (a misspelt key would be ignored).
void onlyKeys(const nlohmann::json& object, const std::string& where,
              std::initializer_list<const char*> allowed);
/// A finite number; `name` is how the error names the value.
double finiteNumber(const nlohmann::json& value, const std::string& name);
/// An array of exactly n finite numbers, named `name` (elements "name[i]").
std::vector<double> finiteNumbers(const nlohmann::json& value, const std::string& name,
                                  std::size_t n);
/// Top-level fields of a request, named "\"key\"" in errors.
double requestNumber(const nlohmann::json& request, const char* key);
std::vector<double> requestNumbers(const nlohmann::json& request, const char* key, std::size_t n);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_JSON_LINES_H
