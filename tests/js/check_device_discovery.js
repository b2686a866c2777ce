// What tshark decoded of a run's discovery (issue 24; docs/devices.md, "Checked by";
// tests/system/device_wire_clients.sh): every SEDP DATA submessage of the builtin publications
// (writer entity 0x3c2) and subscriptions (0x4c2) writers, from tshark's JSON
// (-T json --no-duplicate-keys). Each boundary topic of pair 0 must be announced by at least
// one writer and one reader, every announcement of an rt/ topic with ROS 2's type name of its
// leaf and with no partition (docs/devices.md, "QoS").
//   node check_device_discovery.js SEDP_JSON RUN_DIR
"use strict";
const fs = require("fs");
const path = require("path");

const kTypes = {
  measured_js: "sensor_msgs::msg::dds_::JointState_",
  servo_jf: "sensor_msgs::msg::dds_::JointState_",
  joint_states: "sensor_msgs::msg::dds_::JointState_",
  measured_cf: "geometry_msgs::msg::dds_::WrenchStamped_",
  operating_state: "crtk_msgs::msg::dds_::OperatingState_",
};
const kSedp = { "0x000003c2": "publication", "0x000004c2": "subscription" };

function fail(what) {
  console.error(`check_device_discovery: FAILED: ${what}`);
  process.exit(1);
}

// Every value under key `k` anywhere in o (tshark nests parameters in named subtrees).
function values(o, k, out = []) {
  if (Array.isArray(o)) for (const x of o) values(x, k, out);
  else if (o && typeof o === "object")
    for (const [key, v] of Object.entries(o)) {
      if (key === k) [v].flat().forEach((x) => out.push(x));
      else values(v, k, out);
    }
  return out;
}

// The submessages of a frame's RTPS layer(s): the entries of rtps.sm.id_tree.
function submessages(layers) {
  const out = [];
  for (const rtps of [layers.rtps ?? []].flat())
    for (const sm of [rtps["rtps.sm.id_tree"] ?? []].flat()) out.push(sm);
  return out;
}

function announcements(file) {
  const out = [];
  for (const frame of JSON.parse(fs.readFileSync(file, "utf8")))
    for (const sm of submessages(frame._source.layers)) {
      const kind = kSedp[sm["rtps.sm.wrEntityId"]];
      const [topic] = values(sm, "rtps.param.topicName");
      if (!kind || topic === undefined) continue;
      const partitions = values(sm, "rtps.param.partition").filter((p) => p !== "");
      out.push({ kind, topic, types: values(sm, "rtps.param.typeName"), partitions });
    }
  return out;
}

function main() {
  const [file, runDir] = process.argv.slice(2);
  const scenario = JSON.parse(fs.readFileSync(path.join(runDir, "scenario.json"), "utf8"));
  const given = scenario.device?.namespace ?? "/teleop";  // device.namespace's default
  const ns = given === "/" ? "" : given;
  const seen = {};
  const all = announcements(file);
  for (const a of all) {
    if (!a.topic.startsWith("rt/")) continue;
    const leaf = a.topic.slice(a.topic.lastIndexOf("/") + 1);
    if (a.types.length !== 1 || a.types[0] !== kTypes[leaf])
      fail(`${a.kind} of ${a.topic} with type ${a.types}, expected ${kTypes[leaf]}`);
    if (a.partitions.length) fail(`${a.kind} of ${a.topic} in partition ${a.partitions}`);
    const s = (seen[a.topic] ??= { publication: 0, subscription: 0 });
    s[a.kind] += 1;
  }
  for (const side of ["leader", "follower"])
    for (const leaf of Object.keys(kTypes)) {
      if (leaf === "measured_cf" && side === "leader") continue;
      const topic = `rt${ns}/pair0/${side}/${leaf}`;
      const s = seen[topic];
      if (!s || !s.publication || !s.subscription)
        fail(`${topic}: ${JSON.stringify(s ?? {})} announcements, a writer's and a reader's expected`);
      console.log(`check_device_discovery: tshark: ${topic} ${kTypes[leaf]}: ` +
        `${s.publication} publication, ${s.subscription} subscription announcements, no partition`);
    }
  console.log(`check_device_discovery: ${all.length} SEDP announcements decoded, ` +
    `${Object.keys(seen).length} rt/ topics`);
}

main();
