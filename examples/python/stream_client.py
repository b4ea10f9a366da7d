#!/usr/bin/env python3
"""A PointCull robot client written from the protocol alone, without the PointCull SDK.

It builds every frame payload itself (the 24-byte PCUL header, CRC-32, a RAW or a Draco body),
streams them to a pointcull-server over pointcull.v1.ClassifierService/Stream and prints every
message the server answers with: SessionAccepted, one FrameResult per frame and any
ThresholdUpdate.

    protoc -I PROTOS --python_out=GEN --grpc_python_out=GEN \\
        --plugin=protoc-gen-grpc_python=/usr/bin/grpc_python_plugin PROTOS/pointcull/v1/classifier.proto
    PYTHONPATH=GEN python3 stream_client.py --target 127.0.0.1:50051

(Debian 12: protoc from protobuf-compiler, grpc_python_plugin from protobuf-compiler-grpc. Debian's
python3-grpc-tools bundles protoc 3.5.1, which refuses the proto's `optional` field; a current
`pip install grpcio-tools` works too: python3 -m grpc_tools.protoc with the same arguments, no
--plugin.)

Draco bodies come from Debian's `draco_encoder` (package `draco`), which this script runs on a
small PLY file it writes; `--draco-file FILE.drc` sends Draco bitstreams made elsewhere (the Node
example writes them with draco3d: `node stream_client.js --write-draco DIR`).

Exit status: 0 only when the session was accepted, every frame sent got its FrameResult, in order
and without a FrameError, and the stream ended with status OK; 1 otherwise; 2 for bad arguments
or a missing tool.

Needs: python3-grpcio, python3-protobuf and, for the Draco frames, draco (Debian 12).
"""

import argparse
import os
import queue
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zlib

try:
    import grpc
    from google.protobuf.timestamp_pb2 import Timestamp
except ImportError as e:  # pragma: no cover - a setup problem, not a protocol one
    sys.exit(f"stream_client.py: {e}: install python3-grpcio and python3-protobuf")
try:
    from pointcull.v1 import classifier_pb2 as pb
    from pointcull.v1 import classifier_pb2_grpc as pb_grpc
except ImportError as e:  # pragma: no cover
    sys.exit(f"stream_client.py: {e}: generate the stubs (protoc, see the docstring) and put their "
             "directory on PYTHONPATH")

# --------------------------------------------------------------------------------------------
# The payload container (client_sdk/include/pointcull/payload_header.h), little endian:
#   0 magic "PCUL"  4 version u8 (1)  5 codec u8  6 flags u16  8 point_count u32
#   12 body_bytes u32  16 CRC-32 of the body u32  20 width u16  22 height u16
# The codec byte uses the same numbers as the proto's Codec enum (RAW 1, DRACO 2, ...).
# The CRC is the IEEE 802.3 / zlib one, so zlib.crc32 computes it.

PAYLOAD_HEADER = struct.Struct("<4sBBHIIIHH")
assert PAYLOAD_HEADER.size == 24
PAYLOAD_VERSION = 1


def make_payload(codec, point_count, body, width=0, height=0, flags=0):
    """Header + body. width/height only for organized clouds (width * height == point_count)."""
    header = PAYLOAD_HEADER.pack(b"PCUL", PAYLOAD_VERSION, codec, flags, point_count, len(body),
                                 zlib.crc32(body) & 0xFFFFFFFF, width, height)
    return header + body


# RAW body: 16 bytes a point, x y z float32 little endian, then r g b a bytes.
RAW_POINT = struct.Struct("<fffBBBB")


def raw_body(points):
    return b"".join(RAW_POINT.pack(x, y, z, r, g, b, 255) for x, y, z, r, g, b in points)


# --------------------------------------------------------------------------------------------
# A synthetic frame: what a robot's filter leaves of a tabletop scene, one point per 1-cm voxel
# (the server expects frames voxelized at the session's voxel edge, CullingSettings.voxel_size_m).
# Sensor frame: x right, y down, z forward, metres. A table top 0.4 m below the camera and a box
# standing on it, seen from the front and above; `shift` moves the scene as a robot's motion would.

VOXEL = 0.01


def tabletop_scene(shift=0.0):
    pts = []
    table_y = 0.40
    for i in range(-30, 31):           # table: 0.6 m wide ...
        for k in range(0, 50):         # ... 0.5 m deep, from 0.9 m ahead
            pts.append((i * VOXEL + shift, table_y, 0.9 + k * VOXEL, 120, 100, 80))
    # A 12 x 16 x 10 cm box (w x h x d) on the table, centred 1.1 m ahead.
    bx0, bx1 = -0.06 + shift, 0.06 + shift
    by0, by1 = table_y - 0.16, table_y - VOXEL
    bz0, bz1 = 1.05, 1.15
    nx, ny, nz = (round((bx1 - bx0) / VOXEL), round((by1 - by0) / VOXEL), round((bz1 - bz0) / VOXEL))
    for i in range(nx + 1):            # front face (toward the sensor)
        for j in range(ny + 1):
            pts.append((bx0 + i * VOXEL, by0 + j * VOXEL, bz0, 200, 40, 40))
    for i in range(nx + 1):            # top face
        for k in range(1, nz + 1):
            pts.append((bx0 + i * VOXEL, by0, bz0 + k * VOXEL, 220, 60, 60))
    for j in range(1, ny + 1):         # left side face, as seen from a camera slightly left
        for k in range(1, nz + 1):
            pts.append((bx0, by0 + j * VOXEL, bz0 + k * VOXEL, 180, 30, 30))
    return pts


def write_ply(path, points):
    """Binary PLY with float x y z and uchar red green blue, which draco_encoder reads."""
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\n"
                 f"element vertex {len(points)}\n"
                 "property float x\nproperty float y\nproperty float z\n"
                 "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                 "end_header\n").encode("ascii"))
        vertex = struct.Struct("<fffBBB")
        for p in points:
            f.write(vertex.pack(*p))


def draco_point_count(stream):
    """Points a Draco point-cloud bitstream declares (int32 after its 11-byte header)."""
    if len(stream) < 15 or stream[:5] != b"DRACO":
        raise ValueError("not a Draco bitstream")
    return struct.unpack_from("<i", stream, 11)[0]


def draco_encode(encoder, points, scratch, index):
    """Runs Debian's draco_encoder on a PLY of `points`; returns the Draco bitstream as written."""
    ply = os.path.join(scratch, f"frame{index}.ply")
    drc = os.path.join(scratch, f"frame{index}.drc")
    write_ply(ply, points)
    # -point_cloud: a point cloud, not a mesh; -qp 11: positions quantized to 11 bits (Draco's
    # default); -cl 7: the default compression level (kd-tree coder).
    proc = subprocess.run([encoder, "-point_cloud", "-i", ply, "-o", drc, "-qp", "11", "-cl", "7"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0 or not os.path.exists(drc):
        raise RuntimeError(f"draco_encoder failed ({proc.returncode}): {proc.stdout.strip()}")
    with open(drc, "rb") as f:
        return f.read()


# --------------------------------------------------------------------------------------------
# Printing what the server says

def codec_name(value):
    return pb.Codec.Name(value) if value in pb.Codec.values() else str(value)


def print_accepted(a):
    lim = a.limits
    print(f"accepted: session {a.session_id} (resumed {a.resumed}) threshold {a.entropy_threshold:.4f}"
          f" server {a.server_version} replica {a.replica_id}")
    print(f"  model {a.model.model_id or '(none)'} {a.model.version} labels {list(a.model.labels)}")
    print(f"  limits: {lim.max_message_bytes} bytes/message, {lim.max_points_per_frame} points/frame,"
          f" {lim.max_in_flight_frames} in flight, {lim.max_frames_per_second:g} frames/s,"
          f" codecs {[codec_name(c) for c in lim.codecs]}")


def print_result(r, codec):
    head = f"result {r.sequence} ({codec}):"
    if r.HasField("error"):
        print(f"{head} ERROR {pb.FrameErrorCode.Name(r.error.code)}: {r.error.message}")
        return
    t = r.timings
    print(f"{head} {r.decoded_point_count} points decoded, {len(r.objects)} object(s), threshold"
          f" {r.entropy_threshold:.4f}, server {t.total_us} us (decode {t.decode_us})"
          f"{', frame_id ' + r.frame_id if r.frame_id else ''}")
    for o in r.objects:
        c = o.centroid
        print(f"  track {o.track_id}: {o.label} (id {o.label_id}) p={o.confidence:.2f}"
              f" {o.point_count} points at ({c.x:.3f}, {c.y:.3f}, {c.z:.3f})")


def print_threshold(u):
    print(f"threshold {u.previous_threshold:.4f} -> {u.threshold:.4f}"
          f" ({pb.ThresholdChangeReason.Name(u.reason)}, frame {u.caused_by_sequence},"
          f" {u.matches} match(es), {u.mismatches} mismatch(es))")


# --------------------------------------------------------------------------------------------

def build_frames(args, scratch):
    """[(codec value, codec name, payload, point count)] in sending order."""
    frames = []
    for i in range(args.raw_frames):
        pts = tabletop_scene(shift=0.005 * i)
        frames.append((pb.CODEC_RAW, "raw", make_payload(pb.CODEC_RAW, len(pts), raw_body(pts)), len(pts)))
    if args.draco_frames > 0:
        encoder = args.draco_encoder or shutil.which("draco_encoder")
        if not encoder:
            print("stream_client.py: draco_encoder not found: install Debian's package 'draco', "
                  "or pass --draco-frames 0", file=sys.stderr)
            raise SystemExit(2)
        for i in range(args.draco_frames):
            pts = tabletop_scene(shift=0.005 * (args.raw_frames + i))
            stream = draco_encode(encoder, pts, scratch, i)
            n = draco_point_count(stream)
            if n != len(pts):
                print(f"note: draco_encoder wrote {n} points of {len(pts)}")
            frames.append((pb.CODEC_DRACO, "draco", make_payload(pb.CODEC_DRACO, n, stream), n))
    for path in args.draco_file:
        with open(path, "rb") as f:
            stream = f.read()
        n = draco_point_count(stream)
        frames.append((pb.CODEC_DRACO, f"draco {os.path.basename(path)}",
                       make_payload(pb.CODEC_DRACO, n, stream), n))
    return frames


def run(args):
    with tempfile.TemporaryDirectory(prefix="pointcull-py-") as scratch:
        frames = build_frames(args, scratch)
    if not frames:
        print("nothing to send")
        return 2

    # The request stream: a queue the generator below drains; None half-closes the stream.
    requests = queue.Queue()

    def request_iterator():
        while True:
            item = requests.get()
            if item is None:
                return
            yield item

    start = pb.SessionStart(
        robot_id=args.robot_id,
        # entropy_threshold left unset: the session starts at the server's ThresholdPolicy.initial.
        # A robot that carries a threshold over (a resume) sends it; SessionAccepted says which
        # threshold is in effect, and a SESSION_START ThresholdUpdate follows when it differs.
        culling=pb.CullingSettings(mode=pb.CULL_MODE_SEND_ALL, voxel_size_m=VOXEL),
        supported_codecs=[pb.CODEC_DRACO, pb.CODEC_RAW],
        sensor=pb.SensorDescription(model="synthetic tabletop (python example)"),
        sdk_version="",            # not the PointCull SDK: counted as "unknown"
    )
    requests.put(pb.StreamRequest(start=start))

    failures = []
    sent = {}                      # sequence -> codec name, for frames sent and not yet answered
    answered = 0
    last_sequence = 0

    def send_frames(limits):
        """Runs on its own thread so responses keep being read while frames go out."""
        interval = 1.0 / limits.max_frames_per_second if limits.max_frames_per_second > 0 else 0.0
        interval = max(interval, args.interval)
        for seq, (codec, name, payload, n) in enumerate(frames, start=1):
            if len(payload) + 64 > limits.max_message_bytes:
                failures.append(f"frame {seq}: {len(payload)} bytes is over the server's limit")
                break
            ts = Timestamp()
            ts.GetCurrentTime()
            sent[seq] = name
            requests.put(pb.StreamRequest(frame=pb.Frame(
                sequence=seq, capture_time=ts, codec=codec, payload=payload, point_count=n,
                raw_bytes=16 * n, frame_id="camera_optical")))
            print(f"sent frame {seq}: {name}, {n} points, {len(payload)} bytes")
            time.sleep(interval)
        requests.put(None)         # half-close: no more frames; the server answers the rest and ends

    channel = grpc.insecure_channel(args.target)
    try:
        grpc.channel_ready_future(channel).result(timeout=args.timeout)
    except grpc.FutureTimeoutError:
        print(f"could not connect to {args.target} within {args.timeout:g} s")
        channel.close()
        return 1
    stub = pb_grpc.ClassifierServiceStub(channel)
    call = stub.Stream(request_iterator(), timeout=args.timeout)
    sender = None
    try:
        for response in call:
            kind = response.WhichOneof("kind")
            if kind == "accepted":
                print_accepted(response.accepted)
                missing = [codec_name(c) for c in {f[0] for f in frames}
                           if c not in response.accepted.limits.codecs]
                if missing:
                    failures.append(f"server does not decode {missing}")
                    requests.put(None)
                    continue
                sender = threading.Thread(target=send_frames, args=(response.accepted.limits,), daemon=True)
                sender.start()
            elif kind == "threshold_update":
                print_threshold(response.threshold_update)
            elif kind == "result":
                r = response.result
                name = sent.pop(r.sequence, None)
                print_result(r, name or "?")
                if name is None:
                    failures.append(f"result for sequence {r.sequence}, which is not a frame awaiting one")
                elif r.sequence <= last_sequence:
                    failures.append(f"result {r.sequence} out of order (after {last_sequence})")
                last_sequence = max(last_sequence, r.sequence)
                if r.HasField("error"):
                    failures.append(f"frame {r.sequence} ({name}): {pb.FrameErrorCode.Name(r.error.code)}:"
                                    f" {r.error.message}")
                answered += 1
            else:
                failures.append(f"unexpected response {response}")
        print(f"stream ended: {call.code().name}")
    except grpc.RpcError as e:
        failures.append(f"stream ended {e.code().name}: {e.details()}")
    finally:
        requests.put(None)
        channel.close()
    if sender is None and not failures:
        failures.append("no SessionAccepted")
    if sender is not None:
        sender.join(timeout=5)
    if sent:
        failures.append(f"frames without a result: {sorted(sent)}")

    print(f"{len(frames)} frame(s) built, {answered} answered, {len(failures)} problem(s)")
    for f in failures:
        print(f"FAIL: {f}")
    return 0 if not failures and answered == len(frames) else 1


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--target", required=True, help="pointcull-server address, HOST:PORT")
    p.add_argument("--robot-id", default="python-example-robot")
    p.add_argument("--raw-frames", type=int, default=3, help="RAW frames to send (default 3)")
    p.add_argument("--draco-frames", type=int, default=3,
                   help="Draco frames to encode with draco_encoder and send (default 3)")
    p.add_argument("--draco-encoder", help="path of draco_encoder (default: from PATH)")
    p.add_argument("--draco-file", action="append", default=[], metavar="FILE.drc",
                   help="also send this Draco point-cloud bitstream as a frame (repeatable)")
    p.add_argument("--interval", type=float, default=0.05, help="seconds between frames (default 0.05)")
    p.add_argument("--timeout", type=float, default=60.0, help="deadline of the whole stream, seconds")
    args = p.parse_args()
    if args.raw_frames < 0 or args.draco_frames < 0:
        p.error("frame counts must be >= 0")
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
