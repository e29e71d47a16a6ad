// An independent check of a stripes recording with Foxglove Studio's own channel parser.
//
// Usage: node tests/foxglove/check.mjs FILE.mcap TRACERS SAMPLES WIDTH
//
// Foxglove Studio parses a channel with `parseChannel` from its `@foxglove/mcap-support` package.
// That package is private to the Studio monorepo ("private": true) and was never published to npm,
// so it cannot be installed on its own. The last Studio package on npm that carries it is
// `@foxglove/studio-base` (pinned in package.json): its webpack build ships the MCAP worker that the
// viewer runs on a file, and mcap-support (parseChannel, protobufDefinitionsToDatatypes) is
// concatenated into that worker's chunk with the exact protobufjs build Studio uses. This script
// loads that worker in Node the way a browser worker would (`importScripts` of the chunks), adds one
// line that hands `parseChannel` and `McapIndexedIterableSource` (the class Studio's player opens an
// indexed MCAP file with) out of the module, and changes nothing else.
//
// The file itself is read with @mcap/core's McapIndexedReader (CRCs checked) and @mcap/support's
// zstd/lz4/bz2 handlers. Every channel goes through parseChannel (a throw fails the check and names
// the channel), Studio's McapIndexedIterableSource.initialize() must report no problem, and every
// message is deserialized by Foxglove's deserializer and checked.
//
// Exits 0 with one summary line, or 1 with a message naming what is wrong.

import fs from "node:fs";
import path from "node:path";
import vm from "node:vm";
import { createRequire } from "node:module";
import { fileURLToPath, pathToFileURL } from "node:url";

import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

const SPECIES = ["bulk", "large", "small"];
const PACKED_FLOAT32 = 7; // foxglove.PackedElementField.NumericType
const PACKED_UINT8 = 1;
const LINE_STRIP = 0; // foxglove.LinePrimitive.Type

class CheckError extends Error {}

function fail(message) {
  throw new CheckError(message);
}

function expect(condition, message) {
  if (!condition) {
    fail(typeof message === "function" ? message() : message);
  }
}

/** Loads parseChannel and McapIndexedIterableSource from @foxglove/studio-base's MCAP worker. */
async function loadFoxgloveMcapSupport() {
  const require = createRequire(import.meta.url);
  const pkgPath = require.resolve("@foxglove/studio-base/package.json");
  const version = JSON.parse(fs.readFileSync(pkgPath, "utf8")).version;
  const dir = path.join(path.dirname(pkgPath), "assets");
  const marker = ";// CONCATENATED MODULE: ../mcap-support/src/parseChannel.ts\n";
  const sources = new Map(
    fs
      .readdirSync(dir)
      .filter((f) => f.endsWith(".js") && f !== "index.js")
      .map((f) => [f, fs.readFileSync(path.join(dir, f), "utf8")]),
  );
  const chunks = [...sources].filter(([, src]) => src.split(marker).length === 2);
  expect(
    chunks.length === 1,
    `@foxglove/studio-base ${version}: expected one asset chunk holding mcap-support's parseChannel.ts, found ${chunks.length}`,
  );
  const [chunkFile, chunkSrc] = chunks[0];
  const chunkId = /\.push\(\[\[(\d+)\]/.exec(chunkSrc)?.[1];
  const entry = [...sources].find(
    ([, src]) =>
      src.includes("webpackBootstrap") &&
      new RegExp(`__webpack_require__\\.O\\(undefined, \\[[\\d,]*\\b${chunkId}\\b`).test(src),
  );
  expect(entry, `@foxglove/studio-base ${version}: no worker entry loads chunk ${chunkId}`);
  const [entryFile, entrySrc] = entry;
  const hook =
    "globalThis.__stripesFoxglove = { get parseChannel() { return parseChannel; }, " +
    "get McapIndexedIterableSource() { return McapIndexedIterableSource; } };\n";

  // What a dedicated worker has and Node lacks: self, location, importScripts, addEventListener
  // (Comlink.expose listens for messages on the worker's global). Removed again once loaded.
  const shims = {
    self: globalThis,
    location: pathToFileURL(path.join(dir, entryFile)).href,
    addEventListener: () => {},
    importScripts: (...urls) => {
      for (const url of urls) {
        const file = fileURLToPath(url);
        let src = sources.get(path.basename(file)) ?? fs.readFileSync(file, "utf8");
        if (path.basename(file) === chunkFile) {
          src = src.replace(marker, marker + hook);
        }
        vm.runInThisContext(src, { filename: file });
      }
    },
  };
  Object.assign(globalThis, shims);
  try {
    const mod = { exports: {} };
    const wrapped = vm.runInThisContext(`(function (module, exports) {\n${entrySrc}\n})`, {
      filename: path.join(dir, entryFile),
    });
    wrapped(mod, mod.exports);
    await mod.exports; // the worker's startup promise: every chunk loaded, the module evaluated
    const loaded = globalThis.__stripesFoxglove;
    expect(
      typeof loaded?.parseChannel === "function" &&
        typeof loaded?.McapIndexedIterableSource === "function",
      `@foxglove/studio-base ${version}: parseChannel was not found in ${chunkFile}`,
    );
    return {
      version,
      where: `${chunkFile} via ${entryFile}`,
      parseChannel: loaded.parseChannel,
      McapIndexedIterableSource: loaded.McapIndexedIterableSource,
    };
  } finally {
    for (const key of [...Object.keys(shims), "__stripesFoxglove"]) {
      delete globalThis[key];
    }
  }
}

/** An int64 as Foxglove's protobufjs gives it (number, bigint or Long) as a bigint. */
function big(value) {
  if (typeof value === "bigint") return value;
  if (typeof value === "number") return BigInt(value);
  if (value != undefined && typeof value.toString === "function") return BigInt(value.toString());
  fail(`expected an integer, got ${String(value)}`);
}

/** A google.protobuf.Timestamp as Foxglove gives it ({sec, nsec}; {seconds, nanos} as a fallback). */
function stampNanos(stamp) {
  expect(stamp != undefined, "missing timestamp");
  const sec = stamp.sec ?? stamp.seconds;
  const nsec = stamp.nsec ?? stamp.nanos;
  return big(sec) * 1_000_000_000n + big(nsec);
}

// One scene message per species: its three entities.
function checkScene(scene, logTime, width, sceneIds) {
  expect(logTime === 0n, `/scene: log time ${logTime}, expected 0`);
  const entities = scene.entities ?? [];
  expect(entities.length === 3, `/scene: ${entities.length} entities in one message, expected 3`);
  sceneIds.push(...entities.map((e) => e.id));
  let surfacePoints = 0;
  for (const e of entities) {
    if (e.id.endsWith("/end-line")) {
      expect(e.lines.length === 1, `${e.id}: ${e.lines.length} lines, expected 1`);
      const pts = e.lines[0].points;
      expect(pts.length >= 2, `${e.id}: ${pts.length} points`);
      for (let i = 1; i < pts.length; i++) {
        const gap = Math.hypot(pts[i].y - pts[i - 1].y, pts[i].z - pts[i - 1].z);
        expect(
          gap <= 0.02 * width,
          () => `${e.id}: points ${i - 1} and ${i} are ${gap} apart in (y, z), more than 0.02 W = ${0.02 * width}`,
        );
      }
    } else if (e.id.endsWith("/surface")) {
      expect(e.triangles.length === 1, `${e.id}: ${e.triangles.length} triangle lists, expected 1`);
      const t = e.triangles[0];
      const n = t.points.length;
      expect(n >= 300, `${e.id}: ${n} points, expected at least 300`);
      expect(t.colors.length === n, `${e.id}: ${t.colors.length} colors for ${n} points`);
      expect(t.indices.length % 3 === 0, `${e.id}: ${t.indices.length} indices, not a multiple of 3`);
      const bad = t.indices.findIndex((i) => !(i >= 0 && i < n));
      expect(bad < 0, () => `${e.id}: index ${bad} is ${t.indices[bad]}, not below ${n} points`);
      surfacePoints += n;
    } else {
      // The highlighted paths (five, or fewer distinct ones in a release of few tracers) and
      // the release line.
      expect(
        e.lines.length >= 2 && e.lines.length <= 6,
        `${e.id}: ${e.lines.length} lines, expected 2 to 6`,
      );
      e.lines.forEach((l, i) => {
        expect(l.type === LINE_STRIP, `${e.id}: line ${i} has type ${l.type}, expected LINE_STRIP (0)`);
        expect(l.points.length > 0, `${e.id}: line ${i} has no points`);
      });
    }
  }
  return surfacePoints;
}

function checkPlayback(topic, pc, logTime) {
  const stamp = stampNanos(pc.timestamp);
  expect(stamp === logTime, `${topic}: timestamp ${stamp} ns at log time ${logTime} ns`);
  const stride = pc.point_stride ?? pc.pointStride;
  expect(stride === 16, `${topic}: point_stride ${stride}, expected 16`);
  const fields = (pc.fields ?? []).map((f) => `${f.name}@${f.offset}:${f.type}`).join(",");
  const wantFields = [
    ...["x", "y", "z"].map((n, i) => `${n}@${4 * i}:${PACKED_FLOAT32}`),
    ...["red", "green", "blue", "alpha"].map((n, i) => `${n}@${12 + i}:${PACKED_UINT8}`),
  ].join(",");
  expect(fields === wantFields, `${topic}: fields ${fields}, expected ${wantFields}`);
  const data = pc.data;
  expect(data instanceof Uint8Array || ArrayBuffer.isView(data), `${topic}: data is not bytes`);
  expect(data.byteLength >= 16 && data.byteLength % 16 === 0, `${topic}: ${data.byteLength} bytes of data`);
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  return [view.getFloat32(0, true), view.getFloat32(4, true), view.getFloat32(8, true)];
}

function checkTracers(topic, msg, logTime, tracers, width) {
  const species = topic.slice("/tracers/".length);
  expect(msg.species === species, `${topic}: species '${msg.species}'`);
  expect(
    BigInt(Math.round(msg.t * 1e9)) === logTime,
    `${topic}: t = ${msg.t} at log time ${logTime} ns`,
  );
  expect(msg.tracers.length === tracers, `${topic} at t = ${msg.t}: ${msg.tracers.length} tracers, expected ${tracers}`);
  for (const s of msg.tracers) {
    expect(
      s.y >= 0 && s.y <= width && s.z >= 0 && s.z <= 1,
      () => `${topic} at t = ${msg.t}: tracer ${s.id} at (y, z) = (${s.y}, ${s.z}), outside [0, ${width}] × [0, 1]`,
    );
  }
}

async function main(argv) {
  if (argv.length !== 4) {
    fail("usage: node tests/foxglove/check.mjs FILE.mcap TRACERS SAMPLES WIDTH");
  }
  const [file] = argv;
  const tracers = Number(argv[1]);
  const samples = Number(argv[2]);
  const width = Number(argv[3]);
  expect(Number.isInteger(tracers) && tracers > 0, `TRACERS must be a positive integer, got ${argv[1]}`);
  expect(Number.isInteger(samples) && samples > 1, `SAMPLES must be an integer above 1, got ${argv[2]}`);
  expect(Number.isFinite(width) && width > 0, `WIDTH must be positive, got ${argv[3]}`);

  // The decompressors first: their Emscripten loaders take any global importScripts to mean a
  // browser worker, so they must not see the worker shims that loading Foxglove's chunk needs.
  const decompressHandlers = await loadDecompressHandlers();
  const foxglove = await loadFoxgloveMcapSupport();

  const handle = await fs.promises.open(file, "r");
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers,
    });

    // Every channel through Foxglove's parseChannel, as Studio calls it.
    const parsed = new Map();
    const rejected = [];
    for (const channel of reader.channelsById.values()) {
      const schema = reader.schemasById.get(channel.schemaId);
      if (channel.messageEncoding !== "protobuf") {
        rejected.push(`${channel.topic}: message encoding '${channel.messageEncoding}', expected 'protobuf'`);
      }
      try {
        parsed.set(channel.id, foxglove.parseChannel({ messageEncoding: channel.messageEncoding, schema }));
      } catch (error) {
        rejected.push(
          `${channel.topic} (channel ${channel.id}, schema ${schema?.name ?? "none"}): parseChannel threw: ${error?.message ?? error}`,
        );
      }
    }
    expect(rejected.length === 0, () => `Foxglove's parseChannel rejected:\n  ${rejected.join("\n  ")}`);

    // Studio's own indexed-MCAP source: the problems it would show for this file.
    const source = new foxglove.McapIndexedIterableSource(reader);
    const init = await source.initialize();
    expect(
      init.problems.length === 0,
      () =>
        `Foxglove's McapIndexedIterableSource reported problems:\n  ${init.problems
          .map((p) => `[${p.severity}] ${p.message}`)
          .join("\n  ")}`,
    );
    expect(init.topics.length === 10, `McapIndexedIterableSource found ${init.topics.length} topics, expected 10`);

    const schemaNames = [...reader.schemasById.values()].map((s) => `${s.name}:${s.encoding}`).sort();
    const wantSchemas = [
      "foxglove.PointCloud",
      "foxglove.SceneUpdate",
      "linemeasures.LineMeasures",
      "tracersamples.TracerSamples",
    ].map(
      (n) => `${n}:protobuf`,
    );
    expect(
      JSON.stringify(schemaNames) === JSON.stringify(wantSchemas),
      () => `schemas ${JSON.stringify(schemaNames)}, expected ${JSON.stringify(wantSchemas)}`,
    );
    const topics = [...reader.channelsById.values()].map((c) => c.topic).sort();
    const wantTopics = [
      ...SPECIES.map((s) => `/line/${s}`),
      ...SPECIES.map((s) => `/playback/${s}`),
      "/scene",
      ...SPECIES.map((s) => `/tracers/${s}`),
    ].sort();
    // The line's measures come at the surface's mesh times: every sample time of a recording of
    // at most 101 samples, which is what this check reads.
    expect(samples <= 101, `this check counts the line messages of a small recording, not ${samples} samples`);
    expect(
      JSON.stringify(topics) === JSON.stringify(wantTopics),
      () => `topics ${JSON.stringify(topics)}, expected ${JSON.stringify(wantTopics)}`,
    );

    const wantTotal = SPECIES.length + 9 * samples;
    const statsCount = reader.statistics?.messageCount;
    expect(statsCount === BigInt(wantTotal), `statistics say ${statsCount} messages, expected ${wantTotal}`);

    const counts = new Map(topics.map((t) => [t, 0]));
    const firstPoints = new Map();
    let total = 0;
    let surfacePoints = 0;
    const sceneIds = [];
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const channel = reader.channelsById.get(message.channelId);
      const topic = channel.topic;
      let msg;
      try {
        msg = parsed.get(message.channelId).deserialize(message.data);
      } catch (error) {
        fail(`${topic}: Foxglove's deserializer threw on the message at log time ${message.logTime}: ${error?.message ?? error}`);
      }
      total++;
      counts.set(topic, counts.get(topic) + 1);
      if (topic === "/scene") {
        surfacePoints += checkScene(msg, message.logTime, width, sceneIds);
      } else if (topic.startsWith("/line/")) {
        const species = topic.slice("/line/".length);
        expect(msg.species === species, `${topic}: species '${msg.species}'`);
        expect(
          BigInt(Math.round(msg.t * 1e9)) === message.logTime,
          `${topic}: t = ${msg.t} at log time ${message.logTime}`,
        );
        expect(msg.length_2d > 0 && msg.length_3d >= msg.length_2d, `${topic}: lengths ${msg.length_2d}, ${msg.length_3d}`);
        // the release line crosses its probe, the middle of the line, once
        expect(msg.t > 0 || msg.layers === 1, `${topic}: ${msg.layers} layers at t = 0`);
      } else if (topic.startsWith("/playback/")) {
        if (!firstPoints.has(topic)) firstPoints.set(topic, []);
        firstPoints.get(topic).push(checkPlayback(topic, msg, message.logTime));
      } else {
        checkTracers(topic, msg, message.logTime, tracers, width);
      }
    }
    expect(total === wantTotal, `${total} messages, expected ${wantTotal}`);
    for (const [topic, n] of counts) {
      const want = topic === "/scene" ? SPECIES.length : samples;
      expect(n === want, `${topic}: ${n} messages, expected ${want}`);
    }
    const ids = sceneIds.sort();
    const wantIds = SPECIES.flatMap((s) => [`paths/${s}`, `paths/${s}/end-line`, `paths/${s}/surface`]).sort();
    expect(
      JSON.stringify(ids) === JSON.stringify(wantIds),
      () => `/scene: entities ${JSON.stringify(ids)}, expected ${JSON.stringify(wantIds)}`,
    );
    for (const [topic, pts] of firstPoints) {
      let moved = 0;
      for (let i = 1; i < pts.length; i++) {
        if (pts[i].some((v, k) => v !== pts[i - 1][k])) moved++;
      }
      expect(
        moved >= 0.9 * (pts.length - 1),
        `${topic}: the first point moves in ${moved} of ${pts.length - 1} frame steps, fewer than 90%`,
      );
    }

    console.log(
      `foxglove check: ${file}: ${total} messages in ${topics.length} channels; every channel parsed by ` +
        `Foxglove's parseChannel (@foxglove/studio-base ${foxglove.version}), no problems from its ` +
        `McapIndexedIterableSource, every message deserialized and as expected (${surfacePoints} surface points)`,
    );
  } finally {
    await handle.close();
  }
}

main(process.argv.slice(2)).then(
  () => process.exit(0),
  (error) => {
    const text = error instanceof CheckError ? error.message : error?.stack ?? String(error);
    console.error(`foxglove check FAILED: ${text}`);
    process.exit(1);
  },
);
