// bench/view_load_client.mjs: one `teleop view` client for bench/record_cost.sh (docs/view.md):
// @foxglove/ws-protocol's FoxgloveClient connects, subscribes to every advertised channel (as
// tests/js/view_client.mjs does) and decodes every message with
// @foxglove/rosmsg2-serialization against the advertised schema, until SIGTERM/SIGINT; then it
// writes what it got to RESULT_FILE (JSON: messages and bytes per topic, decode errors).
// Channels advertised later (a pair that starts after the client) are subscribed to as well.
//   NODE_PATH=.../node_modules node view_load_client.mjs URL RESULT_FILE
import { createRequire } from "module";
import fs from "fs";
import path from "path";

const require = createRequire(path.resolve(process.env.NODE_PATH, "..", "resolve-from-here.js"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const [url, outPath] = process.argv.slice(2);
if (!url || !outPath) {
  console.error("usage: view_load_client.mjs URL RESULT_FILE");
  process.exit(2);
}
const topics = new Map(); // topic → {messages, bytes}
const readers = new Map(); // subscription id → [topic, MessageReader]
let decodeErrors = 0, connected = false;

function connect() {
  const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  client.on("open", () => (connected = true));
  client.on("error", (e) => console.error(`view_load_client: ${e.message ?? e}`));
  client.on("close", () => (connected = false));
  client.on("advertise", (channels) => {
    for (const c of channels) {
      const sub = client.subscribe(c.id);
      readers.set(sub, [c.topic, new MessageReader(parse(c.schema, { ros2: true }))]);
      topics.set(c.topic, { messages: 0, bytes: 0 });
    }
  });
  client.on("message", ({ subscriptionId, data }) => {
    const [topic, reader] = readers.get(subscriptionId) ?? [];
    if (!reader) return;
    const t = topics.get(topic);
    t.messages += 1;
    t.bytes += data.byteLength;
    try {
      reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    } catch {
      ++decodeErrors;
    }
  });
  return client;
}

const client = connect();
const finish = () => {
  const out = { url, connected, decode_errors: decodeErrors, topics: Object.fromEntries(topics) };
  fs.writeFileSync(outPath, JSON.stringify(out, null, 1));
  client.close();
  process.exit(0);
};
process.on("SIGTERM", finish);
process.on("SIGINT", finish);
