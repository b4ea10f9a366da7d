#include "pointcull/culler.h"

#include "pointcull_internal/micros.h"

#include <algorithm>
#include <cmath>
#include <exception>

namespace pointcull {
using detail::MicrosSince;

Result<std::unique_ptr<Culler>> Culler::Create(const CullerOptions& options) {
  if (Status s = ValidateFilterOptions(options.filter); !s.ok()) return s;
  if (!std::isfinite(options.policy.initial_threshold) || options.policy.initial_threshold < 0) {
    return Status(ErrorCode::kInvalidArgument, "initial_threshold must be finite and >= 0");
  }
  if (!std::isfinite(options.object_guard.link_m) || options.object_guard.link_m <= 0) {
    return Status(ErrorCode::kInvalidArgument, "object_guard.link_m must be finite and > 0");
  }
  return std::unique_ptr<Culler>(new Culler(options));
}

Culler::Culler(const CullerOptions& options)
    : options_(options), filter_(options.filter), policy_(options.policy), object_counter_(options.object_guard) {}

CullerCounters Culler::counters() const {
  CullerCounters c;
  c.captured = captured_.load();
  c.culled = culled_.load();
  c.sent = sent_.load();
  c.forced = forced_.load();
  c.sent_for_objects = sent_for_objects_.load();
  c.errors = errors_.load();
  c.raw_bytes = raw_bytes_.load();
  c.raw_bytes_sent = raw_bytes_sent_.load();
  c.wire_bytes = wire_bytes_.load();
  return c;
}

CullResult Culler::Process(const PointCloud& frame, std::chrono::steady_clock::time_point capture) {
  CullResult r;
  r.raw_bytes = frame.RawBytes();
  captured_.fetch_add(1);
  raw_bytes_.fetch_add(r.raw_bytes);
  try {
    auto t0 = std::chrono::steady_clock::now();
    filter_.Apply(frame, filtered_);
    r.filter = filtered_.stats;
    r.filter_us = MicrosSince(t0);

    t0 = std::chrono::steady_clock::now();
    r.entropy = SceneEntropy(filtered_.voxel_counts, options_.log_base, options_.parallel_entropy);
    r.entropy_us = MicrosSince(t0);
    r.threshold = policy_.threshold();

    CullVerdict verdict = CullVerdict::kCull;
    if (filtered_.cloud.empty()) {
      r.empty = true;  // nothing to send, and nothing the policy should remember
    } else {
      const ObjectGuardOptions& guard = options_.object_guard;
      const bool guarded = guard.enabled && policy_.mode() != CullMode::kSendAll &&
                           filtered_.cloud.size() <= guard.max_voxels;
      if (guarded) r.objects = object_counter_.Count(filtered_.cloud, filtered_.voxel_counts);
      const bool objects_changed = guarded && objects_last_sent_ && *objects_last_sent_ != r.objects;
      verdict = policy_.Decide(r.entropy, capture, objects_changed);
      // A frame sent without a count leaves the guard without a reference until the next one.
      if (verdict != CullVerdict::kCull) objects_last_sent_ = guarded ? std::optional(r.objects) : std::nullopt;
    }
    if (verdict == CullVerdict::kCull) {
      r.outcome = CullOutcome::kCulled;
      ++culled_since_last_;
      culled_raw_since_last_ += r.raw_bytes;
      culled_.fetch_add(1);
      return r;
    }

    t0 = std::chrono::steady_clock::now();
    auto payload = EncodePayload(filtered_.cloud, options_.encode);
    r.encode_us = MicrosSince(t0);
    if (!payload.ok()) {
      r.outcome = CullOutcome::kError;
      r.error = payload.status();
      errors_.fetch_add(1);
      return r;
    }
    r.outcome = CullOutcome::kEncoded;
    r.forced = verdict == CullVerdict::kSendForced;
    r.objects_changed = verdict == CullVerdict::kSendObjects;
    r.payload = std::move(payload).value();
    r.point_count = static_cast<std::uint32_t>(filtered_.cloud.size());
    r.culled_frames_since_last = culled_since_last_;
    r.culled_raw_bytes_since_last = culled_raw_since_last_;
    culled_since_last_ = 0;
    culled_raw_since_last_ = 0;
    sent_.fetch_add(1);
    if (r.forced) forced_.fetch_add(1);
    if (r.objects_changed) sent_for_objects_.fetch_add(1);
    raw_bytes_sent_.fetch_add(r.raw_bytes);
    wire_bytes_.fetch_add(r.payload.size());
  } catch (const std::exception& e) {
    r.outcome = CullOutcome::kError;
    r.error = Status(ErrorCode::kInternal, std::string("culler failed: ") + e.what());
    errors_.fetch_add(1);
  }
  return r;
}

}  // namespace pointcull
