#include "cdpr_printer/core/yaml_document.h"

#include "cdpr_printer/core/config.h"

#include <yaml.h>

#include <unordered_map>
#include <vector>

namespace cdpr_printer
{
namespace core
{
namespace
{
std::string lineOf(const yaml_mark_t& mark)
{
  return "line " + std::to_string(mark.line + 1);
}

std::string str(const yaml_char_t* chars)
{
  return chars ? std::string(reinterpret_cast<const char*>(chars)) : std::string();
}

// yaml-cpp's reading of a plain scalar without a tag as null.
bool nullScalar(const std::string& value)
{
  return value.empty() || value == "~" || value == "null" || value == "Null" || value == "NULL";
}

// Builds the tree from libyaml's events as yaml-cpp's own builder would (aliases share the
// anchored node; tags "?" for plain and "!" for other scalars), counting values as they
// would be if the aliases were expanded.
class DocumentBuilder
{
public:
  explicit DocumentBuilder(const std::string& source) : source_(source) {}

  const YAML::Node& root() const { return root_; }

  void scalar(const yaml_event_t& e)
  {
    const auto& s = e.data.scalar;
    const std::string value(reinterpret_cast<const char*>(s.value), s.length);
    const bool plain = s.style == YAML_PLAIN_SCALAR_STYLE;
    count(e.start_mark, 1);
    const bool null = s.tag == nullptr && plain && nullScalar(value);
    YAML::Node node = null ? YAML::Node(YAML::NodeType::Null) : YAML::Node(value);
    if (!null)
    {
      node.SetTag(s.tag ? str(s.tag) : std::string(plain ? "?" : "!"));
    }
    remember(str(s.anchor), node, 1);
    add(node, e.start_mark);
  }

  void alias(const yaml_event_t& e)
  {
    const auto it = anchors_.find(str(e.data.alias.anchor));
    if (it == anchors_.end() || it->second.values < 0)
    {
      throw ConfigError(source_, pathHere(), lineOf(e.start_mark),
                        it == anchors_.end() ? "an alias of an unknown anchor"
                                             : "an alias of the collection it is in (a cycle)");
    }
    count(e.start_mark, it->second.values);
    add(it->second.node, e.start_mark);
  }

  void open(const yaml_event_t& e, YAML::NodeType::value type)
  {
    const bool map = type == YAML::NodeType::Map;
    const yaml_char_t* tag = map ? e.data.mapping_start.tag : e.data.sequence_start.tag;
    count(e.start_mark, 1);
    Open o;
    o.node = YAML::Node(type);
    o.node.SetTag(tag ? str(tag) : std::string("?"));
    o.path = open_.empty() ? std::string() : pathHere();
    o.anchor = str(map ? e.data.mapping_start.anchor : e.data.sequence_start.anchor);
    o.values_before = values_ - 1;
    remember(o.anchor, o.node, -1);
    // Attached while still empty: each node then joins the document's node store alone
    // (attaching a finished subtree copies its whole store into the parent's, at every level).
    add(o.node, e.start_mark);
    open_.push_back(std::move(o));
  }

  void close()
  {
    const Open& o = open_.back();
    if (!o.anchor.empty())
    {
      anchors_[o.anchor].values = values_ - o.values_before;
    }
    open_.pop_back();
  }

private:
  struct Anchored
  {
    YAML::Node node;
    long values = -1;  // -1 while the anchored collection is still open
  };

  struct Open
  {
    YAML::Node node;
    std::string path;
    std::string anchor;
    long values_before = 0;
    // Maps: the key waiting for its value, and the line of every scalar key so far.
    bool have_key = false;
    YAML::Node key;
    std::string key_text;
    std::unordered_map<std::string, std::size_t> key_lines;
    std::size_t items = 0;
  };

  void count(const yaml_mark_t& mark, long values)
  {
    values_ += values;
    if (values_ > kMaxYamlValues)
    {
      throw ConfigError(source_, pathHere(), lineOf(mark),
                        "more than " + std::to_string(kMaxYamlValues) +
                            " values in the file, aliases counted as the values they repeat");
    }
  }

  void remember(const std::string& anchor, const YAML::Node& node, long values)
  {
    if (anchor.empty())
    {
      return;
    }
    // A later anchor of the same name hides the earlier one. reset(), not =: assigning a
    // YAML::Node writes into the node it refers to.
    Anchored& a = anchors_[anchor];
    a.node.reset(node);
    a.values = values;
  }

  // Path of the next value in the innermost open collection, as YamlReader writes paths.
  std::string pathHere() const
  {
    if (open_.empty())
    {
      return "(file)";
    }
    const Open& o = open_.back();
    std::string item;
    if (o.node.IsSequence())
    {
      item = "[" + std::to_string(o.items) + "]";
    }
    else if (o.have_key)
    {
      item = o.key_text;
    }
    if (item.empty())
    {
      return o.path.empty() ? "(file)" : o.path;
    }
    if (o.path.empty() || item[0] == '[')
    {
      return o.path + item;
    }
    return o.path + "." + item;
  }

  void add(const YAML::Node& node, const yaml_mark_t& mark)
  {
    if (open_.empty())
    {
      root_.reset(node);
      return;
    }
    Open& o = open_.back();
    if (o.node.IsSequence())
    {
      o.node.push_back(node);
      ++o.items;
      return;
    }
    if (!o.have_key)
    {
      o.key.reset(node);
      o.key_text = node.IsScalar() ? node.Scalar() : std::string("(a non-scalar key)");
      o.have_key = true;
      if (node.IsScalar())
      {
        const auto inserted = o.key_lines.emplace(o.key_text, mark.line + 1);
        if (!inserted.second)
        {
          throw ConfigError(source_, pathHere(), lineOf(mark),
                            "duplicate key (first at line " +
                                std::to_string(inserted.first->second) + ")");
        }
      }
      return;
    }
    // force_insert appends: insertion by lookup is linear in the map's size.
    o.node.force_insert(o.key, node);
    o.have_key = false;
  }

  const std::string& source_;
  YAML::Node root_;
  std::vector<Open> open_;
  std::unordered_map<std::string, Anchored> anchors_;
  long values_ = 0;
};

class Parser
{
public:
  Parser(const std::string& text)
  {
    yaml_parser_initialize(&parser_);
    yaml_parser_set_input_string(&parser_, reinterpret_cast<const unsigned char*>(text.data()),
                                 text.size());
  }
  ~Parser() { yaml_parser_delete(&parser_); }
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  /// Next event into `event` (deleted by the caller's Event); false on a syntax error.
  bool next(yaml_event_t* event) { return yaml_parser_parse(&parser_, event) != 0; }
  std::string problem() const
  {
    std::string p = parser_.problem ? parser_.problem : "unreadable input";
    if (parser_.context)
    {
      p += std::string(" ") + parser_.context;
    }
    return p;
  }
  const yaml_mark_t& problemMark() const { return parser_.problem_mark; }

private:
  yaml_parser_t parser_;
};

struct Event
{
  yaml_event_t event{};
  ~Event() { yaml_event_delete(&event); }
};
}  // namespace

YAML::Node parseYamlDocument(const std::string& text, const std::string& source)
{
  if (text.size() > kMaxYamlBytes)
  {
    throw ConfigError(source, "(file)", std::to_string(text.size()) + " bytes",
                      "too long for a configuration file (at most " +
                          std::to_string(kMaxYamlBytes) + " bytes)");
  }
  // libyaml reads the events ten times faster than yaml-cpp's own parser (30000 trajectory
  // points: 0.08 s against 0.8 s); the tree is yaml-cpp's, which every loader reads.
  Parser parser(text);
  DocumentBuilder builder(source);
  for (bool done = false; !done;)
  {
    Event e;
    if (!parser.next(&e.event))
    {
      throw ConfigError(source, "(file)", lineOf(parser.problemMark()),
                        "YAML syntax error: " + parser.problem());
    }
    switch (e.event.type)
    {
      case YAML_SCALAR_EVENT:
        builder.scalar(e.event);
        break;
      case YAML_ALIAS_EVENT:
        builder.alias(e.event);
        break;
      case YAML_SEQUENCE_START_EVENT:
        builder.open(e.event, YAML::NodeType::Sequence);
        break;
      case YAML_MAPPING_START_EVENT:
        builder.open(e.event, YAML::NodeType::Map);
        break;
      case YAML_SEQUENCE_END_EVENT:
      case YAML_MAPPING_END_EVENT:
        builder.close();
        break;
      case YAML_DOCUMENT_END_EVENT:  // the first document only, as YAML::Load
      case YAML_STREAM_END_EVENT:
        done = true;
        break;
      default:
        break;
    }
  }
  return builder.root();
}

}  // namespace core
}  // namespace cdpr_printer
