#ifndef POINTCULL_SERVICE_FLAGS_FLAG_TABLE_H_
#define POINTCULL_SERVICE_FLAGS_FLAG_TABLE_H_

/// \file
/// A program's command-line flags, declared once in a table: each flag's name, optional
/// environment variable, help text and typed target. The table parses `--name=value` and
/// `--name value`, falls back to the environment, checks every value (type, range, trailing
/// junk, NaN and infinities) and writes the --help text, so no program reads argv by hand.
///
///   int frames = 31;
///   std::string out;
///   pointcull::flags::FlagTable table("pointcull-sim", "usage: pointcull-sim --out DIR [flag ...]\n");
///   table.Int("frames", &frames, 1, 10000, "frames per lap");
///   table.String("out", &out, "output directory").Required();
///   if (auto exit_code = table.ParseCommandLine(argc, argv)) return *exit_code;

#include <concepts>
#include <cstdint>
#include <deque>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pointcull/status.h"

namespace pointcull::flags {

/// Looks an environment variable up: its value, or nullptr when unset (std::getenv's contract).
using EnvLookup = std::function<const char*(const char*)>;

namespace internal {

// The value readers behind the typed adders. Each returns why `text` was refused ("is not a
// number", "is out of range", ...), or an empty string after storing the value in *out.
std::string ReadSigned(std::string_view text, std::int64_t min, std::int64_t max, std::int64_t* out);
std::string ReadUnsigned(std::string_view text, std::uint64_t min, std::uint64_t max, std::uint64_t* out);
std::string ReadReal(std::string_view text, double min, double max, double* out);
// Index of the choice `text` names (ASCII case ignored), or nullopt.
std::optional<std::size_t> FindChoice(std::string_view text, const std::vector<std::string>& names);

// "a whole number in [1, 64]", "a number >= 0", ...; plural: "whole numbers in [1, 64]". A bound
// at the limit of the 64-bit type (or of double) is left out.
std::string DescribeSigned(std::int64_t min, std::int64_t max, bool plural);
std::string DescribeUnsigned(std::uint64_t min, std::uint64_t max, bool plural);
std::string DescribeReal(double min, double max);
// "A, B, C or train"
std::string JoinChoices(const std::vector<std::string>& names);
// Shortest text that reads back as `value` ("0.02", not "0.020000"); a float by its own
// precision (0.03F is "0.03", not "0.029999999329447746").
std::string FormatReal(double value);
std::string FormatReal(float value);
std::vector<std::string_view> SplitCommas(std::string_view text);
// Appends the parts in order. Used instead of `"text" + std::string(...)`, on which GCC 12
// reports a false -Wrestrict that -Werror builds cannot take.
std::string Cat(std::initializer_list<std::string_view> parts);

template <std::integral T>
std::string ReadInteger(std::string_view text, T min, T max, T* out) {
  if constexpr (std::is_signed_v<T>) {
    std::int64_t v = 0;
    std::string problem = ReadSigned(text, min, max, &v);
    if (problem.empty()) *out = static_cast<T>(v);
    return problem;
  } else {
    std::uint64_t v = 0;
    std::string problem = ReadUnsigned(text, min, max, &v);
    if (problem.empty()) *out = static_cast<T>(v);
    return problem;
  }
}

template <std::integral T>
std::string DescribeInteger(T min, T max, bool plural = false) {
  if constexpr (std::is_signed_v<T>) {
    return DescribeSigned(min, max, plural);
  } else {
    return DescribeUnsigned(min, max, plural);
  }
}

template <std::integral T>
std::string FormatInteger(T value) {
  return std::to_string(value);
}

}  // namespace internal

/// One declared flag. Adders of FlagTable return it so that the optional parts can be chained:
///   table.Int("workers", &workers, 0, 256, "threads").Env("POINTCULL_WORKERS");
/// Thread-safety: as its FlagTable.
class Flag {
 public:
  /// Reads the flag from this environment variable when the command line does not give it.
  Flag& Env(std::string variable);
  /// The word standing for the value in --help ("N", "DIR"); each adder picks a fallback.
  Flag& ValueName(std::string name);
  /// Replaces the default shown in --help (taken from the target when the flag was added), for
  /// targets whose stored value is a sentinel such as 0 = "the set's own"; empty hides it.
  Flag& DefaultText(std::string text);
  /// Parsing fails unless the command line or the environment gives this flag.
  Flag& Required();
  /// Its value is never shown (ShownValues): keys, token digests.
  Flag& Secret();

 private:
  friend class FlagTable;
  enum class Kind { kValue, kSwitch, kRepeated };

  std::string name_, env_, help_, value_name_, expected_, default_text_;
  Kind kind_ = Kind::kValue;
  bool required_ = false;
  bool secret_ = false;
  // Stores one value in the target; returns why it was refused, empty when it was accepted.
  std::function<std::string(std::string_view)> read_;
  // For kRepeated: empties the target before the first occurrence replaces its defaults.
  std::function<void()> clear_;
};

/// A program's flags and their parser. Declare every flag, then call Parse (or ParseCommandLine)
/// once. Targets are written in place, so each must outlive the parse; a target keeps its value
/// when neither the command line nor the environment sets it, and that value is the default
/// --help shows. A flag given twice keeps its last value, except a Repeated one, which collects
/// them all.
/// Thread-safety: none; declare and parse on one thread (a program's main, a test).
class FlagTable {
 public:
  /// `program` names the program in messages; `about` opens --help (usage lines, what it does).
  FlagTable(std::string program, std::string about);
  FlagTable(const FlagTable&) = delete;
  FlagTable& operator=(const FlagTable&) = delete;

  /// Any text, empty included.
  Flag& String(std::string name, std::string* target, std::string help);

  /// A switch: `--name` sets *target to true; `--name=false` (true/false, 1/0, yes/no) and the
  /// environment variable may set either value. A switch never takes the next argument as value.
  Flag& Switch(std::string name, bool* target, std::string help);

  /// A whole number in [min, max], in decimal.
  template <std::integral T>
  Flag& Int(std::string name, T* target, T min, T max, std::string help) {
    return AddValue(std::move(name), "N", internal::DescribeInteger(min, max), internal::FormatInteger(*target),
                    [target, min, max](std::string_view v) { return internal::ReadInteger(v, min, max, target); },
                    std::move(help));
  }

  /// A finite number in [min, max] (decimal or exponent notation; NaN and infinities refused).
  template <std::floating_point T>
  Flag& Real(std::string name, T* target, double min, double max, std::string help) {
    return AddValue(std::move(name), "X", internal::DescribeReal(min, max),
                    internal::FormatReal(*target),
                    [target, min, max](std::string_view v) {
                      double parsed = 0;
                      std::string problem = internal::ReadReal(v, min, max, &parsed);
                      if (problem.empty()) *target = static_cast<T>(parsed);
                      return problem;
                    },
                    std::move(help));
  }

  /// One of named values, e.g. {{"voxel", Codec::kVoxel}, {"draco", Codec::kDraco}}; names match
  /// regardless of ASCII case (`--set a` is `--set A`).
  template <typename T>
  Flag& Enum(std::string name, T* target, std::vector<std::pair<std::string, T>> choices, std::string help) {
    std::vector<std::string> names;
    std::vector<T> values;
    std::string current;
    for (auto& [n, v] : choices) {
      if (current.empty() && v == *target) current = n;
      names.push_back(std::move(n));
      values.push_back(std::move(v));
    }
    std::string expected = internal::Cat({"one of ", internal::JoinChoices(names)});
    return AddValue(std::move(name), "NAME", std::move(expected), std::move(current),
                    [target, names = std::move(names), values = std::move(values)](std::string_view v) {
                      const auto i = internal::FindChoice(v, names);
                      if (!i) return std::string("is not a known name");
                      *target = values[*i];
                      return std::string();
                    },
                    std::move(help));
  }

  /// Enum over text: one of `names`, stored as declared (`--set a` stores "A").
  Flag& Choice(std::string name, std::string* target, const std::vector<std::string>& names, std::string help);

  /// A comma-separated, non-empty list of whole numbers, each in [min, max] ("1,2,4,8"); it
  /// replaces the target's default list.
  template <std::integral T>
  Flag& IntList(std::string name, std::vector<T>* target, T min, T max, std::string help) {
    std::string current;
    for (const T& v : *target) {
      if (!current.empty()) current += ',';
      current += internal::FormatInteger(v);
    }
    return AddValue(std::move(name), "N,N,...",
                    internal::Cat({"a comma-separated list of ", internal::DescribeInteger(min, max, true)}),
                    std::move(current),
                    [target, min, max](std::string_view text) {
                      return ReadList<T>(text, target, [min, max](std::string_view item, T* out) {
                        return internal::ReadInteger(item, min, max, out);
                      });
                    },
                    std::move(help));
  }

  /// A comma-separated, non-empty list of named values ("draco,raw"), names as in Enum.
  template <typename T>
  Flag& EnumList(std::string name, std::vector<T>* target, std::vector<std::pair<std::string, T>> choices,
                 std::string help) {
    std::vector<std::string> names;
    std::vector<T> values;
    for (auto& [n, v] : choices) {
      names.push_back(std::move(n));
      values.push_back(std::move(v));
    }
    std::string current;
    for (const T& v : *target) {
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (values[i] == v) {
          if (!current.empty()) current += ',';
          current += names[i];
          break;
        }
      }
    }
    std::string expected = internal::Cat({"a comma-separated list of ", internal::JoinChoices(names)});
    return AddValue(std::move(name), "NAME,...", std::move(expected), std::move(current),
                    [target, names = std::move(names), values = std::move(values)](std::string_view text) {
                      return ReadList<T>(text, target, [&names, &values](std::string_view item, T* out) {
                        const auto i = internal::FindChoice(item, names);
                        if (!i) return std::string("is not a known name");
                        *out = values[*i];
                        return std::string();
                      });
                    },
                    std::move(help));
  }

  /// A text flag that may be given many times (`--pcd a.pcd --pcd b.pcd`), collected in order;
  /// the first occurrence replaces the target's defaults.
  Flag& Repeated(std::string name, std::vector<std::string>* target, std::string help);

  /// Parses `args` (without the program name) over `env` (may be empty: no environment) over
  /// the targets' defaults. `--help` or `-h` stops parsing with an OK status and sets
  /// help_requested(). Errors are kInvalidArgument, and each names the flag (or variable), the
  /// value and what was expected: an unknown flag, a missing value, a positional argument, a
  /// malformed, non-finite or out-of-range value, a required flag not given. Targets parsed
  /// before an error keep their new values.
  Status Parse(const std::vector<std::string>& args, const EnvLookup& env);

  /// Whether the last Parse met --help or -h.
  bool help_requested() const { return help_requested_; }

  /// The --help text: `about`, then every flag with its variable, help, values and default.
  std::string Usage() const;

  /// Every flag's name and the value its target held when the flag was declared (so a table
  /// declared over a parsed configuration lists the effective values), in declaration order.
  /// A Secret flag shows "<redacted>" when set and "" when empty.
  std::vector<std::pair<std::string, std::string>> ShownValues() const;

  /// For a main(): parses argv over the process environment. Returns nullopt to go on, or the
  /// exit status to return now: 0 after printing Usage() for --help, 2 after UsageError() for a
  /// bad command line.
  std::optional<int> ParseCommandLine(int argc, const char* const* argv);

  /// Prints "<program>: <message>" and a pointer to --help on stderr; returns 2, the exit status
  /// of a bad command line (for checks across flags that the table cannot make).
  int UsageError(const std::string& message) const;

 private:
  Flag& AddValue(std::string name, std::string value_name, std::string expected, std::string default_text,
                 std::function<std::string(std::string_view)> read, std::string help);
  Flag& Add(Flag flag);
  // Index of the flag of that name in flags_, or nullopt.
  std::optional<std::size_t> Find(std::string_view name) const;

  // Reads every comma-separated item with `read_item`; the target changes only when all are good.
  template <typename T, typename ReadItem>
  static std::string ReadList(std::string_view text, std::vector<T>* target, const ReadItem& read_item) {
    std::vector<T> items;
    for (std::string_view item : internal::SplitCommas(text)) {
      T value{};
      if (item.empty()) return "has an empty item";
      if (std::string problem = read_item(item, &value); !problem.empty()) {
        return internal::Cat({"has an item '", item, "' that ", problem});
      }
      items.push_back(std::move(value));
    }
    if (items.empty()) return "is an empty list";
    *target = std::move(items);
    return std::string();
  }

  std::string program_, about_;
  std::deque<Flag> flags_;  // a deque: the Flag& an adder returned stays valid
  bool help_requested_ = false;
};

}  // namespace pointcull::flags

#endif  // POINTCULL_SERVICE_FLAGS_FLAG_TABLE_H_
