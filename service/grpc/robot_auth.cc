#include "grpc/robot_auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <array>
#include <sstream>

namespace pointcull::service {
namespace {

constexpr char kHex[] = "0123456789abcdef";
constexpr std::size_t kNonceBytes = 8, kTagBytes = 8;
// Only for deployments without tokens, where robot ids are self-declared anyway.
constexpr char kBuiltInSessionKey[] = "pointcull-session-key-v1-not-secret";

std::string Hex(const std::uint8_t* data, std::size_t n) {
  std::string out(2 * n, '0');
  for (std::size_t i = 0; i < n; ++i) {
    out[2 * i] = kHex[data[i] >> 4];
    out[2 * i + 1] = kHex[data[i] & 0xF];
  }
  return out;
}

bool FromHex(const std::string& hex, std::vector<std::uint8_t>& out) {
  if (hex.size() % 2 != 0) return false;
  out.clear();
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    auto nibble = [](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      if (c >= 'a' && c <= 'f') return c - 'a' + 10;
      if (c >= 'A' && c <= 'F') return c - 'A' + 10;
      return -1;
    };
    const int hi = nibble(hex[i]), lo = nibble(hex[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out.push_back(static_cast<std::uint8_t>((hi << 4) | lo));
  }
  return true;
}

std::string Sha256Hex(const std::string& text) {
  std::array<std::uint8_t, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest.data(), &length, EVP_sha256(), nullptr);
  return Hex(digest.data(), length);
}

std::string Tag(const std::vector<std::uint8_t>& key, const std::string& robot_id, const std::uint8_t* nonce) {
  std::string message = robot_id;
  message.push_back('\0');
  message.append(reinterpret_cast<const char*>(nonce), kNonceBytes);
  std::array<std::uint8_t, EVP_MAX_MD_SIZE> mac{};
  unsigned int length = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), reinterpret_cast<const unsigned char*>(message.data()),
       message.size(), mac.data(), &length);
  return Hex(mac.data(), kTagBytes);
}

}  // namespace

Result<RobotAuthenticator> RobotAuthenticator::Create(const std::string& tokens_text,
                                                      const std::string& session_key_hex) {
  RobotAuthenticator auth;
  std::istringstream lines(tokens_text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string robot, digest, extra;
    if (!(fields >> robot)) continue;  // blank or comment
    const std::string where = "token file line " + std::to_string(number) + ": ";
    if (!(fields >> digest) || (fields >> extra)) {
      return Status(ErrorCode::kInvalidArgument, where + "expected '<robot_id> sha256:<64 hex digits>'");
    }
    std::vector<std::uint8_t> bytes;
    if (digest.rfind("sha256:", 0) != 0 || digest.size() != 7 + 64 || !FromHex(digest.substr(7), bytes)) {
      return Status(ErrorCode::kInvalidArgument,
                    where + "the digest must be sha256:<64 hex digits> (pointcull-server --hash-token)");
    }
    std::string hex = digest.substr(7);
    for (char& c : hex) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (!auth.robot_of_digest_.emplace(hex, robot).second) {
      return Status(ErrorCode::kInvalidArgument, where + "this token is already listed for another robot");
    }
  }
  if (session_key_hex.empty()) {
    if (auth.tokens_enabled()) {
      return Status(ErrorCode::kInvalidArgument,
                    "--auth-tokens needs --session-key (32+ hex digits, the same on every replica): "
                    "without it session ids could be forged");
    }
    auth.session_key_.assign(kBuiltInSessionKey, kBuiltInSessionKey + sizeof(kBuiltInSessionKey) - 1);
  } else if (!FromHex(session_key_hex, auth.session_key_) || auth.session_key_.size() < 16) {
    return Status(ErrorCode::kInvalidArgument, "--session-key must be at least 32 hex digits");
  }
  return auth;
}

absl::Status RobotAuthenticator::Authenticate(const std::vector<std::string>& authorization_values,
                                              std::optional<std::string>& robot) const {
  robot.reset();
  if (!tokens_enabled()) return absl::OkStatus();
  if (authorization_values.empty()) {
    return absl::UnauthenticatedError("this server requires a robot token: send metadata 'authorization: Bearer <token>'");
  }
  for (const std::string& value : authorization_values) {
    constexpr char kScheme[] = "Bearer ";
    if (value.rfind(kScheme, 0) != 0 || value.size() == sizeof(kScheme) - 1) continue;
    const std::string digest = Sha256Hex(value.substr(sizeof(kScheme) - 1));
    // The map lookup compares digests, not tokens: timing reveals nothing usable about a token.
    const auto it = robot_of_digest_.find(digest);
    if (it != robot_of_digest_.end()) {
      robot = it->second;
      return absl::OkStatus();
    }
  }
  return absl::UnauthenticatedError("the bearer token is not one this server knows");
}

absl::Status RobotAuthenticator::CheckRobot(const std::optional<std::string>& authenticated,
                                            const std::string& robot_id) const {
  if (!authenticated || *authenticated == robot_id) return absl::OkStatus();
  return absl::PermissionDeniedError("this token belongs to robot '" + *authenticated +
                                     "'; it may not open sessions as robot '" + robot_id + "'");
}

std::string RobotAuthenticator::IssueSessionId(const std::string& robot_id) const {
  std::array<std::uint8_t, kNonceBytes> nonce{};
  if (RAND_bytes(nonce.data(), static_cast<int>(nonce.size())) != 1) {
    throw std::runtime_error("no randomness for a session id");
  }
  return Hex(nonce.data(), nonce.size()) + Tag(session_key_, robot_id, nonce.data());
}

bool RobotAuthenticator::SessionBelongsTo(const std::string& session_id, const std::string& robot_id) const {
  std::vector<std::uint8_t> bytes;
  if (session_id.size() != 2 * (kNonceBytes + kTagBytes) || !FromHex(session_id, bytes)) return false;
  const std::string expected = Tag(session_key_, robot_id, bytes.data());
  const std::string given = session_id.substr(2 * kNonceBytes);
  return CRYPTO_memcmp(expected.data(), given.data(), expected.size()) == 0;
}

std::string RobotAuthenticator::TokenFileLine(const std::string& robot_id, const std::string& token) {
  return robot_id + " sha256:" + Sha256Hex(token);
}

}  // namespace pointcull::service
