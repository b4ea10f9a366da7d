// The deployment files parse with the tools that consume them. No Docker engine or Kubernetes
// cluster runs here: docker-compose only validates its file (`config`), and kubectl's client-side
// dry run talks to a fake discovery server (below). Debian 12 has no kubectl package: without one
// that test says so and is skipped.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <fstream>
#include <iterator>
#include <atomic>
#include <map>
#include <thread>
#include <vector>

#include "pointcull/version.h"
#include "support/child_process.h"
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>

namespace {

using ::pointcull::testing::ReadFile;
using ::pointcull::testing::TempPath;

const std::string kSource = POINTCULL_SOURCE_DIR;

// Runs `command`, returning its exit code and output (stdout and stderr).
int RunCommand(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) output += buffer.data();
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(DeployConfigTest, ComposeFileIsValidAndMountsTheBalancerConfigTheScaleTestRuns) {
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/docker-compose"))
      << "docker-compose is missing: scripts/install-deps.sh installs Debian's package";
  std::string out;
  ASSERT_EQ(RunCommand("docker-compose -f " + kSource + "/deploy/docker-compose.yml config", out), 0) << out;
  EXPECT_NE(out.find("deploy/nginx/pointcull-grpc.conf:/etc/nginx/conf.d/default.conf"), std::string::npos) << out;
  EXPECT_NE(out.find("deploy/prometheus/prometheus.yml:/etc/prometheus/prometheus.yml"), std::string::npos);
  EXPECT_NE(out.find("scale: 3"), std::string::npos) << "three classifier replicas";
}

// The balancer file exactly as compose mounts it (Docker's resolver, the `classifier` name):
// nginx itself parses it. Its runs with replicas are the scale and balancer-scaling tests.
TEST(DeployConfigTest, TheShippedBalancerConfigParses) {
  const std::string dir = TempPath("pointcull-nginx-t");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/nginx.conf") << "pid " << dir << "/nginx.pid;\nerror_log " << dir << "/error.log;\nevents {}\n"
                                     << "http {\n  include " << kSource << "/deploy/nginx/pointcull-grpc.conf;\n}\n";
  std::string out;
  EXPECT_EQ(RunCommand("/usr/sbin/nginx -t -p " + dir + " -c " + dir + "/nginx.conf", out), 0) << out;
  EXPECT_NE(out.find("syntax is ok"), std::string::npos) << out;
  std::filesystem::remove_all(dir);
}

TEST(DeployConfigTest, PrometheusConfigIsValid) {
  std::string out;
  ASSERT_EQ(RunCommand("promtool check config " + kSource + "/deploy/prometheus/prometheus.yml", out), 0) << out;
}

// A FAKE Kubernetes API server: it answers only the discovery requests kubectl makes before a
// client-side dry run, with the real groups, versions and kinds of the resources deploy/k8s uses.
// Nothing else of Kubernetes runs (no cluster can here); kubectl then parses every manifest and maps
// each apiVersion/kind against this list, so a misspelt kind or a retired version fails.
class FakeKubeDiscovery {
 public:
  FakeKubeDiscovery() {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(addr);
    bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    listen(fd_, 16);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeKubeDiscovery() {
    stop_ = true;
    shutdown(fd_, SHUT_RDWR);
    close(fd_);
    thread_.join();
  }
  int port() const { return port_; }

 private:
  static std::string Body(const std::string& path) {
    const std::map<std::string, std::vector<std::array<std::string, 2>>> resources = {
        {"v1", {{"configmaps", "ConfigMap"}, {"services", "Service"}}},
        {"apps/v1", {{"deployments", "Deployment"}}},
        {"autoscaling/v2", {{"horizontalpodautoscalers", "HorizontalPodAutoscaler"}}},
        {"policy/v1", {{"poddisruptionbudgets", "PodDisruptionBudget"}}},
        {"networking.k8s.io/v1", {{"ingresses", "Ingress"}}}};
    if (path == "/version") return R"({"major":"1","minor":"29","gitVersion":"v1.29.0-fake"})";
    if (path == "/api") return R"({"kind":"APIVersions","versions":["v1"],"serverAddressByClientCIDRs":[]})";
    if (path == "/apis") {
      std::string groups;
      for (const auto& [gv, list] : resources) {
        const std::size_t slash = gv.find('/');
        if (slash == std::string::npos) continue;
        const std::string entry = R"({"groupVersion":")" + gv + R"(","version":")" + gv.substr(slash + 1) + R"("})";
        groups += std::string(groups.empty() ? "" : ",") + R"({"name":")" + gv.substr(0, slash) +
                  R"(","versions":[)" + entry + R"(],"preferredVersion":)" + entry + "}";
      }
      return R"({"kind":"APIGroupList","apiVersion":"v1","groups":[)" + groups + "]}";
    }
    for (const auto& [gv, list] : resources) {
      if (path != "/api/" + gv && path != "/apis/" + gv) continue;
      std::string items;
      for (const auto& [name, kind] : list) {
        items += std::string(items.empty() ? "" : ",") + R"({"name":")" + name + R"(","singularName":"","namespaced":true,"kind":")" +
                 kind + R"(","verbs":["create","get","list"]})";
      }
      return R"({"kind":"APIResourceList","apiVersion":"v1","groupVersion":")" + gv + R"(","resources":[)" + items + "]}";
    }
    return "";
  }

  void Serve() {
    while (!stop_) {
      const int client = accept(fd_, nullptr, nullptr);
      if (client < 0) continue;
      std::string request;
      char buffer[4096];
      ssize_t n;
      while (request.find("\r\n\r\n") == std::string::npos && (n = read(client, buffer, sizeof buffer)) > 0) {
        request.append(buffer, static_cast<std::size_t>(n));
      }
      const std::size_t start = request.find(' ') + 1;
      std::string path = request.substr(start, request.find(' ', start) - start);
      path = path.substr(0, path.find('?'));
      const std::string body = Body(path);
      const std::string response =
          (body.empty() ? std::string("HTTP/1.1 404 Not Found\r\n") : std::string("HTTP/1.1 200 OK\r\n")) +
          "Content-Type: application/json\r\nConnection: close\r\nContent-Length: " + std::to_string(body.size()) +
          "\r\n\r\n" + body;
      if (write(client, response.data(), response.size()) < 0) {
        // kubectl gave up on this request; the next one is answered anyway.
      }
      close(client);
    }
  }

  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// `kubectl kustomize` (Debian's kubernetes-client: kubectl 1.20 with kustomize v2, and later ones)
// renders an overlay; empty when kubectl is missing or the overlay does not render.
std::string RenderOverlay(const std::string& overlay, std::string& output) {
  const std::string rendered = TempPath("pointcull-kustomize-" + overlay) + ".yaml";
  if (RunCommand("kubectl kustomize " + kSource + "/deploy/k8s/overlays/" + overlay + " > " + rendered, output) != 0) {
    return "";
  }
  return rendered;
}

bool HaveKubectl() {
  std::string out;
  return RunCommand("command -v kubectl", out) == 0;
}

#define POINTCULL_NEED_KUBECTL()                                                                       \
  do {                                                                                                 \
    if (!HaveKubectl()) {                                                                              \
      if (std::getenv("POINTCULL_REQUIRE_DATA") != nullptr) FAIL() << "kubectl missing (scripts/install-deps.sh installs kubernetes-client)"; \
      GTEST_SKIP() << "SKIPPED: kubectl is not installed (Debian: kubernetes-client); the manifests were not checked"; \
    }                                                                                                  \
  } while (0)

TEST(DeployConfigTest, BothOverlaysRenderAndPassAClientSideDryRun) {
  POINTCULL_NEED_KUBECTL();
  FakeKubeDiscovery api;
  for (const std::string overlay : {"dev", "prod"}) {
    std::string out;
    const std::string rendered = RenderOverlay(overlay, out);
    ASSERT_FALSE(rendered.empty()) << overlay << ": " << out;
    ASSERT_EQ(RunCommand("kubectl --server=http://127.0.0.1:" + std::to_string(api.port()) +
                             " create --dry-run=client --validate=false -f " + rendered,
                         out),
              0)
        << overlay << ": " << out;
    for (const char* created : {"configmap/pointcull-settings", "deployment.apps/pointcull-classifier",
                                "service/pointcull-classifier ", "service/pointcull-classifier-headless",
                                "horizontalpodautoscaler.autoscaling/pointcull-classifier",
                                "poddisruptionbudget.policy/pointcull-classifier",
                                "ingress.networking.k8s.io/pointcull-classifier"}) {
      EXPECT_NE(out.find(created), std::string::npos) << overlay << ": " << created << " in:\n" << out;
    }
    std::filesystem::remove(rendered);
  }
}

// What each environment gets, read from kustomize's own output: the hardening of the base survives
// the overlays, prod logs JSON and watches its model, dev runs one replica with frame lines.
TEST(DeployConfigTest, TheOverlaysKeepTheHardeningAndSetTheirEnvironment) {
  POINTCULL_NEED_KUBECTL();
  std::string out;
  const std::string prod_file = RenderOverlay("prod", out), dev_file = RenderOverlay("dev", out);
  ASSERT_FALSE(prod_file.empty() || dev_file.empty()) << out;
  const std::string prod = ReadFile(prod_file), dev = ReadFile(dev_file);
  const std::string image = std::string("image: pointcull-server:") + POINTCULL_VERSION_STRING;
  for (const auto& [name, text] : {std::pair{"prod", prod}, std::pair{"dev", dev}}) {
    for (const std::string& setting : {std::string("runAsNonRoot: true"), std::string("readOnlyRootFilesystem: true"),
                                       std::string("allowPrivilegeEscalation: false"), std::string("type: RuntimeDefault"),
                                       std::string("- ALL"), image}) {
      EXPECT_NE(text.find(setting), std::string::npos) << name << " lacks " << setting;
    }
  }
  EXPECT_NE(prod.find("POINTCULL_LOG_FORMAT: json"), std::string::npos);
  EXPECT_NE(prod.find("POINTCULL_MODEL_WATCH: \"30\""), std::string::npos);
  EXPECT_NE(prod.find("namespace: pointcull\n"), std::string::npos);
  EXPECT_NE(dev.find("POINTCULL_LOG_LEVEL: debug"), std::string::npos);
  EXPECT_NE(dev.find("replicas: 1\n"), std::string::npos);
  std::filesystem::remove(prod_file);
  std::filesystem::remove(dev_file);
}

// What the manifests promise an operator, checked in the files themselves (no cluster runs here):
// the image is the release's tag everywhere, and the classifier runs without root, privileges,
// capabilities or a writable root filesystem, under the runtime's seccomp profile.
std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(DeployConfigTest, TheImageIsTheReleasesTagAndTheClassifierRunsHardened) {
  const std::string tag = std::string("pointcull-server:") + POINTCULL_VERSION_STRING;
  const std::string k8s = ReadText(kSource + "/deploy/k8s/base/deployment.yaml");
  const std::string compose = ReadText(kSource + "/deploy/docker-compose.yml");
  const std::string dockerfile = ReadText(kSource + "/Dockerfile");
  ASSERT_FALSE(k8s.empty());
  ASSERT_FALSE(compose.empty());
  ASSERT_FALSE(dockerfile.empty());
  for (const auto& [name, text] : {std::pair{"deployment.yaml", k8s}, std::pair{"docker-compose.yml", compose}}) {
    EXPECT_NE(text.find("image: " + tag), std::string::npos) << name << " does not run " << tag;
    EXPECT_EQ(text.find("pointcull-server:latest"), std::string::npos) << name;
  }
  EXPECT_NE(dockerfile.find(std::string("ARG VERSION=") + POINTCULL_VERSION_STRING), std::string::npos);
  EXPECT_NE(dockerfile.find("org.opencontainers.image.version=\"${VERSION}\""), std::string::npos);
  for (const char* setting : {"runAsNonRoot: true", "readOnlyRootFilesystem: true", "allowPrivilegeEscalation: false",
                              "seccompProfile: {type: RuntimeDefault}", "capabilities: {drop: [ALL]}",
                              "mountPath: /tmp"}) {
    EXPECT_NE(k8s.find(setting), std::string::npos) << "deployment.yaml lacks " << setting;
  }
  for (const char* setting : {"read_only: true", "no-new-privileges:true", "cap_drop:", "/tmp:size="}) {
    EXPECT_NE(compose.find(setting), std::string::npos) << "docker-compose.yml lacks " << setting;
  }
}

}  // namespace
