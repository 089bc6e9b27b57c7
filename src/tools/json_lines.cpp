#include "json_lines.h"

#include <cmath>
#include <istream>
#include <ostream>
#include <stdexcept>

namespace cdpr_printer
{
namespace tools
{
using nlohmann::json;

namespace
{
// Invalid UTF-8 may sit in an echoed value or in a parser message: replace it, never throw.
std::string dumpLine(const json& answer)
{
  try
  {
    return answer.dump(-1, ' ', false, json::error_handler_t::replace);
  }
  catch (const std::exception&)
  {
    return std::string("{\"error\":\"answer could not be serialised\"}");
  }
}

std::string quoteKey(const char* key)
{
  return std::string("\"") + key + "\"";
}
}  // namespace

json errorAnswer(const std::string& message)
{
  return json{{"error", message}};
}

double requestNumber(const json& request, const char* key)
{
  if (!request.contains(key))
  {
    throw std::invalid_argument("missing " + quoteKey(key));
  }
  const json& v = request.at(key);
  if (!v.is_number())
  {
    throw std::invalid_argument(quoteKey(key) + " must be a number, not " + v.type_name());
  }
  const double d = v.get<double>();
  if (!std::isfinite(d))
  {
    throw std::invalid_argument(quoteKey(key) + " must be finite");
  }
  return d;
}

std::vector<double> requestNumbers(const json& request, const char* key, std::size_t n)
{
  if (!request.contains(key))
  {
    throw std::invalid_argument("missing " + quoteKey(key));
  }
  const json& v = request.at(key);
  if (!v.is_array() || v.size() != n)
  {
    throw std::invalid_argument(quoteKey(key) + " must be an array of " + std::to_string(n) +
                                " numbers");
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (!v[i].is_number())
    {
      throw std::invalid_argument(quoteKey(key) + "[" + std::to_string(i) +
                                  "] must be a number, not " + v[i].type_name());
    }
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i]))
    {
      throw std::invalid_argument(quoteKey(key) + "[" + std::to_string(i) + "] must be finite");
    }
  }
  return out;
}

JsonLinesServer::JsonLinesServer(std::vector<std::string> ops, JsonRequestHandler handler,
                                 JsonLineFilter filter)
  : ops_(std::move(ops)), handler_(std::move(handler)), filter_(std::move(filter))
{
}

json JsonLinesServer::answer(const json& request) const
{
  std::string known;
  for (const std::string& op : ops_)
  {
    known += (known.empty() ? "" : ", ") + op;
  }
  if (!request.is_object())
  {
    return errorAnswer(std::string("request must be a JSON object, not ") + request.type_name());
  }
  if (!request.contains("op"))
  {
    return errorAnswer("missing \"op\" (one of: " + known + ")");
  }
  if (!request.at("op").is_string())
  {
    return errorAnswer(std::string("\"op\" must be a string (one of: ") + known + "), not " +
                       request.at("op").type_name());
  }
  const std::string op = request.at("op").get<std::string>();
  bool supported = false;
  for (const std::string& o : ops_)
  {
    supported = supported || o == op;
  }
  if (!supported)
  {
    return errorAnswer("unknown op \"" + op + "\" (one of: " + known + ")");
  }
  try
  {
    return handler_(op, request);
  }
  catch (const std::exception& e)
  {
    return errorAnswer(e.what());
  }
}

std::string JsonLinesServer::answerLine(const std::string& line) const
{
  json request;
  try
  {
    request = json::parse(filter_ ? filter_(line) : line);
  }
  catch (const std::exception& e)
  {
    return dumpLine(errorAnswer(std::string("malformed JSON: ") + e.what()));
  }
  try
  {
    return dumpLine(answer(request));
  }
  catch (const std::exception& e)
  {
    return dumpLine(errorAnswer(e.what()));
  }
}

long JsonLinesServer::run(std::istream& in, std::ostream& out) const
{
  long errors = 0;
  std::string line;
  while (std::getline(in, line))
  {
    if (line.find_first_not_of(" \t\r") == std::string::npos)
    {
      continue;
    }
    const std::string answer_line = answerLine(line);
    if (answer_line.compare(0, 9, "{\"error\":") == 0)
    {
      ++errors;
    }
    out << answer_line << '\n' << std::flush;
  }
  return errors;
}

}  // namespace tools
}  // namespace cdpr_printer
