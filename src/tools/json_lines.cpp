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

std::string cut(const std::string& text, std::size_t max_chars)
{
  if (text.size() <= max_chars)
  {
    return text;
  }
  return text.substr(0, max_chars) + "... (" + std::to_string(text.size()) + " characters)";
}

std::string quoteKey(const char* key)
{
  return std::string("\"") + key + "\"";
}

std::string fieldName(const std::string& where, const char* key)
{
  return where.empty() ? quoteKey(key) : where + "." + key;
}

// Builds the document like the library's own parser, with two checks it lacks: the depth
// (the library's copy and dump recurse once per level: 60000 levels overflow the stack) and
// keys given twice in an object (the library keeps the last one silently). The library's
// callback parser could do both but rescans a parent's elements at the end of every object
// (quadratic in an array of objects).
class CheckedDocumentBuilder final : public json::json_sax_t
{
public:
  explicit CheckedDocumentBuilder(json* root) : root_(root) {}

  bool null() override { return put(nullptr) != nullptr; }
  bool boolean(bool v) override { return put(v) != nullptr; }
  bool number_integer(number_integer_t v) override { return put(v) != nullptr; }
  bool number_unsigned(number_unsigned_t v) override { return put(v) != nullptr; }
  bool number_float(number_float_t v, const string_t&) override { return put(v) != nullptr; }
  bool string(string_t& v) override { return put(std::move(v)) != nullptr; }
  bool binary(binary_t& v) override { return put(json::binary(std::move(v))) != nullptr; }
  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& k) override
  {
    json& object = *open_.back();
    if (object.contains(k))
    {
      error_ = "key \"" + cut(k, kMaxShownChars) + "\" given twice in one object";
      return false;
    }
    pending_ = &object[k];
    return true;
  }

  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override
  {
    error_ = std::string("malformed JSON: ") + e.what();
    return false;
  }

  const std::string& error() const { return error_; }

private:
  // Where a new value goes: the root, the end of the open array, or the pending key.
  json* put(json&& value)
  {
    if (open_.empty())
    {
      *root_ = std::move(value);
      return root_;
    }
    json& parent = *open_.back();
    if (parent.is_array())
    {
      parent.push_back(std::move(value));
      return &parent.back();
    }
    *pending_ = std::move(value);
    return pending_;
  }

  // Pointers to open containers stay valid: only the innermost one grows.
  bool open(json&& container)
  {
    if (static_cast<int>(open_.size()) >= kMaxJsonDepth)
    {
      error_ = "nested deeper than " + std::to_string(kMaxJsonDepth) +
               " levels of arrays and objects";
      return false;
    }
    open_.push_back(put(std::move(container)));
    return true;
  }

  bool close()
  {
    open_.pop_back();
    return true;
  }

  json* root_;
  std::vector<json*> open_;
  json* pending_ = nullptr;
  std::string error_;
};
}  // namespace

json parseRequest(const std::string& text)
{
  json document;
  CheckedDocumentBuilder builder(&document);
  if (!json::sax_parse(text, &builder))
  {
    throw std::invalid_argument(builder.error().empty() ? std::string("malformed JSON")
                                                        : builder.error());
  }
  return document;
}

json errorAnswer(const std::string& message)
{
  return json{{"error", cut(message, kMaxErrorChars)}};
}

std::string shown(const json& value)
{
  return cut(value.dump(-1, ' ', false, json::error_handler_t::replace), kMaxShownChars);
}

const json& requestField(const json& object, const std::string& where, const char* key)
{
  if (!object.is_object() || !object.contains(key))
  {
    throw std::invalid_argument((where.empty() ? "" : where + ": ") + "missing " + quoteKey(key));
  }
  return object.at(key);
}

void onlyKeys(const json& object, const std::string& where,
              std::initializer_list<const char*> allowed)
{
  for (auto it = object.begin(); it != object.end(); ++it)
  {
    bool known = false;
    std::string names;
    for (const char* a : allowed)
    {
      known = known || it.key() == a;
      names += (names.empty() ? "" : ", ") + std::string(a);
    }
    if (!known)
    {
      throw std::invalid_argument((where.empty() ? "" : where + ": ") + "unknown key \"" +
                                  cut(it.key(), kMaxShownChars) + "\" (known: " + names + ")");
    }
  }
}

double finiteNumber(const json& value, const std::string& name)
{
  if (!value.is_number())
  {
    throw std::invalid_argument(name + " must be a number, not " + shown(value));
  }
  const double d = value.get<double>();
  if (!std::isfinite(d))
  {
    throw std::invalid_argument(name + " must be finite");
  }
  return d;
}

std::vector<double> finiteNumbers(const json& value, const std::string& name, std::size_t n)
{
  if (!value.is_array() || value.size() != n)
  {
    throw std::invalid_argument(name + " must be an array of " + std::to_string(n) +
                                " numbers, not " + shown(value));
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    out[i] = finiteNumber(value[i], name + "[" + std::to_string(i) + "]");
  }
  return out;
}

double requestNumber(const json& request, const char* key)
{
  return finiteNumber(requestField(request, "", key), fieldName("", key));
}

std::vector<double> requestNumbers(const json& request, const char* key, std::size_t n)
{
  return finiteNumbers(requestField(request, "", key), fieldName("", key), n);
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
                       shown(request.at("op")));
  }
  const std::string op = request.at("op").get<std::string>();
  bool supported = false;
  for (const std::string& o : ops_)
  {
    supported = supported || o == op;
  }
  if (!supported)
  {
    return errorAnswer("unknown op \"" + cut(op, kMaxShownChars) + "\" (one of: " + known + ")");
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
    request = parseRequest(filter_ ? filter_(line) : line);
  }
  catch (const std::exception& e)
  {
    return dumpLine(errorAnswer(e.what()));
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
