#include "flags/flag_table.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <system_error>

namespace pointcull::flags {
namespace internal {
namespace {

// Why a text that is not fully an integer was refused: "1.5" deserves a better word than junk.
std::string NotAnInteger(std::string_view text, const char* stopped_at) {
  double real = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), real);
  if (ec == std::errc() && end == text.data() + text.size()) {
    // "1e3" is whole, only not in the digits asked for; "2.5" and "inf" are not whole at all.
    return std::isfinite(real) && std::trunc(real) == real ? "is not in plain decimal digits" : "is not a whole number";
  }
  if (stopped_at == text.data()) return "is not a number";
  return Cat({"has trailing characters '", std::string_view(stopped_at, text.data() + text.size() - stopped_at), "'"});
}

std::string Bounds(const std::string& low, const std::string& high, bool has_low, bool has_high) {
  if (has_low && has_high) return Cat({" in [", low, ", ", high, "]"});
  if (has_low) return Cat({" >= ", low});
  if (has_high) return Cat({" <= ", high});
  return "";
}

char Lower(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; }

bool SameIgnoringCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (Lower(a[i]) != Lower(b[i])) return false;
  }
  return true;
}

}  // namespace

std::string ReadSigned(std::string_view text, std::int64_t min, std::int64_t max, std::int64_t* out) {
  std::int64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, v);
  if (ec == std::errc::result_out_of_range) return "is out of range";
  if (ec != std::errc() || stop != end) return NotAnInteger(text, ec != std::errc() ? text.data() : stop);
  if (v < min || v > max) return "is out of range";
  *out = v;
  return std::string();
}

std::string ReadUnsigned(std::string_view text, std::uint64_t min, std::uint64_t max, std::uint64_t* out) {
  // from_chars refuses a sign for unsigned types; "-4" is still a number, only below the range.
  if (!text.empty() && text[0] == '-') {
    std::int64_t ignored = 0;
    const std::string problem = ReadSigned(text, std::numeric_limits<std::int64_t>::min(), -1, &ignored);
    return problem.empty() ? "is out of range" : problem;
  }
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, v);
  if (ec == std::errc::result_out_of_range) return "is out of range";
  if (ec != std::errc() || stop != end) return NotAnInteger(text, ec != std::errc() ? text.data() : stop);
  if (v < min || v > max) return "is out of range";
  *out = v;
  return std::string();
}

std::string ReadReal(std::string_view text, double min, double max, double* out) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, v);
  if (ec == std::errc::result_out_of_range) return "is out of range";
  if (ec != std::errc()) return "is not a number";
  if (stop != end) return Cat({"has trailing characters '", std::string_view(stop, end - stop), "'"});
  // from_chars reads "nan" and "inf": numbers to it, never a sensible setting here.
  if (!std::isfinite(v)) return "is not finite";
  if (v < min || v > max) return "is out of range";
  *out = v;
  return std::string();
}

std::optional<std::size_t> FindChoice(std::string_view text, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (SameIgnoringCase(text, names[i])) return i;
  }
  return std::nullopt;
}

std::string DescribeSigned(std::int64_t min, std::int64_t max, bool plural) {
  return Cat({plural ? "whole numbers" : "a whole number",
              Bounds(std::to_string(min), std::to_string(max), min != std::numeric_limits<std::int64_t>::min(),
                     max != std::numeric_limits<std::int64_t>::max())});
}

std::string DescribeUnsigned(std::uint64_t min, std::uint64_t max, bool plural) {
  // "[0, 64]" reads better than "<= 64": 0 is where unsigned numbers start anyway.
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  return Cat({plural ? "whole numbers" : "a whole number",
              Bounds(std::to_string(min), std::to_string(max), min != 0 || max != kMax, max != kMax)});
}

std::string DescribeReal(double min, double max) {
  return Cat({"a number", Bounds(FormatReal(min), FormatReal(max), min > std::numeric_limits<double>::lowest(),
                             max < std::numeric_limits<double>::max())});
}

std::string JoinChoices(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

std::string FormatReal(double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

std::string FormatReal(float value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

std::string Cat(std::initializer_list<std::string_view> parts) {
  std::size_t size = 0;
  for (std::string_view p : parts) size += p.size();
  std::string out;
  out.reserve(size);
  for (std::string_view p : parts) out.append(p);
  return out;
}

std::vector<std::string_view> SplitCommas(std::string_view text) {
  std::vector<std::string_view> items;
  if (text.empty()) return items;
  std::size_t at = 0;
  while (true) {
    const std::size_t comma = text.find(',', at);
    items.push_back(text.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    if (comma == std::string_view::npos) return items;
    at = comma + 1;
  }
}

}  // namespace internal

namespace {

Status Invalid(std::string message) { return Status(ErrorCode::kInvalidArgument, std::move(message)); }

std::string ReadBool(std::string_view text, bool* out) {
  if (internal::FindChoice(text, {"true", "1", "yes", "on"})) {
    *out = true;
  } else if (internal::FindChoice(text, {"false", "0", "no", "off"})) {
    *out = false;
  } else {
    return "is not a boolean";
  }
  return std::string();
}

// A following "--x" is the next flag, not a value that was forgotten: `--out --frames 3`.
bool LooksLikeFlag(const std::string& arg) { return arg.size() > 2 && arg.rfind("--", 0) == 0; }

}  // namespace

Flag& Flag::Env(std::string variable) {
  env_ = std::move(variable);
  return *this;
}

Flag& Flag::ValueName(std::string name) {
  value_name_ = std::move(name);
  return *this;
}

Flag& Flag::DefaultText(std::string text) {
  default_text_ = std::move(text);
  return *this;
}

Flag& Flag::Required() {
  required_ = true;
  return *this;
}

FlagTable::FlagTable(std::string program, std::string about) : program_(std::move(program)), about_(std::move(about)) {}

Flag& FlagTable::Add(Flag flag) {
  flags_.push_back(std::move(flag));
  return flags_.back();
}

Flag& FlagTable::AddValue(std::string name, std::string value_name, std::string expected, std::string default_text,
                          std::function<std::string(std::string_view)> read, std::string help) {
  Flag f;
  f.name_ = std::move(name);
  f.value_name_ = std::move(value_name);
  f.expected_ = std::move(expected);
  f.default_text_ = std::move(default_text);
  f.read_ = std::move(read);
  f.help_ = std::move(help);
  return Add(std::move(f));
}

Flag& Flag::Secret() {
  secret_ = true;
  return *this;
}

std::vector<std::pair<std::string, std::string>> FlagTable::ShownValues() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Flag& f : flags_) {
    const std::string& value = f.default_text_;
    out.emplace_back(f.name_, f.secret_ && !value.empty() ? std::string("<redacted>") : value);
  }
  return out;
}

Flag& FlagTable::String(std::string name, std::string* target, std::string help) {
  return AddValue(std::move(name), "TEXT", "", *target,
                  [target](std::string_view v) {
                    *target = std::string(v);
                    return std::string();
                  },
                  std::move(help));
}

Flag& FlagTable::Switch(std::string name, bool* target, std::string help) {
  Flag& f = AddValue(std::move(name), "", "true or false", "",
                     [target](std::string_view v) { return ReadBool(v, target); }, std::move(help));
  f.kind_ = Flag::Kind::kSwitch;
  return f;
}

Flag& FlagTable::Choice(std::string name, std::string* target, const std::vector<std::string>& names,
                        std::string help) {
  std::vector<std::pair<std::string, std::string>> choices;
  for (const std::string& n : names) choices.emplace_back(n, n);
  return Enum(std::move(name), target, std::move(choices), std::move(help));
}

Flag& FlagTable::Repeated(std::string name, std::vector<std::string>* target, std::string help) {
  Flag& f = AddValue(std::move(name), "TEXT", "", "",
                     [target](std::string_view v) {
                       target->emplace_back(v);
                       return std::string();
                     },
                     std::move(help));
  f.kind_ = Flag::Kind::kRepeated;
  f.clear_ = [target] { target->clear(); };
  return f;
}

std::optional<std::size_t> FlagTable::Find(std::string_view name) const {
  for (std::size_t i = 0; i < flags_.size(); ++i) {
    if (flags_[i].name_ == name) return i;
  }
  return std::nullopt;
}

Status FlagTable::Parse(const std::vector<std::string>& args, const EnvLookup& env) {
  help_requested_ = false;
  std::vector<bool> given(flags_.size(), false);
  auto refused = [](const std::string& where, const Flag& f, std::string_view value, const std::string& problem) {
    std::string message = internal::Cat({where, ": '", value, "' ", problem});
    if (!f.expected_.empty()) message += "; expected " + f.expected_;
    return Invalid(std::move(message));
  };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      help_requested_ = true;
      return Status();
    }
    if (!LooksLikeFlag(arg)) return Invalid("unexpected argument '" + arg + "' (flags are --name=value or --name value)");
    const std::size_t eq = arg.find('=');
    const std::string name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    const std::optional<std::size_t> index = Find(name);
    if (!index) return Invalid("unknown flag --" + name);
    Flag* f = &flags_[*index];
    std::string value;
    if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
    } else if (f->kind_ == Flag::Kind::kSwitch) {
      value = "true";
    } else if (i + 1 < args.size() && !LooksLikeFlag(args[i + 1])) {
      value = args[++i];
    } else {
      std::string message = "--" + name + " needs a value";
      if (!f->expected_.empty()) message += " (" + f->value_name_ + ": " + f->expected_ + ")";
      return Invalid(std::move(message));
    }
    if (f->kind_ == Flag::Kind::kRepeated && !given[*index]) f->clear_();
    given[*index] = true;
    if (std::string problem = f->read_(value); !problem.empty()) return refused("--" + name, *f, value, problem);
  }
  for (std::size_t k = 0; k < flags_.size(); ++k) {
    Flag& f = flags_[k];
    if (given[k] || f.env_.empty() || !env) continue;
    const char* value = env(f.env_.c_str());
    if (value == nullptr) continue;
    if (f.kind_ == Flag::Kind::kRepeated) f.clear_();
    given[k] = true;
    if (std::string problem = f.read_(value); !problem.empty()) {
      return refused(f.env_ + " (--" + f.name_ + ")", f, value, problem);
    }
  }
  for (std::size_t k = 0; k < flags_.size(); ++k) {
    const Flag& f = flags_[k];
    if (!f.required_ || given[k]) continue;
    std::string message = "--" + f.name_ + (f.env_.empty() ? "" : " (or " + f.env_ + ")") + " is required";
    if (!f.expected_.empty()) message += " (" + f.value_name_ + ": " + f.expected_ + ")";
    return Invalid(std::move(message));
  }
  return Status();
}

std::string FlagTable::Usage() const {
  std::ostringstream out;
  out << about_;
  if (!about_.empty() && about_.back() != '\n') out << "\n";
  out << "\nflags:\n";
  for (const Flag& f : flags_) {
    out << "  --" << f.name_;
    if (f.kind_ != Flag::Kind::kSwitch) out << " " << f.value_name_;
    if (!f.env_.empty()) out << "  (env " << f.env_ << ")";
    out << "\n";
    std::istringstream help(f.help_);
    for (std::string line; std::getline(help, line);) out << "      " << line << "\n";
    std::string values;
    if (f.kind_ == Flag::Kind::kValue && !f.expected_.empty()) values = f.value_name_ + ": " + f.expected_;
    if (f.kind_ == Flag::Kind::kRepeated) values = "may be given more than once";
    std::string fallback;
    if (f.required_) {
      fallback = "required";
    } else if (!f.default_text_.empty()) {
      fallback = "default: " + f.default_text_;
    }
    if (!values.empty() && !fallback.empty()) values += "; ";
    if (!values.empty() || !fallback.empty()) out << "      " << values << fallback << "\n";
  }
  out << "  --help, -h\n      print this text and exit\n";
  return out.str();
}

std::optional<int> FlagTable::ParseCommandLine(int argc, const char* const* argv) {
  const std::vector<std::string> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  if (Status s = Parse(args, [](const char* name) { return std::getenv(name); }); !s.ok()) {
    return UsageError(s.message());
  }
  if (help_requested_) {
    std::fputs(Usage().c_str(), stdout);
    return 0;
  }
  return std::nullopt;
}

int FlagTable::UsageError(const std::string& message) const {
  std::fprintf(stderr, "%s: %s\nrun '%s --help' for the flags\n", program_.c_str(), message.c_str(), program_.c_str());
  return 2;
}

}  // namespace pointcull::flags
