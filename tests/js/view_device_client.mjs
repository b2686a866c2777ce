// `teleop view` during a `teleop run --device both` (docs/view.md, "Device boundary"):
// @foxglove/ws-protocol's FoxgloveClient finds the boundary's channels advertised with their
// ROS 2 schemas, subscribes to them, decodes every message with
// @foxglove/rosmsg2-serialization against the advertised (concatenated) schema, and measures
// measured_js at the server's decimated rate. The decoded measured_js samples (values, joint
// names, frame_id) and measured_cf's frame_ids go into RESULT_FILE for check_recording.js
// --view-device to hold to <side>-device.csv and the model.
//   node view_device_client.mjs URL RATE_HZ RESULT_FILE
// Exits 1 naming the failed checks.
import { createRequire } from "module";
import fs from "fs";
import path from "path";
import { BOUNDARY, boundaryDecoded } from "./boundary_topics.mjs";

const require = createRequire(path.resolve(process.env.NODE_PATH, "..", "resolve-from-here.js"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const [url, rateArg, outPath] = process.argv.slice(2);
const rate = Number(rateArg);
const WINDOW_MS = 2000;
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function advertised() {
  const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  return new Promise((resolve, reject) => {
    client.on("error", reject);
    client.on("advertise", (channels) => resolve({ client, channels }));
    setTimeout(() => reject(new Error("no advertise within 10 s")), 10000);
  });
}

async function main() {
  const { client, channels } = await advertised();
  const subs = new Map(); // subscription id → { topic, reader }
  for (const [topic, [schemaName]] of Object.entries(BOUNDARY)) {
    const c = channels.find((x) => x.topic === topic);
    check(c !== undefined, `${topic}: not advertised`);
    if (c === undefined) continue;
    check(c.encoding === "cdr" && c.schemaEncoding === "ros2msg" && c.schemaName === schemaName,
          `${topic}: ${c.encoding}, ${c.schemaEncoding}, ${c.schemaName}; expected cdr, ros2msg, ${schemaName}`);
    subs.set(client.subscribe(c.id), { topic, reader: new MessageReader(parse(c.schema, { ros2: true })) });
  }
  const counts = {}, bad = {}, samples = {};
  let first = 0;
  client.on("message", ({ subscriptionId, data }) => {
    const { topic, reader } = subs.get(subscriptionId);
    let m;
    try {
      m = reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    } catch (e) {
      bad[topic] = (bad[topic] ?? 0) + 1;
      return;
    }
    if (!boundaryDecoded(topic, m)) bad[topic] = (bad[topic] ?? 0) + 1;
    if (first === 0 && topic.endsWith("/measured_js")) first = Date.now();
    const now = Date.now();
    if (first > 0 && now >= first + 500 && now < first + 500 + WINDOW_MS) counts[topic] = (counts[topic] ?? 0) + 1;
    if (topic.endsWith("/measured_js"))
      (samples[topic] ??= []).push({ position: Array.from(m.position), velocity: Array.from(m.velocity),
                                     name: Array.from(m.name), frame_id: m.header.frame_id });
    if (topic.endsWith("/measured_cf")) (samples[topic] ??= []).push({ frame_id: m.header.frame_id });
  });
  const t0 = Date.now();
  while (first === 0 && Date.now() - t0 < 30000) await sleep(50);
  check(first !== 0, "no measured_js within 30 s of subscribing");
  while (first !== 0 && Date.now() < first + 700 + WINDOW_MS) await sleep(50);
  client.close();
  for (const topic of Object.keys(BOUNDARY)) {
    const n = counts[topic] ?? 0;
    check(n > 0, `${topic}: no message in the window`);
    check(!bad[topic], `${topic}: ${bad[topic]} messages did not decode as expected`);
    // The 1 kHz topics at the decimated rate, never above it.
    if (/measured_js|measured_cf|servo_jf/.test(topic)) {
      const hz = n / (WINDOW_MS / 1000);
      check(hz >= 0.8 * rate && hz <= 1.05 * rate, `${topic}: ${hz} Hz, expected ${rate}`);
    }
  }
  fs.writeFileSync(outPath, JSON.stringify({ counts, bad, samples }, null, 1));
  console.log(`view_device_client: messages in ${WINDOW_MS} ms: ${JSON.stringify(counts)}`);
  for (const f of failures) console.log(`view_device_client: FAILED: ${f}`);
  process.exit(failures.length ? 1 : 0);
}

main().catch((e) => {
  console.log(`view_device_client: FAILED: ${e.stack || e}`);
  process.exit(1);
});
