// Parsing of a configuration document for YamlReader: libyaml's event parser builds the
// yaml-cpp tree here, so that the limits hold while parsing, before any loader walks it:
//  - at most kMaxYamlBytes of text and kMaxYamlValues values, an alias counting as the
//    values it stands for (ten nested aliases of ten make 10^9: the "billion laughs" would
//    otherwise hang every walk over the tree, and the parse stops at the limit);
//  - an alias of the collection it sits in (a cycle) is refused;
//  - a key given twice in a map is refused with both lines (yaml-cpp keeps both and answers
//    lookups with the first).
// Scalars keep yaml-cpp's tags ("!" quoted, "?" plain), which YamlReader reads.
#ifndef CDPR_PRINTER_CORE_YAML_DOCUMENT_H
#define CDPR_PRINTER_CORE_YAML_DOCUMENT_H

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

namespace cdpr_printer
{
namespace core
{
/// 30000 trajectory points take 0.9 MB and 90000 values.
constexpr std::size_t kMaxYamlBytes = 4u << 20;
constexpr long kMaxYamlValues = 200000;

/// The first document of `text` (a null node when there is none). ConfigError naming `source`
/// for a syntax error, a duplicate key, an alias cycle or a limit above.
YAML::Node parseYamlDocument(const std::string& text, const std::string& source);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_YAML_DOCUMENT_H
