#ifndef POINTCULL_TESTS_SUPPORT_NGINX_BALANCER_H_
#define POINTCULL_TESTS_SUPPORT_NGINX_BALANCER_H_

// The balancer the deployment ships (deploy/nginx/pointcull-grpc.conf) as tests run it: a real
// nginx in the foreground, its files under one scratch directory, the conf's marked lines
// ("# pointcull:<mark>") replaced by what the test needs (its ports, its replicas, its resolver).

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace pointcull::testing {

inline constexpr const char* kNginx = "/usr/sbin/nginx";

/// Waits until something accepts TCP connections on `ipv4`:`port`.
bool WaitForTcp(int port, std::chrono::seconds timeout, const std::string& ipv4 = "127.0.0.1");

/// deploy/nginx/pointcull-grpc.conf with each line marked "# pointcull:<mark>" replaced by
/// `replacements[mark]` (lines of marks not given stay as they are).
std::string DeployBalancerConfig(const std::map<std::string, std::string>& replacements);

/// Writes `dir`/nginx.conf (one worker, in the foreground, every path under `dir`) that includes
/// `balancer_config`, and returns the arguments to start nginx with.
std::vector<std::string> WriteNginxConfig(const std::string& dir, const std::string& balancer_config);

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_NGINX_BALANCER_H_
