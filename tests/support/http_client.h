#ifndef POINTCULL_TESTS_SUPPORT_HTTP_CLIENT_H_
#define POINTCULL_TESTS_SUPPORT_HTTP_CLIENT_H_

// Just enough HTTP/1.0 for the tests: GET on loopback (metrics endpoints, Prometheus' API).

#include <string>

namespace pointcull::testing {

struct HttpResponse {
  int status = 0;  // 0 when the connection failed
  std::string body;
};

HttpResponse HttpGet(int port, const std::string& path_and_query);
/// Percent-encodes everything but unreserved characters (a PromQL expression in a query string).
std::string UrlEncode(const std::string& text);

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_HTTP_CLIENT_H_
