#ifndef POINTCULL_SERVICE_GRPC_ROBOT_AUTH_H_
#define POINTCULL_SERVICE_GRPC_ROBOT_AUTH_H_

// Who a stream speaks for, and which sessions it may resume.
//
// Tokens: each robot presents "authorization: Bearer <token>" on its stream; the server holds only
// SHA-256 digests of the tokens (a leaked token file grants nothing), one line per robot:
//   <robot_id> sha256:<64 hex digits>          (# starts a comment)
// `pointcull-server --hash-token` prints such a line. A stream whose token is missing or unknown
// ends UNAUTHENTICATED; one whose SessionStart names another robot ends PERMISSION_DENIED.
//
// Sessions: replicas keep no session state, so ownership travels in the id itself: a session id is
// 8 random bytes and the first 8 bytes of HMAC-SHA256(session key, robot id, those bytes), 32 hex
// digits. Any replica with the same key can check that the robot resuming a session is the robot
// it was issued to; an id guessed or taken from another robot is refused PERMISSION_DENIED.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "pointcull/status.h"

namespace pointcull::service {

class RobotAuthenticator {
 public:
  /// `tokens_text` is the token file's content (empty: no token check, robot ids are taken as
  /// sent). `session_key_hex` is 32+ hex digits shared by every replica; empty uses a built-in key,
  /// which is refused when tokens are on (ids would be forgeable by anyone who reads this source).
  static Result<RobotAuthenticator> Create(const std::string& tokens_text, const std::string& session_key_hex);

  bool tokens_enabled() const { return !robot_of_digest_.empty(); }

  /// The robot a stream may speak for, from its "authorization" metadata values: UNAUTHENTICATED
  /// when tokens are on and none matches. nullopt robot = any (tokens off).
  absl::Status Authenticate(const std::vector<std::string>& authorization_values,
                            std::optional<std::string>& robot) const;

  /// PERMISSION_DENIED unless `robot_id` is what the stream authenticated as.
  absl::Status CheckRobot(const std::optional<std::string>& authenticated, const std::string& robot_id) const;

  std::string IssueSessionId(const std::string& robot_id) const;
  bool SessionBelongsTo(const std::string& session_id, const std::string& robot_id) const;

  /// "<robot_id> sha256:<hex>": the token file line for a token.
  static std::string TokenFileLine(const std::string& robot_id, const std::string& token);

 private:
  std::map<std::string, std::string> robot_of_digest_;  // hex digest -> robot id
  std::vector<std::uint8_t> session_key_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_ROBOT_AUTH_H_
