#ifndef POINTCULL_SERVICE_GRPC_SERVICE_CONTEXT_H_
#define POINTCULL_SERVICE_GRPC_SERVICE_CONTEXT_H_

#include <string>

#include "pointcull/v1/classifier.pb.h"

#include "core/frame_pipeline.h"
#include "core/frame_processor.h"
#include "core/model_store.h"
#include "core/waiting_frames.h"
#include "core/worker_pool.h"
#include "logging/event_log.h"
#include "metrics/server_metrics.h"
#include "grpc/robot_auth.h"
#include "grpc/session_registry.h"
#include "server_config.h"

namespace pointcull::service {

/// What every stream reactor shares. Owned by GrpcServer, outlives every reactor.
struct ServiceContext {
  ServerConfig config;
  std::string replica_id;
  /// The model new sessions are accepted with (each session keeps its own until it ends).
  ModelStore* models = nullptr;
  ThresholdPolicyConfig policy;
  /// The pipeline's options: each session's are made from them (SessionPipelineOptions).
  PipelineOptions pipeline;
  const FrameProcessor* processor = nullptr;
  /// May be null (no metrics).
  ServerMetrics* metrics = nullptr;
  WorkerPool* pool = nullptr;
  /// Every open stream, for draining.
  SessionRegistry* sessions = nullptr;
  /// The per-frame error of a frame over the session's rate (made once: a flooding robot gets it
  /// thousands of times a second).
  std::string rate_limited_message;
  /// The end of a frame's over-budget message, "40 ms budget: not processed" (made once too).
  std::string over_budget_message;
  /// Robot tokens and session ids (always set: without tokens it still binds ids to robots).
  const RobotAuthenticator* auth = nullptr;
  /// Frames of every session waiting for a worker, and what may wait (always set).
  WaitingFrames* waiting = nullptr;
  /// Session events and (at debug level) frames; may be null (nothing logged).
  const EventLog* log = nullptr;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_SERVICE_CONTEXT_H_
