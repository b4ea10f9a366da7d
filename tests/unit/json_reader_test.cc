// The tests' JSON reader (tests/support/json_reader.h) is strict: a log line that is not JSON
// must fail the tests that read it.
#include "support/json_reader.h"

#include <gtest/gtest.h>

namespace pointcull::testing {
namespace {

TEST(JsonReaderTest, ReadsObjectsArraysStringsNumbersAndLiterals) {
  const auto v = ParseJson(R"( {"a": "x\"\\\/\n\u00e9", "n": -1.5e2, "t": true, "z": null, "o": {"k": [1, "two", {}]}} )");
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->Text("a"), "x\"\\/\n\xc3\xa9");
  EXPECT_EQ(v->Number("n"), -150);
  EXPECT_TRUE(v->Field("t").boolean);
  EXPECT_EQ(v->Field("z").kind, JsonValue::Kind::kNull);
  ASSERT_EQ(v->Field("o").Field("k").items.size(), 3U);
  EXPECT_EQ(v->Field("o").Field("k").items[1].text, "two");
}

TEST(JsonReaderTest, RefusesWhatIsNotJson) {
  for (const char* bad : {"", "{", "{\"a\":1,}", "{'a':1}", "{\"a\":01}", "{\"a\":1} x", "{\"a\":\"tab\there\"}",
                          "{\"a\":\"\\x41\"}", "{\"a\":NaN}", "{\"a\":1,\"a\":2}", "[1,]", "{\"a\" 1}", "tru"}) {
    EXPECT_FALSE(ParseJson(bad).has_value()) << bad;
  }
}

}  // namespace
}  // namespace pointcull::testing
