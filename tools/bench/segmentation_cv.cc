#include "bench/segmentation_cv.h"

#include <cstdio>
#include <cstdlib>
#include <tuple>

#include "core/convexity_segmenter.h"
#include "core/normals.h"
#include "core/rim_merge.h"
#include "core/voxel_neighbourhood.h"

namespace pointcull::bench {
namespace {

// What a candidate changes, for comparing two of them.
auto Varied(const service::PipelineOptions& o) {
  const auto& s = o.segmenter;
  return std::make_tuple(s.patches.smooth_angle_deg, s.patches.max_growing_curvature, s.patches.patch_size_m,
                         s.between_faces.concave_tolerance_deg, s.within_face.concave_tolerance_deg,
                         s.between_faces.max_step_m, s.within_face.max_step_m, s.between_faces.sanity_criterion,
                         s.within_face.sanity_criterion, s.colour_join_distance, s.attached_part_ratio, s.occlusion.max_gap_m,
                         s.occlusion.depth_margin_m, o.rim_merge.enabled,
                         o.rim_merge.max_rms_m);
}

// Scenes of every group but `held_out` ("" = every group), summed.
std::pair<int, double> Fit(const std::vector<SceneScore>& scores, const std::string& held_out) {
  int recovered = 0;
  double iou = 0;
  for (const SceneScore& s : scores) {
    if (s.group == held_out) continue;
    recovered += s.recovered;
    iou += s.iou_sum;
  }
  return {recovered, iou};
}

bool Neighbours(const SegmentationCandidate& a, const SegmentationCandidate& b) {
  int distance = 0;
  for (std::size_t i = 0; i < a.coordinates.size() && i < b.coordinates.size(); ++i) {
    distance += std::abs(a.coordinates[i] - b.coordinates[i]);
  }
  return distance == 1;
}

std::size_t Choose(const std::vector<SegmentationCandidate>& candidates,
                   const std::vector<std::vector<SceneScore>>& scores, const std::string& held_out) {
  std::vector<std::pair<int, double>> fit(scores.size());
  for (std::size_t c = 0; c < scores.size(); ++c) fit[c] = Fit(scores[c], held_out);
  std::size_t best = 0;
  std::tuple<int, double, double> best_key{-1, 0, 0};
  for (std::size_t c = 0; c < scores.size(); ++c) {
    double around = 0;
    int count = 0;
    for (std::size_t o = 0; o < scores.size(); ++o) {
      if (Neighbours(candidates[c], candidates[o])) around += fit[o].first, ++count;
    }
    const std::tuple<int, double, double> key{fit[c].first, count ? around / count : 0, fit[c].second};
    if (key > best_key) best_key = key, best = c;
  }
  return best;
}

}  // namespace

bool SameSegmentation(const service::PipelineOptions& a, const service::PipelineOptions& b) {
  return Varied(a) == Varied(b);
}

std::vector<SegmentationCandidate> SegmentationGrid(const service::PipelineOptions& base) {
  std::vector<SegmentationCandidate> grid;
  const std::vector<float> smooths{10.0F, 15.0F, 20.0F}, curvatures{0.03F, 0.05F, 0.08F}, patches{0.03F, 0.04F},
      concaves{5.0F, 10.0F, 15.0F}, face_concaves{25.0F, 40.0F}, steps{0.0F, 0.006F, 0.01F}, attached{0.0F, 0.15F, 0.3F},
      gaps{0.0F, 0.05F, 0.10F, 0.15F}, rims{0.005F, 0.008F};
  for (int i0 = 0; i0 < static_cast<int>(smooths.size()); ++i0) {
    for (int i1 = 0; i1 < static_cast<int>(curvatures.size()); ++i1) {
      for (int i2 = 0; i2 < static_cast<int>(patches.size()); ++i2) {
        for (int i3 = 0; i3 < static_cast<int>(concaves.size()); ++i3) {
          for (int i4 = 0; i4 < static_cast<int>(face_concaves.size()); ++i4) {
           for (int i5 = 0; i5 < static_cast<int>(steps.size()); ++i5) {  // step 0: no step test
            for (int i7 = 0; i7 < static_cast<int>(attached.size()); ++i7) {  // 0: no attached parts join
            for (int i8 = 0; i8 < static_cast<int>(gaps.size()); ++i8) {  // 0: no gap is an occlusion
            // The rim merge is part of the method (a hollow object seen from above shows two walls
            // that never touch, whatever the scene); how close to one circle its rims must lie is
            // a parameter like the others.
            for (int i6 = 0; i6 < static_cast<int>(rims.size()); ++i6) {
              const float smooth = smooths[i0], curvature = curvatures[i1], patch = patches[i2], concave = concaves[i3],
                          face_concave = face_concaves[i4], step = steps[i5], rim_rms = rims[i6],
                          part = attached[i7], gap = gaps[i8];
              SegmentationCandidate c{"", base, {i0, i1, i2, i3, i4, i5, i7, i8, i6}};
              auto& s = c.options.segmenter;
              s.patches.smooth_angle_deg = smooth;
              s.patches.max_growing_curvature = curvature;
              s.patches.patch_size_m = patch;
              s.between_faces.concave_tolerance_deg = concave;
              s.within_face.concave_tolerance_deg = face_concave;
              s.between_faces.max_step_m = s.within_face.max_step_m = step;
              s.attached_part_ratio = part;
              s.occlusion.max_gap_m = gap;
              c.options.rim_merge.max_rms_m = rim_rms;
              char name[140];
              std::snprintf(name, sizeof name,
                            "smooth %2.0f curv %.2f patch %.0fcm concave %2.0f/%2.0f step %2.0fmm parts %.2f gap %2.0fcm "
                            "rim rms %s",
                            smooth, curvature, patch * 100, concave, face_concave, step * 1000, part, gap * 100,
                            rim_rms < 0.006F ? "5mm" : "8mm");
              c.name = name;
              grid.push_back(std::move(c));
            }
            }
            }
           }
          }
        }
      }
    }
  }
  return grid;
}

CrossValidation LeaveOneGroupOut(const std::vector<Scene>& scenes, const std::vector<MosdFrame>& frames,
                                 const std::vector<SegmentationCandidate>& candidates) {
  CrossValidation cv;
  cv.candidates = candidates;
  cv.scores.assign(candidates.size(), {});
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    const MosdFrame& f = frames[k];
    const auto& points = f.filtered.cloud.points;
    const service::SupportPlane plane = service::SupportPlaneOf(f.filtered.stats);
    // Neighbours and normals do not depend on what the grid varies: once per scene (the pipeline's
    // Describe computes them the same way; the bench checks the defaults against it).
    const service::PipelineOptions& base = candidates.front().options;
    const service::Neighbourhood neighbours = service::FindNeighbours(points, base.voxel_size_m, base.neighbour_radius_m);
    std::vector<float> curvature;
    const std::vector<service::Normal> normals = service::EstimateNormals(points, neighbours, &curvature);
    std::vector<std::vector<std::uint32_t>> segmented;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      const service::PipelineOptions& o = candidates[c].options;
      // Candidates that differ only in the rim merge share one segmentation.
      const bool same_segmenter =
          c > 0 && SameSegmentation(
                       [&] { auto p = candidates[c - 1].options; p.rim_merge = o.rim_merge; return p; }(), o);
      if (!same_segmenter) segmented = service::SegmentByConvexity(points, neighbours, normals, curvature, o.segmenter);
      auto clusters = segmented;
      if (plane && o.rim_merge.enabled) service::MergeClustersSharingARim(points, *plane, o.rim_merge, clusters);
      cv.scores[c].push_back(Score(scenes[k], f, ClusterOfRawPoint(f, clusters)));
    }
  }
  for (const std::string& group : GroupsOf(scenes)) {
    CrossValidation::Fold fold;
    fold.held_out = group;
    fold.chosen = Choose(cv.candidates, cv.scores, group);
    for (const SceneScore& s : cv.scores[fold.chosen]) {
      if (s.group != group) continue;
      fold.objects += s.objects;
      fold.recovered += s.recovered;
    }
    cv.folds.push_back(fold);
  }
  cv.all_in = Choose(cv.candidates, cv.scores, "");
  return cv;
}

}  // namespace pointcull::bench
