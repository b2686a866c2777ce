// The device boundary of a run (teleop run --device both) read by clients nobody here wrote,
// against what the devices logged (issue 24; docs/devices.md, "Checked by";
// tests/system/device_wire_clients.sh):
//   node check_device_wire.js samples RUN_DIR READER_OUT
//     the lines ros2_fastdds_reader (Fast DDS, fastddsgen -typeros2) printed;
//   node check_device_wire.js payloads RUN_DIR MSG_DIR PAYLOADS.tsv
//     the CDR payloads tshark exported from the capture (fields topic, encapsulation kind,
//     serialized data in hex without the 4-byte encapsulation header; a packet with several
//     DATA submessages has each field comma-joined), decoded by
//     @foxglove/rosmsg2-serialization against the .msg definitions of msg/.
// Every sample of every boundary topic of pair 0 (both sides' measured_js, servo_jf,
// operating_state, joint_states, the follower's measured_cf) must match the devices' logs
// (tests/js/device_log_match.js: by stamp, to the CSV's 10 digits), and each topic must have
// at least device_log_match's fewest distinct samples.
"use strict";
const fs = require("fs");
const path = require("path");
const { matchAll, parseLine, kRelTol } = require("./device_log_match");

function fail(what) {
  console.error(`check_device_wire: FAILED: ${what}`);
  process.exit(1);
}

// The definition text of pkg/Type with its dependencies, as ROS 2 tools concatenate them.
function reader(msgDir, main, deps) {
  const { parse } = require("@foxglove/rosmsg");
  const { MessageReader } = require("@foxglove/rosmsg2-serialization");
  const read = (t) => {
    const [pkg, type] = t.split("/");
    return fs.readFileSync(path.join(msgDir, pkg, "msg", `${type}.msg`), "utf8");
  };
  let text = read(main);
  for (const d of deps) text += `\n${"=".repeat(80)}\nMSG: ${d}\n${read(d)}`;
  return new MessageReader(parse(text, { ros2: true }));
}

function stampNs(t) {
  return BigInt(t.sec) * 1000000000n + BigInt(t.nanosec);
}

const kHeader = ["std_msgs/Header", "builtin_interfaces/Time"];

// The decoded message as the record device_log_match compares.
function record(topic, leaf, m) {
  const side = topic.includes("/leader/") ? "leader" : "follower";
  const s = { topic, leaf, side, stamp: stampNs(m.header.stamp) };
  if (leaf === "operating_state") return { ...s, state: m.state };
  if (leaf === "measured_cf") {
    const { force: f, torque: t } = m.wrench;
    return { ...s, frame: m.header.frame_id, force: [f.x, f.y, f.z], torque: [t.x, t.y, t.z] };
  }
  return {
    ...s,
    names: m.name,
    position: [...m.position],
    velocity: [...m.velocity],
    effort: [...m.effort],
  };
}

// Each DATA submessage of the capture: [topic, kind, hex].
function submessages(file) {
  const out = [];
  for (const line of fs.readFileSync(file, "utf8").split("\n")) {
    if (!line) continue;
    const [topics, kinds, hexes] = line.split("\t").map((f) => (f ?? "").split(","));
    for (let i = 0; i < hexes.length; ++i)
      if (hexes[i] && topics[i]) out.push([topics[i], kinds[i], hexes[i]]);
  }
  return out;
}

function decodePayloads(msgDir, file, expected) {
  const js = reader(msgDir, "sensor_msgs/JointState", kHeader);
  const readers = {
    measured_js: js,
    servo_jf: js,
    joint_states: js,
    measured_cf: reader(msgDir, "geometry_msgs/WrenchStamped",
      [...kHeader, "geometry_msgs/Wrench", "geometry_msgs/Vector3"]),
    operating_state: reader(msgDir, "crtk_msgs/OperatingState", kHeader),
  };
  const samples = [];
  for (const [topic, kind, hex] of submessages(file)) {
    // This run's boundary only: another test on the same domain (rare: domains are picked
    // from the pid) would otherwise make a mismatch.
    if (!expected.includes(topic)) continue;
    const leaf = topic.slice(topic.lastIndexOf("/") + 1);
    // The 4-byte encapsulation header tshark shows apart: kind (big endian), options 0.
    const cdr = Buffer.concat([Buffer.from([0, Number(kind) & 0xff, 0, 0]), Buffer.from(hex, "hex")]);
    samples.push(record(topic, leaf, readers[leaf].readMessage(cdr)));
  }
  return samples;
}

// The DDS names of pair 0's boundary topics in the run's namespace.
function expectedTopics(runDir) {
  const scenario = JSON.parse(fs.readFileSync(path.join(runDir, "scenario.json"), "utf8"));
  const given = scenario.device?.namespace ?? "/teleop";  // device.namespace's default
  const ns = given === "/" ? "" : given;
  const t = [];
  for (const side of ["leader", "follower"])
    for (const leaf of ["measured_js", "servo_jf", "operating_state", "joint_states"])
      t.push(`rt${ns}/pair0/${side}/${leaf}`);
  t.push(`rt${ns}/pair0/follower/measured_cf`);
  return t.sort();
}

function main() {
  const [mode, runDir, ...rest] = process.argv.slice(2);
  let samples, client;
  if (mode === "samples") {
    client = "ros2_fastdds_reader";
    samples = fs.readFileSync(rest[0], "utf8").split("\n").filter(Boolean).map(parseLine);
  } else if (mode === "payloads") {
    client = "@foxglove/rosmsg2-serialization";
    samples = decodePayloads(rest[0], rest[1], expectedTopics(runDir));
  } else {
    fail("usage: check_device_wire.js samples RUN_DIR FILE | payloads RUN_DIR MSG_DIR FILE");
  }
  let matched;
  try {
    matched = matchAll(runDir, samples);
  } catch (e) {
    fail(e.message);
  }
  const { topics, stats } = matched;
  for (const [topic, t] of Object.entries(topics).sort())
    console.log(`check_device_wire: ${client}: ${topic}: ${t.samples} samples, ` +
      `${t.stamps.size} distinct (at least ${t.fewest}), each equal to the devices' log ` +
      `(rel. ${kRelTol})`);
  console.log(`  not compared: ${stats.first} states of the first tick (no effort before it), ` +
    `${stats.last} commands on the last tick's state, ${stats.end} final DISABLED; ` +
    `${stats.superseded} commands superseded by a later one before the device took them`);
  const want = expectedTopics(runDir);
  const got = Object.keys(topics).sort();
  if (JSON.stringify(want) !== JSON.stringify(got)) fail(`topics ${got}, expected ${want}`);
  const few = Object.entries(topics).filter(([, t]) => t.stamps.size < t.fewest);
  if (few.length) fail(`too few samples: ${few.map(([n, t]) => `${n} ${t.stamps.size}`)}`);
}

main();
