#include "sim/ground_truth.h"

#include <fstream>
#include <sstream>

#include "pointcull/pcd_io.h"

namespace pointcull::sim {

GroundTruth MakeGroundTruth(const Scene& scene, const SimFrame& frame) {
  GroundTruth truth;
  truth.camera = frame.pose;
  for (const SceneObject& o : scene.objects) {
    GroundTruthObject g;
    g.id = o.id;
    g.class_name = ClassName(o.model.cls);
    g.class_id = static_cast<int>(o.model.cls);
    g.x = o.pose.x;
    g.z = o.pose.z;
    g.yaw = o.pose.yaw;
    if (o.id < frame.visible_pixels.size()) g.visible_pixels = frame.visible_pixels[o.id];
    if (o.id < frame.unoccluded_pixels.size()) g.unoccluded_pixels = frame.unoccluded_pixels[o.id];
    truth.objects.push_back(g);
  }
  return truth;
}

Status WriteGroundTruth(const std::string& path, const GroundTruth& t) {
  std::ofstream out(path);
  if (!out) return Status(ErrorCode::kIo, "cannot write " + path);
  out << "camera " << t.camera.position[0] << ' ' << t.camera.position[1] << ' '
      << t.camera.position[2] << ' ' << t.camera.target[0] << ' ' << t.camera.target[1] << ' '
      << t.camera.target[2] << '\n';
  for (const GroundTruthObject& o : t.objects) {
    out << "object " << o.id << ' ' << o.class_name << ' ' << o.class_id << ' ' << o.x << ' '
        << o.z << ' ' << o.yaw << ' ' << o.visible_pixels << ' ' << o.unoccluded_pixels << '\n';
  }
  return out ? Status() : Status(ErrorCode::kIo, "write failed: " + path);
}

Result<GroundTruth> ReadGroundTruth(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status(ErrorCode::kIo, "cannot read " + path);
  GroundTruth t;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string kind;
    s >> kind;
    if (kind == "camera") {
      s >> t.camera.position[0] >> t.camera.position[1] >> t.camera.position[2] >>
          t.camera.target[0] >> t.camera.target[1] >> t.camera.target[2];
    } else if (kind == "object") {
      GroundTruthObject o;
      s >> o.id >> o.class_name >> o.class_id >> o.x >> o.z >> o.yaw >> o.visible_pixels >>
          o.unoccluded_pixels;
      t.objects.push_back(o);
    } else {
      continue;
    }
    if (!s) return Status(ErrorCode::kCorrupt, "malformed ground truth line in " + path + ": " + line);
  }
  return t;
}

Status WriteSimFrame(const std::string& pcd_path, const Scene& scene, const SimFrame& frame) {
  const std::vector<std::uint32_t> labels(frame.object_id.begin(), frame.object_id.end());
  if (Status s = SavePcd(pcd_path, frame.cloud, &labels); !s.ok()) return s;
  std::string gt = pcd_path;
  const auto dot = gt.rfind(".pcd");
  gt = (dot == std::string::npos ? gt : gt.substr(0, dot)) + ".txt";
  return WriteGroundTruth(gt, MakeGroundTruth(scene, frame));
}

}  // namespace pointcull::sim
