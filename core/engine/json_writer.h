// A tiny JSON writer: the engine emits summaries without a JSON library.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace mg {

class JsonObject {
 public:
  JsonObject& Add(const std::string& key, const std::string& value) {
    return Raw(key, Quote(value));
  }
  JsonObject& Add(const std::string& key, const char* value) {
    return Raw(key, Quote(value));
  }
  JsonObject& Add(const std::string& key, double value) {
    return Raw(key, Number(value));
  }
  JsonObject& Add(const std::string& key, int value) {
    return Raw(key, std::to_string(value));
  }
  JsonObject& Add(const std::string& key, int64_t value) {
    return Raw(key, std::to_string(value));
  }
  JsonObject& Add(const std::string& key, bool value) {
    return Raw(key, value ? "true" : "false");
  }
  JsonObject& Add(const std::string& key, const std::vector<double>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + Number(v[i]);
    return Raw(key, s + "]");
  }
  JsonObject& Add(const std::string& key, const std::vector<int>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i)
      s += (i ? "," : "") + std::to_string(v[i]);
    return Raw(key, s + "]");
  }
  // `json` must already be valid JSON (an object, array, ...).
  JsonObject& Raw(const std::string& key, const std::string& json) {
    body_ += (body_.empty() ? "" : ",") + Quote(key) + ":" + json;
    return *this;
  }
  std::string str() const { return "{" + body_ + "}"; }

  static std::string Quote(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
      switch (c) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\t': out += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof(buf), "\\u%04x", c);
            out += buf;
          } else {
            out += c;
          }
      }
    }
    return out + "\"";
  }
  // Non-finite numbers have no JSON form: written as null.
  static std::string Number(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.9g", v);
    return buf;
  }

 private:
  std::string body_;
};

}  // namespace mg
