// Reader of tests/vectors/protocol.txt, the vector file shared with the Python tests.
#pragma once
#include <stdint.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

struct Vector {
  std::string kind;
  std::vector<std::string> fields;  // the fields after the kind, trimmed
};

inline std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

inline std::vector<uint8_t> parse_hex(const std::string& text) {
  std::vector<uint8_t> out;
  if (text == "-") return out;
  std::string digits;
  for (char c : text) {
    if (c != ' ') digits += c;
  }
  for (size_t i = 0; i + 1 < digits.size(); i += 2) {
    out.push_back(static_cast<uint8_t>(std::strtoul(digits.substr(i, 2).c_str(), nullptr, 16)));
  }
  return out;
}

// Counter fields "crc=1 bad=0 junk=4" -> value of one name.
inline long counter_field(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string item;
  while (in >> item) {
    const size_t eq = item.find('=');
    if (item.substr(0, eq) == name) return std::strtol(item.substr(eq + 1).c_str(), nullptr, 10);
  }
  return -1;
}

inline std::vector<Vector> load_vectors() {
  const char* env = std::getenv("KIWI_VECTORS");
  std::ifstream in(env ? env : "tests/vectors/protocol.txt");
  std::vector<Vector> out;
  std::string line;
  while (std::getline(in, line)) {
    if (trim(line).empty() || line[0] == '#') continue;
    Vector v;
    std::istringstream fields(line);
    std::string field;
    bool first = true;
    while (std::getline(fields, field, '|')) {
      if (first) {
        v.kind = trim(field);
        first = false;
      } else {
        v.fields.push_back(trim(field));
      }
    }
    out.push_back(v);
  }
  return out;
}
