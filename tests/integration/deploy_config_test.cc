// The deployment files parse with the tools that consume them. No Docker engine or Kubernetes
// cluster runs here: docker-compose only validates its file (`config`), and kubectl renders the
// manifests offline (`kustomize`; `kubectl create --dry-run=client` needs an API server for
// discovery). Debian 12 has no kubectl package: without one that test says so and is skipped.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>

namespace {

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

TEST(DeployConfigTest, PrometheusConfigIsValid) {
  std::string out;
  ASSERT_EQ(RunCommand("promtool check config " + kSource + "/deploy/prometheus/prometheus.yml", out), 0) << out;
}

TEST(DeployConfigTest, KubernetesManifestsRender) {
  std::string out;
  if (RunCommand("command -v kubectl", out) != 0) {
    GTEST_SKIP() << "SKIPPED: kubectl is not installed (Debian 12 does not package it); "
                    "the Kubernetes manifests were not parsed";
  }
  ASSERT_EQ(RunCommand("kubectl kustomize " + kSource + "/deploy/k8s", out), 0) << out;
  for (const char* kind : {"kind: Deployment", "kind: Service", "kind: HorizontalPodAutoscaler",
                           "kind: PodDisruptionBudget", "kind: ConfigMap", "kind: Ingress", "clusterIP: None",
                           "readinessProbe", "preStop"}) {
    EXPECT_NE(out.find(kind), std::string::npos) << kind;
  }
}

}  // namespace
