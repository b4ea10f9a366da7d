#include "support/nginx_balancer.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <thread>

namespace pointcull::testing {

bool WaitForTcp(int port, std::chrono::seconds timeout, const std::string& ipv4) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET, ipv4.c_str(), &addr.sin_addr);
    const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
    close(fd);
    if (ok) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::string DeployBalancerConfig(const std::map<std::string, std::string>& replacements) {
  std::ifstream in(std::string(POINTCULL_SOURCE_DIR) + "/deploy/nginx/pointcull-grpc.conf");
  std::string out;
  for (std::string line; std::getline(in, line);) {
    const std::size_t mark = line.find("# pointcull:");
    const auto it = mark == std::string::npos ? replacements.end() : replacements.find(line.substr(mark + 12));
    out += it == replacements.end() ? line + "\n" : it->second;
  }
  return out;
}

std::vector<std::string> WriteNginxConfig(const std::string& dir, const std::string& balancer_config) {
  std::ofstream(dir + "/pointcull-grpc.conf") << balancer_config;
  std::ofstream(dir + "/nginx.conf") << "daemon off;\nworker_processes 1;\npid " << dir << "/nginx.pid;\n"
                                     << "error_log " << dir << "/nginx.log warn;\nevents {}\nhttp {\n"
                                     << "  access_log off;\n  client_body_temp_path " << dir << "/body;\n"
                                     << "  proxy_temp_path " << dir << "/proxy;\n  fastcgi_temp_path " << dir
                                     << "/fastcgi;\n  uwsgi_temp_path " << dir << "/uwsgi;\n  scgi_temp_path " << dir
                                     << "/scgi;\n  include " << dir << "/pointcull-grpc.conf;\n}\n";
  return {"-p", dir, "-c", dir + "/nginx.conf"};
}

}  // namespace pointcull::testing
