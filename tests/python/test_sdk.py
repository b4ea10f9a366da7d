"""The SDK's Python module against the C++ SDK and a real server on loopback.

Run by ctest (PythonSdkTest) with PYTHONPATH at the module in the build tree and
POINTCULL_SERVER, POINTCULL_PARITY naming the server and the C++ payload helper.
"""
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import pointcull


def organized_frame(height=480, width=640, box=80):
    """A tilted wall 1-1.5 m away with a box (half `box` pixels wide) before it, every seventh pixel invalid (NaN)."""
    v, u = np.mgrid[0:height, 0:width].astype(np.float32)
    z = 1.0 + 0.5 * v / height
    frame = np.zeros((height, width, 6), np.float32)
    frame[..., 0] = (u - width / 2) * z / 525.0
    frame[..., 1] = (v - height / 2) * z / 525.0
    frame[..., 2] = z
    box = (abs(u - width / 2) < box) & (abs(v - height / 2) < 60)
    frame[..., 2][box] = 0.9
    frame[..., 3] = 120 + 100 * box
    frame[..., 4] = 90
    frame[..., 5] = 60
    frame.reshape(-1, 6)[3::7, :3] = np.nan
    return frame


def test_a_numpy_frame_through_the_culler():
    culler = pointcull.Culler()
    first = culler.process(organized_frame())
    assert first.error is None
    assert first.outcome == "encoded"
    assert first.point_count > 1000
    assert first.entropy > 0
    points = pointcull.decode(first.payload)
    assert points.shape == (first.point_count, 6)
    assert np.isfinite(points).all()
    # The same scene again: within the threshold, culled.
    assert culler.process(organized_frame()).outcome == "culled"
    with pytest.raises(ValueError, match=r"\(N, 6\)"):
        culler.process(np.zeros((10, 5), np.float32))


def test_payloads_are_byte_identical_to_the_cpp_sdks(tmp_path):
    subprocess.run([os.environ["POINTCULL_PARITY"], str(tmp_path)], check=True, capture_output=True)
    frame = np.fromfile(tmp_path / "frame.f32", dtype=np.float32).reshape(-1, 6)
    for codec in ("raw", "voxel", "draco"):
        cpp = (tmp_path / f"payload_{codec}.bin").read_bytes()
        assert pointcull.encode(frame, codec) == cpp, codec
        back = pointcull.decode(cpp)
        assert back.shape[1] == 6 and len(back) > 0
    assert np.array_equal(pointcull.decode(pointcull.encode(frame, "raw")), frame)
    with pytest.raises(RuntimeError, match="checksum"):
        bad = bytearray(pointcull.encode(frame, "voxel"))
        bad[-1] ^= 0xFF
        pointcull.decode(bytes(bad))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server():
    port = free_port()
    proc = subprocess.Popen([os.environ["POINTCULL_SERVER"], "--listen", f"127.0.0.1:{port}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 30
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            break
        except OSError:
            if time.time() > deadline or proc.poll() is not None:
                proc.kill()
                pytest.fail("pointcull-server did not start")
            time.sleep(0.05)
    yield f"127.0.0.1:{port}"
    proc.terminate()
    proc.wait(timeout=30)


def test_a_loopback_session_receives_results_and_threshold_updates(server):
    session = pointcull.Session(server, "python-robot")
    results, updates = [], []
    session.on_result(results.append)
    session.on_threshold(updates.append)
    frame = organized_frame()
    outcome, sequence = session.submit(frame, stamp=1_700_000_000.25, frame_id="camera_depth_optical_frame")
    assert outcome == "queued" and sequence == 1
    assert session.flush(20)
    assert len(results) == 1
    r = results[0]
    assert r["error"] is None, r["error"]
    assert r["sequence"] == 1
    assert r["frame_id"] == "camera_depth_optical_frame"
    assert r["model_id"] == session.model_id == "default-sim6"
    assert len(session.trace_id) == 32 and int(session.trace_id, 16) != 0
    assert r["stamp"] == pytest.approx(1_700_000_000.25, abs=1e-6)
    assert r["decoded_points"] > 1000
    assert r["analysed_depth_m"] == 0.0  # the SDK filtered the frame: the server analysed all of it
    assert len(r["objects"]) >= 1
    assert all(len(o["centroid"]) == 3 for o in r["objects"])
    # More scenes: Algorithm 2 moves the threshold on each answered frame, and says why.
    for box in (40, 140):
        assert session.submit(organized_frame(box=box))[0] == "queued"
        assert session.flush(20)
    assert len(results) == 3
    moved = [u for u in updates if u["reason"] in ("label_match", "label_mismatch")]
    assert moved, updates
    assert all(u["caused_by_sequence"] in (1, 2, 3) for u in moved)
    counters = session.counters()
    assert counters["captured"] == 3 and counters["acknowledged"] == 3 and counters["lost"] == 0
    assert counters["threshold"] == pytest.approx(updates[-1]["threshold"])
    session.stop()


def test_a_session_continues_the_robots_trace_and_refuses_a_malformed_one(server):
    parent = "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01"
    session = pointcull.Session(server, "python-robot-traced", traceparent=parent)
    assert session.trace_id == "4bf92f3577b34da6a3ce929d0e0e4736"
    session.stop()
    with pytest.raises(Exception, match="traceparent"):
        pointcull.Session(server, "python-robot-traced", traceparent="not-a-traceparent")


def test_an_exception_in_a_callback_does_not_stop_the_session(server):
    session = pointcull.Session(server, "python-robot-raising")
    seen = []

    def raising(result):
        seen.append(result["sequence"])
        raise RuntimeError("a bug in the robot's callback")

    session.on_result(raising)
    reported = []
    previous_hook, sys.unraisablehook = sys.unraisablehook, reported.append
    try:
        session.submit(organized_frame())
        assert session.flush(20)
        assert session.submit(organized_frame(box=150))[0] == "queued"  # another scene, so it is sent
        assert session.flush(20)
    finally:
        sys.unraisablehook = previous_hook
    assert seen == [1, 2]
    assert len(reported) == 2 and "a bug in the robot's callback" in str(reported[0].exc_value)
    session.stop()


def runs_during(call):
    """How many of ten calls a thread woken just before the call ran during it (its wake-up lagging
    the call's start by under half the call). Were the GIL held through the call, the thread could
    only run once it returned: none would (measured: 0 of 10 with the release removed). On a loaded
    machine a woken thread may wait for a core, so the tests ask for 3 of 10."""
    go = threading.Event()
    woke = []

    def worker():
        for _ in range(10):
            go.wait()
            go.clear()
            woke.append(time.perf_counter())

    thread = threading.Thread(target=worker)
    thread.start()
    early = 0
    for k in range(10):
        n = len(woke)
        started = time.perf_counter()
        go.set()
        call(k)
        took = time.perf_counter() - started
        while len(woke) == n:
            time.sleep(0.001)
        early += woke[n] - started < took / 2
    thread.join()
    return early


FRAMES_720P = None


def frames_720p():
    global FRAMES_720P
    if FRAMES_720P is None:
        FRAMES_720P = [organized_frame(720, 1280, box) for box in (80, 200)]
    return FRAMES_720P


def test_another_python_thread_runs_while_the_culler_works():
    culler = pointcull.Culler()
    frames = frames_720p()
    early = runs_during(lambda k: culler.process(frames[k % 2]))
    assert early >= 3, f"the other thread ran during {early} of 10 calls"


def test_another_python_thread_runs_while_submit_works(server):
    session = pointcull.Session(server, "python-robot-threads")
    frames = frames_720p()
    early = runs_during(lambda k: session.submit(frames[k % 2]))
    assert session.flush(30)
    session.stop()
    assert early >= 3, f"the other thread ran during {early} of 10 submits"
