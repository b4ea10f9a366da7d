// Python bindings of the robot SDK (pybind11 + numpy): the culler, the codecs and the session.
// Frames are numpy arrays of x, y, z (metres, sensor frame) and r, g, b (0..255): shape (N, 6), or
// (H, W, 6) for an organized frame whose invalid pixels are NaN. Every call that does C++ work
// (culling, encoding, decoding, submitting, flushing, stopping) releases the GIL; the session's
// callbacks run on its network thread and take the GIL to call Python.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "pointcull/codec.h"
#include "pointcull/culler.h"
#include "pointcull/session.h"
#include "pointcull/version.h"

namespace py = pybind11;

namespace pointcull::python {
namespace {

using FrameArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// The array's points (with the GIL held: it reads the array).
PointCloud CloudOf(const FrameArray& xyzrgb) {
  const py::buffer_info info = xyzrgb.request();
  const bool organized = info.ndim == 3;
  if (!(info.ndim == 2 || organized) || info.shape[static_cast<std::size_t>(info.ndim - 1)] != 6) {
    throw py::value_error("a frame is a float array of shape (N, 6) or (H, W, 6): x, y, z, r, g, b");
  }
  PointCloud cloud;
  const auto* v = static_cast<const float*>(info.ptr);
  const auto n = static_cast<std::size_t>(info.size / 6);
  cloud.points.resize(n);
  const auto channel = [](float c) {
    return static_cast<std::uint8_t>(c >= 255.0F ? 255.0F : (c > 0.0F ? c + 0.5F : 0.0F));
  };
  for (std::size_t i = 0; i < n; ++i, v += 6) {
    cloud.points[i] = PointXYZRGB{v[0], v[1], v[2], channel(v[3]), channel(v[4]), channel(v[5]), 255};
  }
  cloud.width = organized ? static_cast<std::uint32_t>(info.shape[1]) : static_cast<std::uint32_t>(n);
  cloud.height = organized ? static_cast<std::uint32_t>(info.shape[0]) : 1;
  return cloud;
}

py::array_t<float> ArrayOf(const PointCloud& cloud) {
  py::array_t<float> out({static_cast<py::ssize_t>(cloud.size()), py::ssize_t{6}});
  float* v = out.mutable_data();
  for (const PointXYZRGB& p : cloud.points) {
    *v++ = p.x, *v++ = p.y, *v++ = p.z;
    *v++ = p.r, *v++ = p.g, *v++ = p.b;
  }
  return out;
}

[[noreturn]] void Raise(const Status& s) { throw std::runtime_error(s.ToString()); }

Codec CodecNamed(const std::string& name) {
  auto codec = ParseCodec(name.c_str());
  if (!codec.ok()) throw py::value_error(codec.status().message());
  return *codec;
}

std::chrono::system_clock::time_point WallTime(double seconds) {
  return std::chrono::system_clock::time_point(std::chrono::duration_cast<std::chrono::system_clock::duration>(
      std::chrono::duration<double>(seconds)));
}

double Seconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

const char* OutcomeName(CullOutcome o) {
  switch (o) {
    case CullOutcome::kEncoded: return "encoded";
    case CullOutcome::kCulled: return "culled";
    case CullOutcome::kError: return "error";
  }
  return "error";
}

const char* OutcomeName(SubmitOutcome o) {
  switch (o) {
    case SubmitOutcome::kQueued: return "queued";
    case SubmitOutcome::kCulled: return "culled";
    case SubmitOutcome::kError: return "error";
  }
  return "error";
}

CullerOptions CullerOptionsOf(float voxel_size_m, double initial_threshold, const std::string& codec) {
  CullerOptions o;
  o.filter.voxel_size_m = voxel_size_m;
  o.policy.initial_threshold = initial_threshold;
  o.encode.codec = CodecNamed(codec);
  return o;
}

py::dict ResultDict(const FrameResultInfo& r) {
  py::list objects;
  for (const ObjectLabel& o : r.objects) {
    py::dict d;
    d["track_id"] = o.track_id;
    d["label"] = o.label;
    d["confidence"] = o.confidence;
    d["centroid"] = py::make_tuple(o.centroid[0], o.centroid[1], o.centroid[2]);
    d["bbox_min"] = py::make_tuple(o.bbox_min[0], o.bbox_min[1], o.bbox_min[2]);
    d["bbox_max"] = py::make_tuple(o.bbox_max[0], o.bbox_max[1], o.bbox_max[2]);
    d["point_count"] = o.point_count;
    objects.append(d);
  }
  py::dict d;
  d["sequence"] = r.sequence;
  d["objects"] = objects;
  d["error"] = r.error.ok() ? py::object(py::none()) : py::object(py::str(r.error.ToString()));
  d["threshold"] = r.threshold;
  d["decoded_points"] = r.decoded_points;
  d["analysed_depth_m"] = r.analysed_depth_m;
  d["stamp"] = Seconds(r.stamp.capture_time);
  d["frame_id"] = r.stamp.frame_id;
  d["model_id"] = r.model_id;
  d["capture_to_result_s"] = std::chrono::duration<double>(r.capture_to_result).count();
  return d;
}

// Calls a Python callback from the session's network thread; an exception in it is reported the
// way Python reports exceptions it cannot raise (sys.unraisablehook), and the session goes on.
template <typename... Args>
void CallPython(const py::function& f, Args&&... args) {
  py::gil_scoped_acquire gil;
  try {
    f(std::forward<Args>(args)...);
  } catch (py::error_already_set& e) {
    e.discard_as_unraisable("pointcull.Session callback");
  }
}

// A Python callable the session's network thread may hold: its last reference can go on that
// thread (a callback copy outlives a replaced one), so it is released with the GIL taken.
std::shared_ptr<py::function> Held(py::function f) {
  return std::shared_ptr<py::function>(new py::function(std::move(f)), [](py::function* p) {
    py::gil_scoped_acquire gil;
    delete p;
  });
}

// The session and its Python callbacks. Destroyed (and stopped) with the GIL released: the
// network thread may be waiting for the GIL to run a callback.
class PySession {
 public:
  explicit PySession(std::unique_ptr<Session> s) : session_(std::move(s)) {}
  ~PySession() {
    py::gil_scoped_release release;
    session_.reset();
  }
  Session& get() { return *session_; }
  std::shared_ptr<py::function> on_result, on_threshold;

 private:
  std::unique_ptr<Session> session_;
};

}  // namespace

PYBIND11_MODULE(pointcull, m) {
  m.doc() = "PointCull's robot SDK: cull, encode and stream point clouds to a PointCull service.";
  m.attr("__version__") = POINTCULL_VERSION_STRING;

  py::class_<CullResult>(m, "CullResult")
      .def_property_readonly("outcome", [](const CullResult& r) { return OutcomeName(r.outcome); })
      .def_readonly("entropy", &CullResult::entropy)
      .def_readonly("threshold", &CullResult::threshold)
      .def_readonly("forced", &CullResult::forced)
      .def_readonly("point_count", &CullResult::point_count)
      .def_readonly("raw_bytes", &CullResult::raw_bytes)
      .def_property_readonly("payload",
                             [](const CullResult& r) {
                               return py::bytes(reinterpret_cast<const char*>(r.payload.data()), r.payload.size());
                             })
      .def_property_readonly("error", [](const CullResult& r) {
        return r.error.ok() ? py::object(py::none()) : py::object(py::str(r.error.ToString()));
      });

  py::class_<Culler>(m, "Culler")
      .def(py::init([](float voxel_size_m, double initial_threshold, const std::string& codec) {
             auto c = Culler::Create(CullerOptionsOf(voxel_size_m, initial_threshold, codec));
             if (!c.ok()) Raise(c.status());
             return std::move(c).value();
           }),
           py::arg("voxel_size_m") = 0.01F, py::arg("initial_threshold") = 0.02, py::arg("codec") = "voxel")
      .def(
          "process",
          [](Culler& c, const FrameArray& xyzrgb) {
            const PointCloud cloud = CloudOf(xyzrgb);
            py::gil_scoped_release release;
            return c.Process(cloud, std::chrono::steady_clock::now());
          },
          py::arg("xyzrgb"), "Filters, voxelizes and decides one frame; the payload when it is to be sent.")
      .def_property("threshold", &Culler::threshold, [](Culler& c, double t) {
        if (Status s = c.SetThreshold(t); !s.ok()) Raise(s);
      });

  m.def(
      "encode",
      [](const FrameArray& xyzrgb, const std::string& codec) {
        const PointCloud cloud = CloudOf(xyzrgb);
        EncodeOptions o;
        o.codec = CodecNamed(codec);
        Result<std::vector<std::uint8_t>> payload = [&] {
          py::gil_scoped_release release;
          return EncodePayload(cloud, o);
        }();
        if (!payload.ok()) Raise(payload.status());
        return py::bytes(reinterpret_cast<const char*>(payload->data()), payload->size());
      },
      py::arg("xyzrgb"), py::arg("codec") = "voxel", "A payload (PCUL header + body) of the frame's points.");
  m.def(
      "decode",
      [](const py::bytes& payload) {
        const std::string bytes = payload;
        Result<PointCloud> cloud = [&] {
          py::gil_scoped_release release;
          return DecodePayload(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                               DecodeLimits{});
        }();
        if (!cloud.ok()) Raise(cloud.status());
        return ArrayOf(*cloud);
      },
      py::arg("payload"), "The points of a payload, shape (N, 6).");
  m.def("codec_in_this_build", [](const std::string& codec) { return CodecInThisBuild(CodecNamed(codec)); });

  py::class_<PySession>(m, "Session")
      .def(py::init([](const std::string& target, const std::string& robot_id, float voxel_size_m,
                       double initial_threshold, const std::string& codec, const std::string& bearer_token,
                       const std::string& traceparent) {
             SessionOptions o;
             o.target = target;
             o.robot_id = robot_id;
             o.culler = CullerOptionsOf(voxel_size_m, initial_threshold, codec);
             o.bearer_token = bearer_token;
             o.traceparent = traceparent;
             auto s = Session::Start(o);
             if (!s.ok()) Raise(s.status());
             return std::make_unique<PySession>(std::move(s).value());
           }),
           py::arg("target"), py::arg("robot_id"), py::arg("voxel_size_m") = 0.01F,
           py::arg("initial_threshold") = 0.02, py::arg("codec") = "voxel", py::arg("bearer_token") = "",
           py::arg("traceparent") = "")
      .def_property_readonly("trace_id", [](PySession& s) { return s.get().trace_id(); },
                             "The session's W3C trace id: search the server's log for it.")
      .def_property_readonly("model_id", [](PySession& s) { return s.get().model_id(); })
      .def_property_readonly("session_id", [](PySession& s) { return s.get().session_id(); })
      .def(
          "on_result",
          [](PySession& s, py::function f) {
            s.on_result = Held(std::move(f));
            std::shared_ptr<py::function> keep = s.on_result;
            s.get().OnResult([keep](const FrameResultInfo& r) {
              py::gil_scoped_acquire gil;
              CallPython(*keep, ResultDict(r));
            });
          },
          "f(result: dict) on the session's network thread, for every answered frame.")
      .def("on_threshold",
           [](PySession& s, py::function f) {
             s.on_threshold = Held(std::move(f));
             std::shared_ptr<py::function> keep = s.on_threshold;
             s.get().OnThresholdUpdate([keep](const ThresholdChange& c) {
               py::gil_scoped_acquire gil;
               py::dict d;
               d["threshold"] = c.threshold;
               d["previous"] = c.previous;
               d["reason"] = ThresholdChangeReasonName(c.reason);
               d["caused_by_sequence"] = c.caused_by_sequence;
               CallPython(*keep, d);
             });
           })
      .def(
          "submit",
          [](PySession& s, const FrameArray& xyzrgb, std::optional<double> stamp, const std::string& frame_id) {
            const PointCloud cloud = CloudOf(xyzrgb);
            FrameStamp frame_stamp;
            if (stamp) frame_stamp.capture_time = WallTime(*stamp);
            frame_stamp.frame_id = frame_id;
            SubmitInfo info;
            SubmitOutcome outcome;
            {
              py::gil_scoped_release release;
              outcome = s.get().Submit(cloud, frame_stamp, std::chrono::steady_clock::now(), &info);
            }
            if (outcome == SubmitOutcome::kError) Raise(info.error);
            return py::make_tuple(OutcomeName(outcome), info.sequence);
          },
          py::arg("xyzrgb"), py::arg("stamp") = py::none(), py::arg("frame_id") = "",
          "Culls, encodes and queues a frame (stamp: the sensor's time, seconds since the epoch); "
          "returns (outcome, sequence). Never waits for the network.")
      .def(
          "flush",
          [](PySession& s, double timeout_s) {
            py::gil_scoped_release release;
            return s.get().Flush(std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000)));
          },
          py::arg("timeout_s") = 10.0)
      .def("counters",
           [](PySession& s) {
             const SessionCounters c = s.get().counters();
             py::dict d;
             d["captured"] = c.captured, d["culled"] = c.culled, d["sent"] = c.sent;
             d["acknowledged"] = c.acknowledged, d["lost"] = c.lost, d["congestion_dropped"] = c.congestion_dropped;
             d["shed"] = c.shed, d["window"] = c.window;
             d["threshold"] = c.threshold, d["connected"] = c.connected;
             return d;
           })
      .def("stop", [](PySession& s) {
        py::gil_scoped_release release;
        s.get().Stop();
      });
}

}  // namespace pointcull::python
