#pragma once
// The one table of every scene key: type, unit, default, range, meaning. The
// parser validates against it and `dem keys` prints it as the reference docs.
#include <limits>
#include <string>
#include <vector>

namespace dem {

enum class KeyType { Number, Integer, String, Bool, NumberList, Choice };

struct KeySpec {
  std::string section;  // "particles", "contact", "stage.fill", ...
  std::string key;
  KeyType type;
  std::string unit;
  std::string def;      // textual default; empty = required (or described in `doc`)
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;  // exclusive bounds
  std::vector<std::string> choices;
  std::string doc;
  bool optional = false;  // may be absent with no default (meaning given in doc)
};

const std::vector<KeySpec>& schema();
const KeySpec* find_spec(const std::string& section, const std::string& key);
std::string describe_range(const KeySpec& s);
std::string schema_markdown();

}  // namespace dem
