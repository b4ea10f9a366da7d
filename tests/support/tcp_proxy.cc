#include "support/tcp_proxy.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace pointcull::testing {
namespace {

void Reset(int fd) {
  // SO_LINGER 0 makes close() send RST instead of FIN: the peer sees the connection torn.
  linger l{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_LINGER, &l, sizeof(l));
  close(fd);
}

}  // namespace

TcpProxy::TcpProxy(int upstream_port) : upstream_port_(upstream_port) {
  listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  if (bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || listen(listen_fd_, 64) != 0) {
    throw std::runtime_error("TcpProxy: cannot listen");
  }
  socklen_t len = sizeof(addr);
  getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  acceptor_ = std::thread([this] { AcceptLoop(); });
}

TcpProxy::~TcpProxy() {
  stop_ = true;
  shutdown(listen_fd_, SHUT_RDWR);
  acceptor_.join();
  CutAll();
  close(listen_fd_);
}

void TcpProxy::AcceptLoop() {
  while (!stop_) {
    if (cut_requested_.exchange(false)) CutAll();
    pollfd p{listen_fd_, POLLIN, 0};
    if (poll(&p, 1, 20) <= 0) continue;
    const int client = accept(listen_fd_, nullptr, nullptr);
    if (client < 0) continue;
    const int server = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = htons(static_cast<std::uint16_t>(upstream_port_));
    if (connect(server, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      close(client);
      close(server);
      continue;
    }
    std::lock_guard<std::mutex> lock(mu_);
    links_.push_back(Link{client, server});
    threads_.emplace_back([this, client, server] { Pump(client, server, true); });
    threads_.emplace_back([this, client, server] { Pump(server, client, false); });
  }
}

void TcpProxy::Pump(int from, int to, bool upstream) {
  char buffer[16384];
  while (!stop_ && !cutting_) {
    if (blackhole_) {  // hold everything: bytes stay unread, nothing is answered
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    pollfd p{from, POLLIN, 0};
    const int ready = poll(&p, 1, 50);
    if (ready == 0) continue;
    if (ready < 0 || blackhole_) continue;
    ssize_t n = read(from, buffer, sizeof(buffer));
    if (n <= 0) break;
    bool cut = false;
    if (upstream) {
      const long long limit = cut_at_.load();
      if (limit >= 0 && upstream_bytes_ + n >= limit) {
        n = static_cast<ssize_t>(std::max(0LL, limit - upstream_bytes_.load()));
        cut = true;
      }
      upstream_bytes_ += n;
    }
    for (ssize_t sent = 0; sent < n;) {
      // MSG_NOSIGNAL: a peer reset by CutAll must not SIGPIPE the test process.
      const ssize_t w = send(to, buffer + sent, static_cast<std::size_t>(n - sent), MSG_NOSIGNAL);
      if (w <= 0) return;
      sent += w;
    }
    if (cut) {
      cut_at_ = -1;
      cut_requested_ = true;
      return;
    }
  }
}

void TcpProxy::CutAll() {
  std::lock_guard<std::mutex> cut_lock(cut_mu_);
  std::vector<Link> links;
  std::vector<std::thread> threads;
  {
    std::lock_guard<std::mutex> lock(mu_);
    links.swap(links_);
    threads.swap(threads_);
  }
  // Wake the pumps (shutdown), let them exit, then close with RST: closing under a running pump
  // could hand its descriptor number to another socket.
  cutting_ = true;
  for (const Link& l : links) {
    shutdown(l.client, SHUT_RDWR);
    shutdown(l.server, SHUT_RDWR);
  }
  for (std::thread& t : threads) t.join();
  cutting_ = false;
  for (const Link& l : links) {
    Reset(l.client);
    Reset(l.server);
  }
}

}  // namespace pointcull::testing
