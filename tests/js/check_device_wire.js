// The device boundary's CDR payloads, captured on the wire, decoded by
// @foxglove/rosmsg2-serialization against the .msg definitions of msg/ (issue 24; docs/devices.md,
// "Checked by"): every captured sensor_msgs/JointState and geometry_msgs/WrenchStamped must
// carry exactly the values device_probe wrote (its stdout, matched by header.stamp).
//   node check_device_wire.js MSG_DIR PAYLOADS.tsv PROBE.csv
// PAYLOADS.tsv: tshark's fields topic, encapsulation kind, serialized data (hex, without the
// 4-byte encapsulation header), one DATA submessage a line (tests/system/device_wire_clients.sh).
"use strict";
const fs = require("fs");
const path = require("path");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

function check(ok, what) {
  if (!ok) {
    console.error(`check_device_wire: FAILED: ${what}`);
    process.exit(1);
  }
}

// The definition text of pkg/Type with its dependencies, as ROS 2 tools concatenate them.
function definition(msgDir, main, deps) {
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

// probe.csv: "js,<stamp>,<names>,<9 doubles>" and "cf,<stamp>,<frame>,<6 doubles>".
function probeValues(file) {
  const byStamp = new Map();
  for (const line of fs.readFileSync(file, "utf8").split("\n")) {
    if (!line) continue;
    const f = line.split(",");
    byStamp.set(`${f[0]}:${f[1]}`, { label: f[2], values: f.slice(3).map(Number) });
  }
  return byStamp;
}

function main() {
  const [msgDir, payloads, probe] = process.argv.slice(2);
  const readers = {
    js: definition(msgDir, "sensor_msgs/JointState", ["std_msgs/Header", "builtin_interfaces/Time"]),
    cf: definition(msgDir, "geometry_msgs/WrenchStamped", [
      "std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Wrench", "geometry_msgs/Vector3",
    ]),
  };
  const wrote = probeValues(probe);
  const counts = { js: 0, cf: 0 };
  for (const line of fs.readFileSync(payloads, "utf8").split("\n")) {
    if (!line) continue;
    const [topic, kind, hex] = line.split("\t");
    const leaf = topic.endsWith("/measured_js") ? "js" : topic.endsWith("/measured_cf") ? "cf" : null;
    if (leaf === null || !hex) continue;
    // The 4-byte encapsulation header tshark shows apart: kind (big endian), options 0.
    const cdr = Buffer.concat([Buffer.from([0, Number(kind) & 0xff, 0, 0]), Buffer.from(hex, "hex")]);
    const m = readers[leaf].readMessage(cdr);
    const key = `${leaf}:${stampNs(m.header.stamp)}`;
    const w = wrote.get(key);
    check(w !== undefined, `${topic}: a sample of stamp ${key} that device_probe did not write`);
    let got, label;
    if (leaf === "js") {
      got = [...m.position, ...m.velocity, ...m.effort];
      label = m.name.join(";");
    } else {
      const { force: f, torque: t } = m.wrench;
      got = [f.x, f.y, f.z, t.x, t.y, t.z];
      label = m.header.frame_id;
    }
    check(label === w.label, `${key}: names/frame "${label}", written "${w.label}"`);
    check(got.length === w.values.length && got.every((v, i) => v === w.values[i]),
      `${key}: decoded ${got.join(",")}, written ${w.values.join(",")}`);
    counts[leaf] += 1;
  }
  console.log(`check_device_wire: ${counts.js} JointState, ${counts.cf} WrenchStamped payloads ` +
    "decoded by @foxglove/rosmsg2-serialization, each with the values device_probe wrote");
  check(counts.js >= 50 && counts.cf >= 50, "at least 50 payloads of each type");
}

main();
