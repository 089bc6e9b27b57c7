// The JSON-lines loop of the command-line tools (cdpr_kinematics, cdpr_plant, ...): one JSON
// request per input line, one JSON answer per output line, flushed at once. A line that is
// not JSON (invalid UTF-8 included), a request that is not an object, a missing "op" or a
// handler that throws all give {"error":"..."} on that line, and the next line is read.
#ifndef CDPR_PRINTER_TOOLS_JSON_LINES_H
#define CDPR_PRINTER_TOOLS_JSON_LINES_H

#include <nlohmann/json.hpp>

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace tools
{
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

/// {"error": message}, serialisable whatever bytes the message holds.
nlohmann::json errorAnswer(const std::string& message);

/// Request fields with errors that name the key ("\"mass\" must be a number").
double requestNumber(const nlohmann::json& request, const char* key);
/// Array of exactly n finite numbers.
std::vector<double> requestNumbers(const nlohmann::json& request, const char* key, std::size_t n);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_JSON_LINES_H
