// The whole loop on simulated frames: SDK culler -> real gRPC server with the built-in model ->
// labels, tracks and Algorithm 2's threshold updates back to the culler.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "pointcull/culler.h"
#include "core/frame_pipeline.h"
#include "core/svm_classifier.h"
#include "models/default_model.h"
#include "support/test_server.h"
#include "sim/simulation.h"

namespace pointcull::testing {
namespace {

TEST(VisionStreamTest, ASetALapComesBackLabelledAndDrivesTheThreshold) {
  TestServer server;
  auto stub = server.NewStub();
  TestStream stream(*stub);
  v1::SessionAccepted accepted;
  ASSERT_TRUE(stream.Start("robot-set-a", &accepted));
  EXPECT_EQ(accepted.model().model_id(), "default-sim6");
  ASSERT_EQ(accepted.model().labels_size(), 6);

  CullerOptions options;
  options.policy.initial_threshold = accepted.entropy_threshold();
  auto culler = Culler::Create(options);
  ASSERT_TRUE(culler.ok());
  const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA);
  sim::Renderer renderer;
  sim::SimFrame frame;
  int sent = 0, results = 0, updates = 0, frames_with_all_three = 0;
  double last_update = -1;
  std::map<std::string, int> labels_seen;
  for (std::size_t k = 0; k < lap.poses.size(); ++k) {
    sim::RenderCaptureFrame(renderer, lap, k, 1, frame);
    const CullResult r = (*culler)->Process(frame.cloud, std::chrono::steady_clock::now());
    ASSERT_NE(r.outcome, CullOutcome::kError) << r.error.ToString();
    if (r.outcome != CullOutcome::kEncoded) continue;
    ++sent;
    ASSERT_TRUE(stream.SendFrame(k + 1, options.encode.codec, r.payload, r.point_count));
    // Responses: possibly this frame's threshold update, then its result (the update first, so a
    // robot waiting for the result already has the threshold for its next frame).
    v1::StreamResponse response;
    while (stream.Read(&response)) {
      if (response.has_threshold_update()) {
        const auto& u = response.threshold_update();
        if (u.reason() == v1::THRESHOLD_CHANGE_REASON_SESSION_START) continue;
        ++updates;
        EXPECT_TRUE(u.reason() == v1::THRESHOLD_CHANGE_REASON_LABEL_MATCH ||
                    u.reason() == v1::THRESHOLD_CHANGE_REASON_LABEL_MISMATCH);
        EXPECT_GT(u.matches() + u.mismatches(), 0U);
        EXPECT_EQ(u.caused_by_sequence(), k + 1) << "an update comes before its frame's result";
        ASSERT_TRUE((*culler)->SetThreshold(u.threshold()).ok());
        last_update = u.threshold();
        continue;
      }
      ASSERT_TRUE(response.has_result());
      const auto& result = response.result();
      ASSERT_FALSE(result.has_error()) << result.error().message();
      EXPECT_EQ(result.sequence(), k + 1);
      ++results;
      std::set<std::string> here;
      for (const auto& o : result.objects()) {
        EXPECT_GT(o.track_id(), 0U);
        EXPECT_GT(o.point_count(), 0U);
        EXPECT_LE(o.bounding_box().min().z(), o.centroid().z());
        EXPECT_GE(o.bounding_box().max().z(), o.centroid().z());
        here.insert(o.label());
        ++labels_seen[o.label()];
      }
      frames_with_all_three += here.count("box") && here.count("coffee_can") && here.count("shoe");
      break;
    }
  }
  EXPECT_EQ(results, sent);
  EXPECT_GE(sent, 10);
  EXPECT_GT(updates, 0) << "Algorithm 2 moved the threshold";
  // Every frame of the lap sees the three objects: most results must name all three.
  EXPECT_GE(frames_with_all_three, sent * 2 / 3);
  EXPECT_TRUE(stream.Finish().ok());
  EXPECT_DOUBLE_EQ((*culler)->threshold(), last_update) << "the culler ends on the server's threshold";
}

TEST(VisionStreamTest, TrackIdsPersistThroughSmallMotions) {
  auto model = service::SvmClassifier::Parse(service::DefaultModelText());
  ASSERT_TRUE(model.ok());
  const service::FramePipeline pipeline(service::PipelineOptions{}, model->get());
  service::SessionVision session(pipeline.options(), service::ThresholdPolicyConfig{}, 0.02);
  sim::Capture slow = sim::TestRunCapture(sim::ObjectSet::kA, 1, 120);  // 3 degrees a frame
  FrameFilter filter;
  sim::Renderer renderer;
  sim::SimFrame frame;
  std::map<std::string, std::set<std::uint32_t>> ids_by_label;
  for (std::size_t k = 0; k < 10; ++k) {
    sim::RenderCaptureFrame(renderer, slow, k, 2, frame);
    FilteredFrame filtered;
    filter.Apply(frame.cloud, filtered);
    service::StageTimes times;
    const auto analysis = pipeline.Analyze(filtered.cloud, service::SupportPlaneOf(filtered.stats), session, times);
    // The three largest clusters are the three objects.
    ASSERT_GE(analysis.objects.size(), 3U) << k;
    for (std::size_t i = 0; i < 3; ++i) ids_by_label[analysis.objects[i].label].insert(analysis.objects[i].track_id);
  }
  for (const char* label : {"box", "coffee_can", "shoe"}) {
    ASSERT_TRUE(ids_by_label.count(label)) << label;
    EXPECT_EQ(ids_by_label[label].size(), 1U) << label << " kept one track id over 10 frames";
  }
}

}  // namespace
}  // namespace pointcull::testing
