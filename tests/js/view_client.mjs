// `teleop view` checked by a client nobody here wrote (docs/testing.md, "Live view"):
// @foxglove/ws-protocol's FoxgloveClient connects during a run, receives the advertised
// channels, subscribes to all, counts the messages per channel and sender over a window
// (the decimated rate), decodes each with @foxglove/rosmsg2-serialization against the
// advertised schema, and unsubscribes from one. Beside it, on the same server, a client
// connects, subscribes, stalls and vanishes; on a second server a client subscribes and never
// reads, while the server's RSS is sampled. The state topics' decoded messages go into
// RESULT_FILE's "samples", for check_recording.js --view to hold to the run's CSV logs.
// The layout deploy/foxglove/teleop-layout.json is checked against the advertised channels:
// each plotted path names a served topic and fields of its schema.
//   node view_client.mjs URL RATE_HZ STALL_URL STALL_PID RESULT_FILE LAYOUT_FILE
// Exits 1 naming the failed checks; RESULT_FILE gets the measured numbers (JSON).
import { createRequire } from "module";
import fs from "fs";
import net from "net";
import path from "path";
import { BOUNDARY, boundaryDecoded } from "./boundary_topics.mjs";

const require = createRequire(path.resolve(process.env.NODE_PATH, "..", "resolve-from-here.js"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const [url, rateArg, stallUrl, stallPidArg, outPath, layoutPath] = process.argv.slice(2);
const rate = Number(rateArg);
const stallPid = Number(stallPidArg);
const WARMUP_MS = 1000;
const WINDOW_MS = 3000;
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// ---- raw clients (node's net): the ones that stall and vanish ----------------------------
function maskedText(text) {
  const payload = Buffer.from(text);
  const n = payload.length;
  const head = n < 126 ? Buffer.from([0x81, 0x80 | n]) : Buffer.from([0x81, 0x80 | 126, n >> 8, n & 255]);
  const mask = Buffer.from([0x12, 0x34, 0x56, 0x78]);
  const body = Buffer.from(payload.map((b, i) => b ^ mask[i % 4]));
  return Buffer.concat([head, mask, body]);
}

// Opens a WebSocket by hand, subscribes to channels 1..n and returns the socket. With `onread`
// a callback returning false stops node reading the socket at once (readStop): after the
// handshake's answer nothing is read from the kernel, which fills its buffers and then stops
// taking the server's writes.
function rawSubscriber(wsUrl, nChannels) {
  const u = new URL(wsUrl);
  return new Promise((resolve, reject) => {
    const onread = {
      buffer: Buffer.alloc(65536),
      callback: (n, buf) => {
        if (!buf.toString("latin1", 0, n).startsWith("HTTP/1.1 101")) {
          reject(new Error(`${wsUrl}: no 101 answer`));
          return false;
        }
        const subs = [];
        for (let c = 1; c <= nChannels; ++c) subs.push({ id: c, channelId: c });
        s.write(maskedText(JSON.stringify({ op: "subscribe", subscriptions: subs })));
        resolve(s);
        return false;
      },
    };
    const s = net.connect({ port: Number(u.port), host: u.hostname, onread }, () => {
      s.write(
        `GET / HTTP/1.1\r\nHost: ${u.host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n` +
          `Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n` +
          `Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n`,
      );
    });
    s.on("error", reject);
  });
}

// A WebSocket that does not ask for foxglove.websocket.v1: the server refuses the upgrade.
function withoutSubprotocol() {
  return new Promise((resolve) => {
    const ws = new WebSocket(url);
    ws.on("unexpected-response", (req, res) => resolve(res.statusCode));
    ws.on("open", () => {
      ws.close();
      resolve("accepted");
    });
    ws.on("error", () => resolve("error"));
  });
}

function rssKiB(pid) {
  const m = /VmRSS:\s+(\d+) kB/.exec(fs.readFileSync(`/proc/${pid}/status`, "utf8"));
  return m ? Number(m[1]) : NaN;
}

// ---- the FoxgloveClient ------------------------------------------------------------------
function connect() {
  const client = new FoxgloveClient({
    ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
  });
  const state = { client, serverInfo: null, channels: null, statuses: [] };
  return new Promise((resolve, reject) => {
    client.on("error", reject);
    client.on("serverInfo", (i) => (state.serverInfo = i));
    client.on("status", (s) => state.statuses.push(s));
    client.on("advertise", (chs) => {
      state.channels = chs;
      resolve(state);
    });
    setTimeout(() => reject(new Error("no advertise within 10 s")), 10000);
  });
}

const EXPECTED = {
  "/teleop-pair-0/teleop/leader/state": ["teleop_msgs/msg/StateSample", 0],
  "/teleop-pair-0/teleop/follower/state": ["teleop_msgs/msg/StateSample", 1],
  "/teleop-pair-0/teleop/leader/state/delayed": ["teleop_msgs/msg/StateSample", 0],
  "/teleop-pair-0/teleop/follower/state/delayed": ["teleop_msgs/msg/StateSample", 1],
  "/teleop/status": ["teleop_msgs/msg/ProcessStatus"],
  "/teleop/channel/stats": ["teleop_msgs/msg/ChannelStats"],
};
Object.assign(EXPECTED, BOUNDARY);  // advertised in every run

function checkAdvertise(state) {
  check(state.serverInfo && state.serverInfo.name === "teleop view", "serverInfo name");
  const topics = state.channels.map((c) => c.topic).sort();
  check(JSON.stringify(topics) === JSON.stringify(Object.keys(EXPECTED).sort()), `topics ${topics}`);
  const readers = new Map();
  for (const c of state.channels) {
    check(c.encoding === "cdr" && c.schemaEncoding === "ros2msg", `${c.topic}: encoding`);
    check(EXPECTED[c.topic] && c.schemaName === EXPECTED[c.topic][0], `${c.topic}: schemaName`);
    readers.set(c.id, new MessageReader(parse(c.schema, { ros2: true })));
  }
  return readers;
}

// Each plot path of the layout: "/topic{field==value}.field[i]" on a served topic, with fields
// its schema has (the user script's output topic aside).
function checkLayout(channels) {
  const layout = JSON.parse(fs.readFileSync(layoutPath, "utf8"));
  const fields = new Map(
    channels.map((c) => [c.topic, new Set(parse(c.schema, { ros2: true })[0].definitions.map((d) => d.name))]),
  );
  let n = 0;
  for (const panel of Object.values(layout.configById))
    for (const { value } of panel.paths ?? []) {
      ++n;
      const m = /^(\/[^.{]+)(?:\{(\w+)==[^}]+\})?\.(\w+)(?:\[\d+\])?$/.exec(value);
      if (m && m[1].startsWith("/studio_script/")) continue;
      check(m && fields.has(m[1]), `layout: ${value}: not a served topic`);
      if (!m || !fields.has(m[1])) continue;
      check(!m[2] || fields.get(m[1]).has(m[2]), `layout: ${value}: no field ${m[2]}`);
      check(fields.get(m[1]).has(m[3]), `layout: ${value}: no field ${m[3]}`);
    }
  check(n >= 15, `layout: only ${n} plot paths`);
}

// The sender a message is from: what the server's decimation keeps apart.
const senderOf = (topic, m) =>
  topic === "/teleop/status" ? m.role : topic === "/teleop/channel/stats" ? `d${m.direction}` : "";

function checkDecoded(topic, m) {
  if (BOUNDARY[topic]) return boundaryDecoded(topic, m);
  if (topic.endsWith("/state") || topic.endsWith("/delayed")) {
    const n = m.q.length;
    return (
      m.role === EXPECTED[topic][1] && m.wire_version === 2 && n > 0 && m.qd.length === n &&
      m.tau.length === n && m.wave.length === n &&
      [...m.q, ...m.qd, ...m.tau, ...m.wave, m.energy].every(Number.isFinite) && m.seq >= 0n
    );
  }
  if (topic === "/teleop/status")
    return ["leader", "follower", "channel"].includes(m.role) && m.coupling >= 0 && m.coupling <= 1;
  return m.direction === 0 || m.direction === 1;
}

async function main() {
  const state = await connect();
  const readers = checkAdvertise(state);
  checkLayout(state.channels);
  const topicOf = new Map(state.channels.map((c) => [c.id, c.topic]));
  const stall = await rawSubscriber(stallUrl, state.channels.length);
  const subs = new Map(); // subscription id → channel id
  for (const c of state.channels) subs.set(state.client.subscribe(c.id), c.id);
  state.client.subscribe(999); // no such channel: a warning, and nothing else changes
  const refusal = await withoutSubprotocol();

  const counts = new Map(); // "topic|sender" → messages in the window
  // The state topics' decoded messages, checked against the CSV logs after the run
  // (check_recording.js --view).
  const samples = Object.fromEntries(Object.keys(EXPECTED).filter((t) => t.includes("/state")).map((t) => [t, []]));
  let first = 0, windowStart = Infinity, windowEnd = Infinity, decodeErrors = 0, badValues = 0;
  const lastStamp = new Map();
  let stampsBack = 0, stampsOff = 0;
  const arrivals = new Map(); // topic → last arrival (ms)
  state.client.on("message", ({ subscriptionId, timestamp, data }) => {
    const now = Date.now();
    const topic = topicOf.get(subs.get(subscriptionId));
    if (first === 0 && topic === "/teleop-pair-0/teleop/leader/state") {  // the run has begun
      first = now;
      windowStart = now + WARMUP_MS;
      windowEnd = windowStart + WINDOW_MS;
    }
    arrivals.set(topic, now);
    let m;
    try {
      m = readers.get(subs.get(subscriptionId)).readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    } catch (e) {
      ++decodeErrors;
      return;
    }
    if (topic.includes("/state") && samples[topic].length < 20000)
      samples[topic].push({
        seq: Number(m.seq), wire_version: m.wire_version, q: Array.from(m.q), qd: Array.from(m.qd),
        tau: Array.from(m.tau), wave: Array.from(m.wave), energy: m.energy,
      });
    if (!checkDecoded(topic, m) && ++badValues <= 3)
      console.log(`view_client: ${topic}: ${JSON.stringify(m, (k, v) => (typeof v === "bigint" ? Number(v) : v))}`);
    const key = `${topic}|${senderOf(topic, m)}`;
    if (timestamp < (lastStamp.get(key) ?? 0n)) ++stampsBack;
    lastStamp.set(key, timestamp);
    if (Math.abs(Number(timestamp / 1000000n) - now) > 5000) ++stampsOff;
    if (now >= windowStart && now < windowEnd) counts.set(key, (counts.get(key) ?? 0) + 1);
  });

  const t0 = Date.now();
  while (first === 0 && Date.now() - t0 < 30000) await sleep(50);
  check(first !== 0, "no message within 30 s of subscribing");
  if (first === 0) return finish({});

  // During the window: a client that connects, subscribes, stalls for a second and vanishes
  // (the socket destroyed without a close frame); and the stalled server's RSS, sampled.
  const vanisher = await rawSubscriber(url, state.channels.length);
  const rss = [];
  const rssTimer = setInterval(() => rss.push(rssKiB(stallPid)), 200);
  await sleep(1000);
  vanisher.destroy();
  while (Date.now() < windowEnd + 100) await sleep(50);
  clearInterval(rssTimer);

  // Unsubscribe one channel: nothing more arrives on it, the others go on.
  const follower = "/teleop-pair-0/teleop/follower/state";
  const [fSub] = [...subs].find(([, ch]) => topicOf.get(ch) === follower);
  state.client.unsubscribe(fSub);
  await sleep(200);
  const cut = Date.now();
  await sleep(500);
  const afterUnsub = (arrivals.get(follower) ?? 0) > cut;
  const othersGoOn = (arrivals.get("/teleop-pair-0/teleop/leader/state") ?? 0) > cut;
  stall.destroy();
  state.client.close();
  const warned = state.statuses.some((x) => x.level === 1 && x.message.includes("no channel 999"));
  finish({ counts, decodeErrors, badValues, stampsBack, stampsOff, rss, afterUnsub, othersGoOn, refusal, warned, samples });
}

function finish(r) {
  const rates = {};
  for (const [k, n] of r.counts ?? []) rates[k] = n / (WINDOW_MS / 1000);
  if (r.counts) {
    // The endpoints publish at 1 kHz: their topics come at the rate. The channel releases the
    // delayed ones unevenly (time-varying delay, losses), and a gap of more than two periods
    // is not made up: lower, never above the rate.
    for (const topic of Object.keys(EXPECTED).filter((t) => t.includes("/state"))) {
      const hz = rates[`${topic}|`] ?? 0;
      const low = topic.endsWith("/delayed") ? 0.75 : 0.9;
      check(hz >= low * rate && hz <= 1.02 * rate, `${topic}: ${hz} Hz, expected ${rate} (-${Math.round(100 - 100 * low)} %, +2 %)`);
    }
    for (const role of ["leader", "follower", "channel"]) {
      const hz = rates[`/teleop/status|${role}`] ?? 0;  // 10 Hz senders, under the rate
      check(hz >= 7 && hz <= 12, `/teleop/status from ${role}: ${hz} Hz, expected 10`);
    }
    check(r.decodeErrors === 0, `${r.decodeErrors} messages did not decode`);
    check(r.badValues === 0, `${r.badValues} decoded messages with values out of place`);
    check(r.stampsBack === 0 && r.stampsOff === 0, `receive times: ${r.stampsBack} backwards, ${r.stampsOff} off the clock`);
    check(!r.afterUnsub, "messages after unsubscribe");
    check(r.refusal === 400, `a client without the subprotocol: ${r.refusal}, expected HTTP 400`);
    check(r.warned, "no status warning for a subscription to channel 999");
    check(r.othersGoOn, "the other channels stopped after one unsubscribe");
    const growth = Math.max(...r.rss) - r.rss[0];
    // At 1000 Hz the stalled client is owed ~0.6 MB/s: unbounded, the server grows by megabytes.
    check(r.rss.length > 5 && growth < 1024, `stalled server's RSS grew ${growth} KiB in the window (limit 1 MiB)`);
  }
  const out = { rates, ...r, counts: undefined, rss_kib: r.rss, failures };
  fs.writeFileSync(outPath, JSON.stringify(out, (k, v) => (typeof v === "bigint" ? Number(v) : v), 2));
  console.log(JSON.stringify(out.rates));
  console.log(`view_client: state samples kept: ${Object.values(r.samples ?? {}).map((v) => v.length).join(" ")}`);
  console.log(`view_client: RSS of the stalled server (KiB): ${(r.rss ?? []).join(" ")}`);
  for (const f of failures) console.log(`view_client: FAILED: ${f}`);
  process.exit(failures.length ? 1 : 0);
}

main().catch((e) => {
  console.log(`view_client: FAILED: ${e.stack || e}`);
  process.exit(1);
});
