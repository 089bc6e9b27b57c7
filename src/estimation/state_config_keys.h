// Internal to the slack detector's and the state estimator's loaders: a misspelt key would
// silently keep a default, so keys that a section does not know are rejected.
#ifndef CDPR_PRINTER_SRC_ESTIMATION_STATE_CONFIG_KEYS_H
#define CDPR_PRINTER_SRC_ESTIMATION_STATE_CONFIG_KEYS_H

#include "cdpr_printer/core/yaml_reader.h"

#include <initializer_list>
#include <string>

namespace cdpr_printer
{
namespace estimation
{
inline void rejectUnknownKeys(const core::YamlReader& r, std::initializer_list<const char*> allowed)
{
  for (const std::string& key : r.keys())
  {
    bool known = false;
    for (const char* a : allowed)
    {
      known = known || key == a;
    }
    if (!known)
    {
      r.fail(key, "unknown key");
    }
  }
}

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SRC_ESTIMATION_STATE_CONFIG_KEYS_H
