#ifndef POINTCULL_TESTS_SUPPORT_TCP_PROXY_H_
#define POINTCULL_TESTS_SUPPORT_TCP_PROXY_H_

// A loopback TCP relay between a client and a server, for network faults no gRPC API can make:
// cut every connection mid-stream (RST, as when a robot loses power), or stop relaying while
// keeping the sockets open (a half-open connection: a Wi-Fi link that drops without a FIN).

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace pointcull::testing {

class TcpProxy {
 public:
  /// Relays 127.0.0.1:port() to `upstream_port` on 127.0.0.1.
  explicit TcpProxy(int upstream_port);
  ~TcpProxy();
  TcpProxy(const TcpProxy&) = delete;
  TcpProxy& operator=(const TcpProxy&) = delete;

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  /// Bytes relayed client -> server so far.
  long long upstream_bytes() const { return upstream_bytes_.load(); }
  /// Resets every open connection (both sides see ECONNRESET) and keeps accepting new ones.
  void CutAll();
  /// Relays `more` further client -> server bytes, then resets every connection: a cut at an exact
  /// point of the stream (e.g. inside a large message).
  void CutAfterUpstreamBytes(long long more) { cut_at_ = upstream_bytes_.load() + more; }
  /// Stops relaying in both directions; sockets stay open, so neither side sees anything.
  void Blackhole() { blackhole_ = true; }

 private:
  struct Link {
    int client = -1, server = -1;
  };
  void AcceptLoop();
  void Pump(int from, int to, bool upstream);

  int listen_fd_ = -1;
  int port_ = 0;
  int upstream_port_;
  std::atomic<bool> stop_{false}, blackhole_{false};
  std::atomic<long long> upstream_bytes_{0};
  std::atomic<long long> cut_at_{-1};
  std::atomic<bool> cut_requested_{false};
  std::atomic<bool> cutting_{false};  // pumps leave, also a blackholed one  // by a pump at cut_at_; the acceptor performs it
  std::mutex mu_, cut_mu_;
  std::vector<Link> links_;
  std::vector<std::thread> threads_;
  std::thread acceptor_;
};

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_TCP_PROXY_H_
