#include "autodt/io/json_text.h"

#include <cstdio>

namespace autodt {
namespace {

// The length of the valid UTF-8 sequence at bytes[i], or 0 when none starts there.
std::size_t utf8_sequence(const std::string& bytes, std::size_t i) {
  const auto at = [&](std::size_t k) { return k < bytes.size() ? static_cast<unsigned char>(bytes[k]) : 0u; };
  const unsigned c = at(i);
  const auto continuation = [&](std::size_t k, unsigned lo = 0x80, unsigned hi = 0xBF) {
    return at(k) >= lo && at(k) <= hi;
  };
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) return continuation(i + 1) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    const unsigned lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;  // overlong, surrogates
    return continuation(i + 1, lo, hi) && continuation(i + 2) ? 3 : 0;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    const unsigned lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;  // overlong, > U+10FFFF
    return continuation(i + 1, lo, hi) && continuation(i + 2) && continuation(i + 3) ? 4 : 0;
  }
  return 0;
}

void append_string(std::string& out, const std::string& bytes) {
  if (is_utf8(bytes)) {
    out += nlohmann::json(bytes).dump();
    return;
  }
  out += '"';
  std::string run;
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = utf8_sequence(bytes, i);
    if (n > 0) {
      run.append(bytes, i, n);
      i += n;
      continue;
    }
    if (!run.empty()) {
      const std::string quoted = nlohmann::json(run).dump();
      out.append(quoted, 1, quoted.size() - 2);
      run.clear();
    }
    char escape[8];
    std::snprintf(escape, sizeof escape, "\\udc%02x", static_cast<unsigned char>(bytes[i]));
    out += escape;
    ++i;
  }
  if (!run.empty()) {
    const std::string quoted = nlohmann::json(run).dump();
    out.append(quoted, 1, quoted.size() - 2);
  }
  out += '"';
}

void append(std::string& out, const nlohmann::json& j, int indent, int level) {
  const bool pretty = indent >= 0;
  const auto newline = [&](int depth) {
    if (pretty) out += '\n' + std::string(static_cast<std::size_t>(indent * depth), ' ');
  };
  if (j.is_object() || j.is_array()) {
    if (j.empty()) {
      out += j.is_object() ? "{}" : "[]";
      return;
    }
    out += j.is_object() ? '{' : '[';
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!first) out += ',';
      first = false;
      newline(level + 1);
      if (j.is_object()) {
        append_string(out, it.key());
        out += pretty ? ": " : ":";
      }
      append(out, it.value(), indent, level + 1);
    }
    newline(level);
    out += j.is_object() ? '}' : ']';
  } else if (j.is_string()) {
    append_string(out, j.get_ref<const std::string&>());
  } else {
    out += j.dump();
  }
}

}  // namespace

bool is_utf8(const std::string& bytes) {
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = utf8_sequence(bytes, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string printable_name(const std::string& bytes) {
  std::string out;
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = utf8_sequence(bytes, i);
    if (n > 0) {
      out.append(bytes, i, n);
      i += n;
    } else {
      char escape[8];
      std::snprintf(escape, sizeof escape, "\\x%02X", static_cast<unsigned char>(bytes[i++]));
      out += escape;
    }
  }
  return out;
}

std::string json_text(const nlohmann::json& j, int indent) {
  std::string out;
  append(out, j, indent, 0);
  return out;
}

}  // namespace autodt
