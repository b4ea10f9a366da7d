#ifndef POINTCULL_TESTS_SUPPORT_JSON_READER_H_
#define POINTCULL_TESTS_SUPPORT_JSON_READER_H_

// A strict reader of one JSON value (RFC 8259: objects, arrays, strings with every escape, numbers,
// true/false/null), for tests that check the server's JSON log lines field by field. Not
// protobuf's JSON parser: its inline Map code does not match Debian's uninstrumented libprotobuf
// under ThreadSanitizer (a Struct parsed by the library reads as empty, then crashes).

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pointcull::testing {

struct JsonValue {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject } kind = Kind::kNull;
  bool boolean = false;
  double number = 0;
  std::string text;
  std::vector<JsonValue> items;
  std::map<std::string, JsonValue> fields;

  /// The field's text ("" when absent or not a string).
  std::string Text(const std::string& key) const;
  /// The field's number (NaN when absent or not a number).
  double Number(const std::string& key) const;
  /// The field (a null value when absent).
  const JsonValue& Field(const std::string& key) const;
};

/// The value `text` holds, all of it (trailing garbage is an error), or nothing.
std::optional<JsonValue> ParseJson(const std::string& text);

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_JSON_READER_H_
