#!/usr/bin/env node
// A PointCull robot client written from the protocol alone, without the PointCull SDK.
//
// It loads protos/pointcull/v1/classifier.proto at run time (@grpc/proto-loader), builds every
// frame payload itself (the 24-byte PCUL header, CRC-32, a RAW body or a Draco bitstream exactly
// as draco3d's encoder writes it: float32 positions + uint8 RGB colours), streams them to a
// pointcull-server over pointcull.v1.ClassifierService/Stream and prints every message the
// server answers with: SessionAccepted, one FrameResult per frame and any ThresholdUpdate.
//
//   npm ci && node stream_client.js --target 127.0.0.1:50051
//
// Options:
//   --target HOST:PORT   the server (required)
//   --robot-id ID        default node-example-robot
//   --raw-frames N       RAW frames to send (default 3)
//   --draco-frames N     Draco frames to send (default 3)
//   --write-draco DIR    also write each Draco bitstream to DIR/frameN.drc (for other clients)
//   --protos DIR         root of the .proto files (default ../../protos next to this script)
//   --interval S         seconds between frames (default 0.05)
//   --timeout S          deadline of the whole stream (default 60)
//
// Exit status: 0 only when the session was accepted, every frame sent got its FrameResult, in
// order and without a FrameError, and the stream ended with status OK; 1 otherwise; 2 for bad
// arguments. Runs on Node.js 18 (Debian 12's nodejs) and later.
'use strict';

const fs = require('fs');
const path = require('path');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');
const draco3d = require('draco3d');

// ---------------------------------------------------------------------------------------------
// Arguments

function parseArgs(argv) {
  const args = {
    target: '', robotId: 'node-example-robot', rawFrames: 3, dracoFrames: 3, writeDraco: '',
    protos: path.resolve(__dirname, '..', '..', 'protos'), interval: 0.05, timeout: 60,
  };
  const usage = (msg) => {
    const text = 'usage: node stream_client.js --target HOST:PORT [--robot-id ID] [--raw-frames N] ' +
                 '[--draco-frames N] [--write-draco DIR] [--protos DIR] [--interval S] [--timeout S]';
    if (!msg) {
      console.log(text);
      process.exit(0);
    }
    console.error(`stream_client.js: ${msg}\n${text}`);
    process.exit(2);
  };
  const number = (name, v, integer) => {
    const n = Number(v);
    if (v === undefined || !Number.isFinite(n) || n < 0 || (integer && !Number.isInteger(n))) {
      usage(`${name} takes a ${integer ? 'whole ' : ''}number >= 0, not '${v}'`);
    }
    return n;
  };
  const withValue = ['--target', '--robot-id', '--raw-frames', '--draco-frames', '--write-draco',
                     '--protos', '--interval', '--timeout'];
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--help' || a === '-h') usage('');
    if (!withValue.includes(a)) usage(`unknown argument '${a}'`);
    const v = argv[++i];
    if (v === undefined) usage(`${a} needs a value`);
    switch (a) {
      case '--target': args.target = v; break;
      case '--robot-id': args.robotId = v; break;
      case '--raw-frames': args.rawFrames = number(a, v, true); break;
      case '--draco-frames': args.dracoFrames = number(a, v, true); break;
      case '--write-draco': args.writeDraco = v; break;
      case '--protos': args.protos = v; break;
      case '--interval': args.interval = number(a, v, false); break;
      default: args.timeout = number(a, v, false); break;  // --timeout
    }
  }
  if (!args.target) usage('--target is required');
  if (args.rawFrames + args.dracoFrames === 0) usage('nothing to send');
  return args;
}

// ---------------------------------------------------------------------------------------------
// The payload container (client_sdk/include/pointcull/payload_header.h), little endian:
//   0 magic "PCUL"  4 version u8 (1)  5 codec u8  6 flags u16  8 point_count u32
//   12 body_bytes u32  16 CRC-32 of the body u32  20 width u16  22 height u16
// The codec byte uses the proto's Codec numbers (RAW 1, DRACO 2, ...). The CRC is the IEEE 802.3
// (zlib) one. Node's zlib.crc32 only exists from Node 20.15 / 22.2, so it is computed here.

const CODEC_RAW = 1;
const CODEC_DRACO = 2;

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let i = 0; i < 256; ++i) {
    let c = i;
    for (let k = 0; k < 8; ++k) c = (c & 1) ? (0xEDB88320 ^ (c >>> 1)) : (c >>> 1);
    t[i] = c >>> 0;
  }
  return t;
})();

function crc32(bytes) {
  let c = 0xFFFFFFFF;
  for (let i = 0; i < bytes.length; ++i) c = CRC_TABLE[(c ^ bytes[i]) & 0xFF] ^ (c >>> 8);
  return (c ^ 0xFFFFFFFF) >>> 0;
}

function makePayload(codec, pointCount, body, width = 0, height = 0, flags = 0) {
  const header = Buffer.alloc(24);
  header.write('PCUL', 0, 'ascii');
  header.writeUInt8(1, 4);                 // payload version
  header.writeUInt8(codec, 5);
  header.writeUInt16LE(flags, 6);
  header.writeUInt32LE(pointCount, 8);
  header.writeUInt32LE(body.length, 12);
  header.writeUInt32LE(crc32(body), 16);
  header.writeUInt16LE(width, 20);         // width/height: organized clouds only
  header.writeUInt16LE(height, 22);
  return Buffer.concat([header, body]);
}

// RAW body: 16 bytes a point, x y z float32 little endian, then r g b a bytes.
function rawBody(points) {
  const body = Buffer.alloc(points.length * 16);
  points.forEach(([x, y, z, r, g, b], i) => {
    const o = i * 16;
    body.writeFloatLE(x, o);
    body.writeFloatLE(y, o + 4);
    body.writeFloatLE(z, o + 8);
    body[o + 12] = r;
    body[o + 13] = g;
    body[o + 14] = b;
    body[o + 15] = 255;
  });
  return body;
}

// Draco body: exactly the bitstream draco3d's encoder writes. POSITION float32 x3 (quantized to
// 11 bits by Draco) and COLOR uint8 x3.
function dracoBody(M, points) {
  const n = points.length;
  const xyz = new Float32Array(n * 3);
  const rgb = new Uint8Array(n * 3);
  points.forEach(([x, y, z, r, g, b], i) => {
    xyz.set([x, y, z], 3 * i);
    rgb.set([r, g, b], 3 * i);
  });
  const pc = new M.PointCloud();
  const builder = new M.PointCloudBuilder();
  const encoder = new M.Encoder();
  const out = new M.DracoInt8Array();
  try {
    if (builder.AddFloatAttribute(pc, M.POSITION, n, 3, xyz) < 0 ||
        builder.AddUInt8Attribute(pc, M.COLOR, n, 3, rgb) < 0) {
      throw new Error('draco3d could not add the attributes');
    }
    encoder.SetAttributeQuantization(M.POSITION, 11);
    encoder.SetSpeedOptions(5, 5);
    const length = encoder.EncodePointCloudToDracoBuffer(pc, false, out);
    if (length <= 0) throw new Error('draco3d encoding failed');
    const bytes = Buffer.alloc(length);
    for (let i = 0; i < length; ++i) bytes[i] = out.GetValue(i) & 0xFF;
    return bytes;
  } finally {
    M.destroy(out);
    M.destroy(encoder);
    M.destroy(builder);
    M.destroy(pc);
  }
}

// Points a Draco point-cloud bitstream declares (int32 after its 11-byte header).
function dracoPointCount(stream) {
  if (stream.length < 15 || stream.toString('ascii', 0, 5) !== 'DRACO') throw new Error('not a Draco bitstream');
  return stream.readInt32LE(11);
}

// ---------------------------------------------------------------------------------------------
// A synthetic frame: what a robot's filter leaves of a tabletop scene, one point per 1-cm voxel
// (the server expects frames voxelized at the session's voxel edge, CullingSettings.voxel_size_m).
// Sensor frame: x right, y down, z forward, metres. A table top 0.4 m below the camera and a box
// standing on it; `shift` moves the scene as a robot's motion would.

const VOXEL = 0.01;

function tabletopScene(shift) {
  const pts = [];
  const tableY = 0.40;
  for (let i = -30; i <= 30; ++i) {
    for (let k = 0; k < 50; ++k) pts.push([i * VOXEL + shift, tableY, 0.9 + k * VOXEL, 120, 100, 80]);
  }
  const bx0 = -0.06 + shift;
  const by0 = tableY - 0.16;
  const bz0 = 1.05;
  const nx = 12;
  const ny = 15;
  const nz = 10;
  for (let i = 0; i <= nx; ++i) for (let j = 0; j <= ny; ++j) pts.push([bx0 + i * VOXEL, by0 + j * VOXEL, bz0, 200, 40, 40]);
  for (let i = 0; i <= nx; ++i) for (let k = 1; k <= nz; ++k) pts.push([bx0 + i * VOXEL, by0, bz0 + k * VOXEL, 220, 60, 60]);
  for (let j = 1; j <= ny; ++j) for (let k = 1; k <= nz; ++k) pts.push([bx0, by0 + j * VOXEL, bz0 + k * VOXEL, 180, 30, 30]);
  return pts;
}

// ---------------------------------------------------------------------------------------------
// Printing what the server says (enums arrive as their names: proto-loader's enums: String)

function printAccepted(a) {
  const l = a.limits;
  console.log(`accepted: session ${a.session_id} (resumed ${a.resumed}) threshold ` +
              `${a.entropy_threshold.toFixed(4)} server ${a.server_version} replica ${a.replica_id}`);
  console.log(`  model ${a.model.model_id || '(none)'} ${a.model.version} labels ${JSON.stringify(a.model.labels)}`);
  console.log(`  limits: ${l.max_message_bytes} bytes/message, ${l.max_points_per_frame} points/frame, ` +
              `${l.max_in_flight_frames} in flight, ${l.max_frames_per_second} frames/s, codecs ${l.codecs.join(',')}`);
}

function printResult(r, name) {
  const head = `result ${r.sequence} (${name}):`;
  if (r.error) {
    console.log(`${head} ERROR ${r.error.code}: ${r.error.message}`);
    return;
  }
  const t = r.timings;
  console.log(`${head} ${r.decoded_point_count} points decoded, ${r.objects.length} object(s), threshold ` +
              `${r.entropy_threshold.toFixed(4)}, server ${t.total_us} us (decode ${t.decode_us})` +
              `${r.frame_id ? ', frame_id ' + r.frame_id : ''}`);
  for (const o of r.objects) {
    const c = o.centroid;
    console.log(`  track ${o.track_id}: ${o.label} (id ${o.label_id}) p=${o.confidence.toFixed(2)} ` +
                `${o.point_count} points at (${c.x.toFixed(3)}, ${c.y.toFixed(3)}, ${c.z.toFixed(3)})`);
  }
}

function printThreshold(u) {
  console.log(`threshold ${u.previous_threshold.toFixed(4)} -> ${u.threshold.toFixed(4)} (${u.reason}, ` +
              `frame ${u.caused_by_sequence}, ${u.matches} match(es), ${u.mismatches} mismatch(es))`);
}

// ---------------------------------------------------------------------------------------------

async function buildFrames(args) {
  const frames = [];  // {codec, name, payload, points}
  for (let i = 0; i < args.rawFrames; ++i) {
    const pts = tabletopScene(0.005 * i);
    frames.push({ codec: CODEC_RAW, name: 'raw', payload: makePayload(CODEC_RAW, pts.length, rawBody(pts)), points: pts.length });
  }
  if (args.dracoFrames > 0) {
    const M = await draco3d.createEncoderModule({});
    if (args.writeDraco) fs.mkdirSync(args.writeDraco, { recursive: true });
    for (let i = 0; i < args.dracoFrames; ++i) {
      const pts = tabletopScene(0.005 * (args.rawFrames + i));
      const stream = dracoBody(M, pts);
      const n = dracoPointCount(stream);
      if (n !== pts.length) console.log(`note: draco3d wrote ${n} points of ${pts.length}`);
      if (args.writeDraco) fs.writeFileSync(path.join(args.writeDraco, `frame${i + 1}.drc`), stream);
      frames.push({ codec: CODEC_DRACO, name: 'draco', payload: makePayload(CODEC_DRACO, n, stream), points: n });
    }
  }
  return frames;
}

function run(args, frames) {
  return new Promise((resolve) => {
    const protoFile = path.join(args.protos, 'pointcull', 'v1', 'classifier.proto');
    // keepCase: field names as in the .proto; longs: String keeps uint64 exact; enums: String gives
    // names; defaults: unset fields read as their proto3 defaults; oneofs: `kind` names the case.
    const definition = protoLoader.loadSync(protoFile, {
      includeDirs: [args.protos], keepCase: true, longs: String, enums: String, defaults: true, oneofs: true,
    });
    const v1 = grpc.loadPackageDefinition(definition).pointcull.v1;
    const client = new v1.ClassifierService(args.target, grpc.credentials.createInsecure());
    const call = client.Stream({ deadline: Date.now() + args.timeout * 1000 });

    const failures = [];
    const sent = new Map();  // sequence (string) -> codec name, sent and not yet answered
    let answered = 0;
    let lastSequence = 0n;
    let accepted = false;
    let timer = null;

    const sendFrames = (limits) => {
      const fps = limits.max_frames_per_second;
      const gap = Math.max(args.interval, fps > 0 ? 1 / fps : 0) * 1000;
      let seq = 0;
      const next = () => {
        if (seq === frames.length) { call.end(); return; }  // half-close: the server answers the rest
        const f = frames[seq++];
        if (f.payload.length + 64 > limits.max_message_bytes) {
          failures.push(`frame ${seq}: ${f.payload.length} bytes is over the server's limit`);
          call.end();
          return;
        }
        const now = Date.now();
        sent.set(String(seq), f.name);
        call.write({ frame: {
          sequence: seq,
          capture_time: { seconds: Math.floor(now / 1000), nanos: (now % 1000) * 1e6 },
          codec: f.codec, payload: f.payload, point_count: f.points, raw_bytes: 16 * f.points,
          frame_id: 'camera_optical',
        } });
        console.log(`sent frame ${seq}: ${f.name}, ${f.points} points, ${f.payload.length} bytes`);
        timer = setTimeout(next, gap);
      };
      next();
    };

    call.on('data', (response) => {
      switch (response.kind) {
        case 'accepted': {
          const a = response.accepted;
          printAccepted(a);
          accepted = true;
          const missing = ['CODEC_RAW', 'CODEC_DRACO'].filter(
            (c, i) => frames.some((f) => f.codec === i + 1) && !a.limits.codecs.includes(c));
          if (missing.length > 0) {
            failures.push(`server does not decode ${missing.join(', ')}`);
            call.end();
          } else {
            sendFrames(a.limits);
          }
          break;
        }
        case 'threshold_update':
          printThreshold(response.threshold_update);
          break;
        case 'result': {
          const r = response.result;
          const name = sent.get(r.sequence);
          printResult(r, name || '?');
          if (name === undefined) {
            failures.push(`result for sequence ${r.sequence}, which is not a frame awaiting one`);
          } else if (BigInt(r.sequence) <= lastSequence) {
            failures.push(`result ${r.sequence} out of order (after ${lastSequence})`);
          }
          sent.delete(r.sequence);
          if (BigInt(r.sequence) > lastSequence) lastSequence = BigInt(r.sequence);
          if (r.error) failures.push(`frame ${r.sequence} (${name}): ${r.error.code}: ${r.error.message}`);
          ++answered;
          break;
        }
        default:
          failures.push(`unexpected response ${JSON.stringify(response)}`);
      }
    });
    // Non-OK statuses also arrive as 'error'; 'status' always comes, once, last.
    call.on('error', () => {});
    call.on('status', (status) => {
      if (timer) clearTimeout(timer);
      const codeName = Object.keys(grpc.status).find((k) => grpc.status[k] === status.code) || status.code;
      console.log(`stream ended: ${codeName}${status.details && status.code !== grpc.status.OK ? ': ' + status.details : ''}`);
      if (status.code !== grpc.status.OK) failures.push(`stream ended ${codeName}: ${status.details}`);
      if (!accepted) failures.push('no SessionAccepted');
      if (sent.size > 0) failures.push(`frames without a result: ${[...sent.keys()].join(', ')}`);
      client.close();
      console.log(`${frames.length} frame(s) built, ${answered} answered, ${failures.length} problem(s)`);
      for (const f of failures) console.log(`FAIL: ${f}`);
      resolve(failures.length === 0 && answered === frames.length ? 0 : 1);
    });

    call.write({ start: {
      robot_id: args.robotId,
      // entropy_threshold left unset: the session starts at the server's ThresholdPolicy.initial.
      // A robot that carries a threshold over (a resume) sends it; SessionAccepted says which
      // threshold is in effect, and a SESSION_START ThresholdUpdate follows when it differs.
      culling: { mode: 'CULL_MODE_SEND_ALL', voxel_size_m: VOXEL },
      supported_codecs: ['CODEC_DRACO', 'CODEC_RAW'],
      sensor: { model: 'synthetic tabletop (node example)' },
      sdk_version: '',       // not the PointCull SDK: counted as "unknown"
    } });
  });
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const frames = await buildFrames(args);
  return run(args, frames);
}

main().then((code) => { process.exitCode = code; }, (err) => {
  console.error(`stream_client.js: ${err && err.stack ? err.stack : err}`);
  process.exitCode = 1;
});
