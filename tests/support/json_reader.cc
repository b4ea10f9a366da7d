#include "support/json_reader.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace pointcull::testing {
namespace {

class Reader {
 public:
  explicit Reader(const std::string& s) : s_(s) {}

  std::optional<JsonValue> Document() {
    auto v = Value();
    Space();
    if (!v || at_ != s_.size()) return std::nullopt;
    return v;
  }

 private:
  void Space() {
    while (at_ < s_.size() && (s_[at_] == ' ' || s_[at_] == '\t' || s_[at_] == '\n' || s_[at_] == '\r')) ++at_;
  }
  bool Literal(const char* word) {
    const std::string w(word);
    if (s_.compare(at_, w.size(), w) != 0) return false;
    at_ += w.size();
    return true;
  }
  std::optional<JsonValue> Value() {
    Space();
    if (at_ >= s_.size() || ++depth_ > 64) return std::nullopt;
    JsonValue v;
    const char c = s_[at_];
    std::optional<JsonValue> out;
    if (c == '{') {
      out = Object();
    } else if (c == '[') {
      out = Array();
    } else if (c == '"') {
      v.kind = JsonValue::Kind::kString;
      if (String(v.text)) out = v;
    } else if (Literal("true")) {
      v.kind = JsonValue::Kind::kBool, v.boolean = true, out = v;
    } else if (Literal("false")) {
      v.kind = JsonValue::Kind::kBool, out = v;
    } else if (Literal("null")) {
      out = v;
    } else {
      out = Number();
    }
    --depth_;
    return out;
  }
  std::optional<JsonValue> Object() {
    JsonValue v;
    v.kind = JsonValue::Kind::kObject;
    ++at_;
    Space();
    if (at_ < s_.size() && s_[at_] == '}') return ++at_, v;
    for (;;) {
      Space();
      std::string key;
      if (at_ >= s_.size() || s_[at_] != '"' || !String(key)) return std::nullopt;
      Space();
      if (at_ >= s_.size() || s_[at_++] != ':') return std::nullopt;
      auto item = Value();
      if (!item || v.fields.count(key) > 0) return std::nullopt;  // duplicate keys: refused
      v.fields.emplace(key, std::move(*item));
      const Next next = AfterItem('}');
      if (next == Next::kDone) return v;
      if (next == Next::kBad) return std::nullopt;
    }
  }
  std::optional<JsonValue> Array() {
    JsonValue v;
    v.kind = JsonValue::Kind::kArray;
    ++at_;
    Space();
    if (at_ < s_.size() && s_[at_] == ']') return ++at_, v;
    for (;;) {
      auto item = Value();
      if (!item) return std::nullopt;
      v.items.push_back(std::move(*item));
      const Next next = AfterItem(']');
      if (next == Next::kDone) return v;
      if (next == Next::kBad) return std::nullopt;
    }
  }
  // After an object's or array's item: a comma, its closing bracket, or malformed input.
  enum class Next { kMore, kDone, kBad };
  Next AfterItem(char close) {
    Space();
    if (at_ >= s_.size()) return Next::kBad;
    if (s_[at_] == ',') return ++at_, Next::kMore;
    if (s_[at_] == close) return ++at_, Next::kDone;
    return Next::kBad;
  }
  static int Hex(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  }
  void Utf8(unsigned cp, std::string& out) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xc0 | (cp >> 6)), out += static_cast<char>(0x80 | (cp & 0x3f));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xe0 | (cp >> 12)), out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (cp & 0x3f));
    } else {
      out += static_cast<char>(0xf0 | (cp >> 18)), out += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f)), out += static_cast<char>(0x80 | (cp & 0x3f));
    }
  }
  bool String(std::string& out) {
    ++at_;  // the opening quote
    while (at_ < s_.size()) {
      const unsigned char c = static_cast<unsigned char>(s_[at_++]);
      if (c == '"') return true;
      if (c < 0x20) return false;  // control characters must be escaped
      if (c != '\\') {
        out += static_cast<char>(c);
        continue;
      }
      if (at_ >= s_.size()) return false;
      const char e = s_[at_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (at_ + 4 > s_.size()) return false;
          unsigned cp = 0;
          for (int i = 0; i < 4; ++i) {
            const int h = Hex(s_[at_++]);
            if (h < 0) return false;
            cp = cp * 16 + static_cast<unsigned>(h);
          }
          Utf8(cp, out);
          break;
        }
        default: return false;
      }
    }
    return false;
  }
  std::optional<JsonValue> Number() {
    const std::size_t start = at_;
    if (at_ < s_.size() && s_[at_] == '-') ++at_;
    if (at_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[at_]))) return std::nullopt;
    if (s_[at_] == '0') {
      ++at_;
    } else {
      while (at_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[at_]))) ++at_;
    }
    if (at_ < s_.size() && s_[at_] == '.') {
      ++at_;
      if (at_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[at_]))) return std::nullopt;
      while (at_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[at_]))) ++at_;
    }
    if (at_ < s_.size() && (s_[at_] == 'e' || s_[at_] == 'E')) {
      ++at_;
      if (at_ < s_.size() && (s_[at_] == '+' || s_[at_] == '-')) ++at_;
      if (at_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[at_]))) return std::nullopt;
      while (at_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[at_]))) ++at_;
    }
    JsonValue v;
    v.kind = JsonValue::Kind::kNumber;
    v.number = std::strtod(s_.substr(start, at_ - start).c_str(), nullptr);
    return v;
  }

  const std::string& s_;
  std::size_t at_ = 0;
  int depth_ = 0;
};

}  // namespace

std::optional<JsonValue> ParseJson(const std::string& text) { return Reader(text).Document(); }

const JsonValue& JsonValue::Field(const std::string& key) const {
  static const JsonValue kNull;
  const auto it = fields.find(key);
  return it == fields.end() ? kNull : it->second;
}

std::string JsonValue::Text(const std::string& key) const {
  const JsonValue& v = Field(key);
  return v.kind == Kind::kString ? v.text : std::string();
}

double JsonValue::Number(const std::string& key) const {
  const JsonValue& v = Field(key);
  return v.kind == Kind::kNumber ? v.number : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace pointcull::testing
