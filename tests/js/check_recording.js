// Reads a recording of `teleop record` with clients written by others (docs/testing.md,
// "Recording"): @mcap/core (McapIndexedReader and McapStreamReader, CRCs checked, zstd through
// fzstd) finds the summary, the chunk indexes and every message; @foxglove/rosmsg parses the
// recording's own ros2msg schemas and @foxglove/rosmsg2-serialization decodes every message
// with them. The decoded values are compared with the programs' CSV logs and JSON summaries.
//
//   node check_recording.js REC.mcap RUN_DIR RECORDER_LOG
//   node check_recording.js --killed REC.mcap N   (a killed recorder's file: N messages readable)
//   node check_recording.js --view DECODED_JSON RUN_DIR   (what a view client decoded)
//   node check_recording.js --view-device DECODED_JSON RUN_DIR   (view_device_client.mjs's)
// Exits 1 with the reason on the first failed check.
"use strict";
const fs = require("fs");
const path = require("path");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { crc32 } = require("@foxglove/crc");
const fzstd = require("fzstd");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const decompressHandlers = {
  zstd: (buffer, size) => fzstd.decompress(buffer, new Uint8Array(Number(size))),
};

function check(ok, what) {
  if (!ok) {
    console.error(`check_recording: FAILED: ${what}`);
    process.exit(1);
  }
}

function readCsv(file) {
  const lines = fs.readFileSync(file, "utf8").trim().split("\n");
  const header = lines[0].split(",");
  return lines.slice(1).map((l) => {
    const v = l.split(",").map(Number);
    return Object.fromEntries(header.map((h, i) => [h, v[i]]));
  });
}

// "teleop record: /topic   received   written   dropped" rows of the recorder's report.
function recorderReport(file) {
  const rows = {};
  for (const line of fs.readFileSync(file, "utf8").split("\n")) {
    const m = /^teleop record: (\/\S+)\s+(\d+)\s+(\d+)\s+(\d+)$/.exec(line);
    if (m) rows[m[1]] = { received: +m[2], written: +m[3], dropped: +m[4] };
    const missed = /^teleop record: (\d+) samples of the state topics never reached the recorder/.exec(line);
    if (missed) rows.missed = +missed[1];
  }
  return rows;
}

// The relative rounding of a CSV value: the logs carry 10 significant digits.
const CSV_DIGITS = 5e-10;

function near(a, b) {
  return Math.abs(a - b) <= 1e-9 * Math.max(1, Math.abs(a), Math.abs(b));
}

async function openIndexed(bytes) {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  return McapIndexedReader.Initialize({ readable, decompressHandlers });
}

function streamCounts(bytes) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const counts = new Map();
  let dataEnd;
  for (let rec; (rec = reader.nextRecord()); ) {
    if (rec.type === "Message") counts.set(rec.channelId, (counts.get(rec.channelId) ?? 0) + 1);
    if (rec.type === "DataEnd") dataEnd = rec;
  }
  check(reader.done(), "McapStreamReader reached the end of the file");
  check(dataEnd !== undefined, "McapStreamReader found a DataEnd record");
  return counts;
}

// Every message through the index, decoded with the recording's own schema.
async function readAll(reader) {
  const decoders = new Map();
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    check(schema && schema.encoding === "ros2msg", `channel ${ch.topic}: a ros2msg schema`);
    check(ch.messageEncoding === "cdr", `channel ${ch.topic}: message encoding cdr`);
    const text = new TextDecoder().decode(schema.data);
    decoders.set(id, new MessageReader(parse(text, { ros2: true })));
  }
  const byTopic = new Map();
  for (const ch of reader.channelsById.values()) byTopic.set(ch.topic, []);
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    const msg = decoders.get(m.channelId).readMessage(m.data);
    byTopic.get(ch.topic).push({ log: m.logTime, pub: m.publishTime, msg });
  }
  return byTopic;
}

function checkSummary(reader, bytes, byTopic, report) {
  check(reader.header.profile === "ros2", `Header.profile ros2, found ${reader.header.profile}`);
  const stats = reader.statistics;
  check(stats !== undefined, "a Statistics record in the summary");
  check(stats.chunkCount > 0 && reader.chunkIndexes.length === stats.chunkCount,
        `one ChunkIndex per chunk (${reader.chunkIndexes.length} for ${stats.chunkCount})`);
  const dataCrc = crc32(bytes.subarray(0, Number(reader.dataEndOffset)));
  check(reader.dataSectionCrc === dataCrc,
        `DataEnd's data section CRC ${reader.dataSectionCrc} equals ${dataCrc}`);
  const streamed = streamCounts(bytes);
  let total = 0;
  for (const [id, ch] of reader.channelsById) {
    const n = byTopic.get(ch.topic).length;
    total += n;
    check(BigInt(n) === stats.channelMessageCounts.get(id),
          `${ch.topic}: ${n} messages read, Statistics says ${stats.channelMessageCounts.get(id)}`);
    check((streamed.get(id) ?? 0) === n, `${ch.topic}: the stream reader read ${streamed.get(id)}`);
    check(report[ch.topic] && report[ch.topic].written === n,
          `${ch.topic}: ${n} messages, the recorder reported ${JSON.stringify(report[ch.topic])}`);
    console.log(`${ch.topic}: ${n} messages (Statistics, index, stream, recorder agree)`);
  }
  check(BigInt(total) === stats.messageCount, "Statistics.message_count");
}

// A state topic: seqs strictly increasing, each log_time >= publish_time (one host's clock);
// returns the number of seqs missing between the first and the last.
function checkStateOrder(topic, recs) {
  check(recs.length > 0, `${topic}: messages`);
  let gaps = 0;
  for (let i = 0; i < recs.length; ++i) {
    const { log, pub, msg } = recs[i];
    check(log >= pub, `${topic} seq ${msg.seq}: log_time ${log} >= publish_time ${pub}`);
    check(pub === msg.t_send_ns, `${topic} seq ${msg.seq}: publish_time is t_send_ns`);
    if (i > 0) {
      check(msg.seq > recs[i - 1].msg.seq, `${topic}: seq increasing at ${msg.seq}`);
      gaps += Number(msg.seq - recs[i - 1].msg.seq) - 1;
    }
  }
  return gaps;
}

// The state at seq k is the CSV row k: q, qd and tau (leader: ql_*, dql_*, taul_*; follower:
// qf_*, dqf_*, tauf_*).
function checkValues(topic, recs, rows, side) {
  const fields = [["q", `q${side}`], ["qd", `dq${side}`], ["tau", `tau${side}`]];
  let beyond = 0;
  for (const { msg } of recs) {
    const row = rows[Number(msg.seq)];
    if (row === undefined) { ++beyond; continue; }
    for (const [field, column] of fields) {
      check(msg[field].length === 2, `${topic}: 2 joints in ${field}`);
      for (let j = 0; j < 2; ++j) {
        const want = row[`${column}_${j + 1}`];
        check(near(msg[field][j], want),
              `${topic} seq ${msg.seq}: ${field}[${j}] ${msg[field][j]} equals the CSV's ${want}`);
      }
    }
  }
  check(beyond <= 2, `${topic}: ${beyond} samples after the last CSV row (the final ones only)`);
}

// The recorder received what DDS delivered to it: every count within loss of the channel's.
function checkCounts(topic, recorded, program, what) {
  const lost = program - recorded;
  check(lost >= 0 && lost <= Math.max(5, 0.01 * program),
        `${topic}: ${recorded} recorded, ${what} ${program}`);
  console.log(`${topic}: ${recorded} recorded, ${what} ${program}${lost === 0 ? " (exact)" : ""}`);
}

// Every state message has this layout (wire_version 2) and a wave per joint; the channel
// relays each sample unchanged, so a delayed copy carries the wave and energy of the sample
// with its seq on the sender's own topic.
function checkWireFields(side, own, delayed, least) {
  const bySeq = new Map(own.map(({ msg }) => [msg.seq, msg]));
  let relayed = 0;
  for (const [topic, recs] of [[`${side}/state`, own], [`${side}/state/delayed`, delayed]])
    for (const { msg } of recs) {
      check(msg.wire_version === 2, `${topic} seq ${msg.seq}: wire_version ${msg.wire_version}, expected 2`);
      check(msg.wave.length === msg.q.length, `${topic} seq ${msg.seq}: ${msg.wave.length} waves for ${msg.q.length} joints`);
      check([...msg.wave, msg.energy].every(Number.isFinite), `${topic} seq ${msg.seq}: finite wave and energy`);
    }
  for (const { msg } of delayed) {
    const o = bySeq.get(msg.seq);
    if (o === undefined) continue;
    ++relayed;
    check(o.energy === msg.energy && o.wave.every((w, j) => w === msg.wave[j]),
          `${side}/state/delayed seq ${msg.seq}: wave ${msg.wave}, energy ${msg.energy} as sent: ${o.wave}, ${o.energy}`);
  }
  check(relayed >= least.relayed * delayed.length,
        `${side}: ${relayed} of ${delayed.length} delayed samples on the own topic too`);
}

// The wave controller's outgoing wave (docs/control.md, "Wave variables") from the CSV: at a
// tick k whose controller ran, as the one before (coupling > 0 in both rows),
// w_k = √(2b) (q_k − q_{k−1})/h − w_in,k−1, where w_in,k−1 is the wave of the remote sample
// the side held at k−1 (rx_seq), as the recording has it on the delayed topic. Exact with
// delay_gain "off" and no filter (f = 1); otherwise only the wave's presence is checked.
function checkWave(side, own, remoteDelayed, rows, prefix, scenario, least) {
  const w = scenario.controller.wave ?? {};
  const exact = w.delay_gain === "off" && !(w.filter_hz > 0);
  const h = scenario.control_period;
  const n = own[0].msg.q.length;
  const b = [].concat(w.b ?? 1);
  const sqrt2b = [...Array(n).keys()].map((j) => Math.sqrt(2 * (b.length === 1 ? b[0] : b[j])));
  const remote = new Map(remoteDelayed.map(({ msg }) => [Number(msg.seq), msg.wave]));
  let checked = 0, largest = 0;
  for (const { msg } of own) {
    const k = Number(msg.seq), row = rows[k], prev = rows[k - 1];
    for (const v of msg.wave) largest = Math.max(largest, Math.abs(v));
    if (!exact || !row || !prev || !(row.coupling > 0 && prev.coupling > 0)) continue;
    const held = prev.rx_seq < 0 ? Array(n).fill(0) : remote.get(prev.rx_seq);
    if (held === undefined) continue;  // the recorder missed that sample
    for (let j = 0; j < n; ++j) {
      const q = row[`q${prefix}_${j + 1}`], qPrev = prev[`q${prefix}_${j + 1}`];
      const want = sqrt2b[j] * ((q - qPrev) / h) - held[j];
      // The CSV's 10 significant digits: each q within 5e-10 of its value, over h.
      const tol = sqrt2b[j] * CSV_DIGITS * (Math.abs(q) + Math.abs(qPrev)) / h + 1e-12 * Math.abs(held[j]);
      check(Math.abs(msg.wave[j] - want) <= tol,
            `${side} seq ${k}: wave[${j}] ${msg.wave[j]}, the CSV's q and the held wave give ${want} (±${tol})`);
    }
    ++checked;
  }
  check(largest > 0, `${side}: a wave run sent only zero waves`);
  if (exact)
    check(checked > least.checked * own.length,
          `${side}: only ${checked} of ${own.length} waves checked against the CSV`);
  console.log(`${side}: wave up to ${largest.toPrecision(4)}, ${checked} ticks equal to the CSV's q and the held wave`);
}

// The TDPA port energy (docs/control.md, "TDPA"): E_in grows by h·max(−P, 0) a tick, with
// P = (k_d (q̇_rx − q̇) + k_b (q_rx − q))·q̇ from the CSV's q, q̇, q_rx and the held sample's
// q̇ (rx_seq, from the recording), minus what the passivity controller dissipates: equal
// with passivity_controller "off", at least that with it on. Never decreasing.
function checkTdpa(side, own, remoteDelayed, rows, prefix, scenario, least) {
  const c = scenario.controller, h = scenario.control_period;
  const exact = (c.tdpa ?? {}).passivity_controller === "off";
  const remote = new Map(remoteDelayed.map(({ msg }) => [Number(msg.seq), msg.qd]));
  const rx = prefix === "l" ? "f" : "l";
  const n = own[0].msg.q.length;
  let checked = 0;
  for (let i = 1; i < own.length; ++i) {
    const m = own[i].msg, before = own[i - 1].msg, k = Number(m.seq), row = rows[k];
    check(m.energy >= before.energy, `${side} seq ${k}: energy ${m.energy} fell from ${before.energy}`);
    if (!row || Number(before.seq) !== k - 1 || !(row.coupling > 0) || row.rx_seq < 0) continue;
    const qdRx = remote.get(row.rx_seq);
    if (qdRx === undefined) continue;
    let power = 0, scale = 0;
    for (let j = 1; j <= n; ++j) {
      const qd = row[`dq${prefix}_${j}`], q = row[`q${prefix}_${j}`], qRx = row[`q${rx}_rx_${j}`];
      power += (c.kd * (qdRx[j - 1] - qd) + c.kb * (qRx - q)) * qd;
      scale += (c.kd * (Math.abs(qdRx[j - 1]) + 2 * Math.abs(qd)) + c.kb * (Math.abs(qRx) + Math.abs(q))) * Math.abs(qd);
    }
    const want = h * Math.max(-power, 0), got = m.energy - before.energy;
    // The CSV's digits in the power, and the sum's rounding in the energies on the wire.
    const tol = 4 * CSV_DIGITS * h * scale + 4e-16 * Math.abs(m.energy);
    check(exact ? Math.abs(got - want) <= tol : got >= want - tol,
          `${side} seq ${k}: energy rose ${got}, the CSV gives ${exact ? "" : "at least "}${want}`);
    ++checked;
  }
  const last = own[own.length - 1].msg.energy;
  check(checked > least.checked * own.length,
        `${side}: only ${checked} of ${own.length} energies checked against the CSV`);
  console.log(`${side}: port energy ${last.toPrecision(4)} J at the end, ${checked} ticks checked against the CSV`);
  return last;
}

// What each controller puts into the new fields: checked against the CSV for wave and tdpa,
// zeros from the others. `least`: the fractions of the delayed samples that must also be on
// the own topic, and of the own samples that must be checked against the CSV (a recording has
// nearly all; a view client at 100 Hz one in ten of each topic).
function checkControllerFields(runDir, byTopic, csv, least = { relayed: 0.9, checked: 0.3 }) {
  const scenario = JSON.parse(fs.readFileSync(path.join(runDir, "scenario.json"), "utf8"));
  const type = scenario.controller.type;
  const p = "/teleop-pair-0/teleop/";
  let energy = 0;
  for (const [side, other, prefix] of [["leader", "follower", "l"], ["follower", "leader", "f"]]) {
    const own = byTopic.get(`${p}${side}/state`);
    const heard = byTopic.get(`${p}${other}/state/delayed`);  // what this side received
    checkWireFields(side, own, byTopic.get(`${p}${side}/state/delayed`), least);
    if (type === "wave") checkWave(side, own, heard, csv[side], prefix, scenario, least);
    else if (type === "tdpa") energy += checkTdpa(side, own, heard, csv[side], prefix, scenario, least);
    else
      check(own.every(({ msg }) => msg.energy === 0 && msg.wave.every((w) => w === 0)),
            `${side} (${type}): zero waves and energies`);
  }
  if (type === "tdpa") check(energy > 0, "a tdpa run whose ports put no energy into the channel");
  console.log(`check_recording: wire_version 2, wave and energy (${type}) checked`);
}

function checkRun(byTopic, runDir, report) {
  const leader = readCsv(path.join(runDir, "leader.csv"));
  const follower = readCsv(path.join(runDir, "follower.csv"));
  const channel = JSON.parse(fs.readFileSync(path.join(runDir, "channel.json"), "utf8"));
  const p = "/teleop-pair-0/teleop/";
  const sides = [["leader", leader, "l", channel.forward], ["follower", follower, "f", channel.backward]];
  let allGaps = 0, stateDropped = 0;
  for (const [side, rows, prefix, dir] of sides) {
    const own = byTopic.get(`${p}${side}/state`), delayed = byTopic.get(`${p}${side}/state/delayed`);
    const gaps = checkStateOrder(`${side}/state`, own);
    allGaps += gaps + checkStateOrder(`${side}/state/delayed`, delayed);
    for (const t of ["state", "state/delayed"]) stateDropped += report[`${p}${side}/${t}`].dropped;
    checkValues(`${side}/state`, own, rows, prefix);
    checkValues(`${side}/state/delayed`, delayed, rows, prefix);
    checkCounts(`${side}/state`, own.length, dir.received + dir.upstream_lost,
                "sent as the channel counted them (received + upstream_lost)");
    checkCounts(`${side}/state/delayed`, delayed.length, dir.forwarded, "forwarded by the channel");
    console.log(`${side}/state: ${gaps} seqs missing in the recording`);
  }
  // What the recorder says never reached it is what the file lacks between its samples (and
  // what its queue dropped, if it did).
  check(report.missed !== undefined && report.missed <= allGaps && allGaps <= report.missed + stateDropped,
        `the recorder says ${report.missed} state samples never reached it, the file lacks ${allGaps} (queue dropped ${stateDropped})`);
  const status = byTopic.get("/teleop/status");
  check(status.length > 0, "status messages");
  for (const { msg } of status)
    check(["leader", "follower", "channel"].includes(msg.role), `status role ${msg.role}`);
  for (const side of ["leader", "follower"]) {
    const json = JSON.parse(fs.readFileSync(path.join(runDir, `${side}.json`), "utf8"));
    const ticks = status.filter((s) => s.msg.role === side).map((s) => Number(s.msg.ticks));
    check(ticks.length > 0, `status of the ${side}`);
    // 10 Hz reports: the last one at most a few reports before the end of the ticks.
    check(Math.max(...ticks) <= json.ticks && Math.max(...ticks) >= json.ticks - 500,
          `${side} status ticks ${Math.max(...ticks)} near ${side}.json's ${json.ticks}`);
  }
  const stats = byTopic.get("/teleop/channel/stats");
  check(stats.length > 0, "channel stats messages");
  const fwd = stats.filter((s) => s.msg.direction === 0).map((s) => Number(s.msg.forwarded));
  check(Math.max(...fwd) <= channel.forward.forwarded, "stats forwarded <= channel.json's");
  checkControllerFields(runDir, byTopic, { leader, follower });
  checkBoundary(byTopic, runDir);
}

// ---- the device boundary's topics (docs/recording.md, "Device boundary") -------------------
// sensor_msgs/JointState, geometry_msgs/WrenchStamped, crtk_msgs/OperatingState as
// @foxglove/rosmsg2-serialization decodes them with the recording's concatenated schemas.

const stampNs = (h) => BigInt(h.stamp.sec) * 1000000000n + BigInt(h.stamp.nanosec);
const relNear = (a, b) => Math.abs(a - b) <= CSV_DIGITS * 2 * Math.max(Math.abs(a), Math.abs(b)) + 1e-300;

// What the writers put on the wire for a side's model (runtime/endpoint_device.cpp, docs/devices.md
// "Types"): the joint names (a planar arm's joint1..jointN; a URDF arm's moving joints, here only
// required to be n non-empty names) and the wrench's frame_id (the URDF's base_link, else "base").
function modelBoundary(runDir, side, n) {
  const scenario = JSON.parse(fs.readFileSync(path.join(runDir, "scenario.json"), "utf8"));
  const robot = scenario[side].robot;
  if (robot.model === "urdf") return { names: null, frame: robot.base_link };
  return { names: [...Array(n).keys()].map((j) => `joint${j + 1}`), frame: "base" };
}

// A JointState: header.stamp is publish_time, the names the model's (`names`, or n non-empty
// ones when null) as the wire carried them, frame_id empty (teleop's writers send it so),
// arrays of `n` (or 0) finite values.
function checkJointMessages(topic, recs, n, arrays, names) {
  check(recs.length > 0, `${topic}: messages`);
  for (const { log, pub, msg } of recs) {
    check(stampNs(msg.header) === pub, `${topic}: publish_time ${pub} is header.stamp`);
    check(log > 0n, `${topic}: a receive time`);
    check(names ? msg.name.length === names.length && msg.name.every((s, j) => s === names[j])
                : msg.name.length === n && msg.name.every((s) => s.length > 0),
          `${topic}: joint names [${msg.name}], expected [${names ?? `${n} names`}]`);
    check(msg.header.frame_id === "", `${topic}: frame_id "${msg.header.frame_id}", expected ""`);
    for (const a of ["position", "velocity", "effort"]) {
      const want = arrays.includes(a) ? n : 0;
      check(msg[a].length === want && Array.from(msg[a]).every(Number.isFinite),
            `${topic}: ${msg[a].length} finite ${a} values, expected ${want}`);
    }
  }
}

// Each message's values equal a CSV row's (columns `cols`, 10 significant digits), the rows
// found in order; returns the row index of each message (-1: none within `window` rows).
function matchRows(recs, rows, cols, values, window = 400) {
  const found = [];
  let r = 0;
  for (const { msg } of recs) {
    const v = values(msg);
    let hit = -1;
    for (let i = r; i < Math.min(rows.length, r + window) && hit < 0; ++i)
      if (cols.every((c, j) => relNear(v[j], rows[i][c]))) hit = i;
    if (hit >= 0) r = hit;
    found.push(hit);
  }
  return found;
}

function checkMatched(topic, found, what) {
  const missing = found.filter((i) => i < 0).length;
  check(missing <= Math.max(2, 0.01 * found.length),
        `${topic}: ${missing} of ${found.length} messages equal no ${what} row`);
  console.log(`${topic}: ${found.length - missing} of ${found.length} messages equal ${what} rows`);
}

// measured_js: q, q̇ of a tick of <side>-device.csv and the effort applied up to it (the row
// before's tau); measured_cf: |force| the row's fe_meas; servo_jf: the efforts teleop-device
// accepted (its cmd columns) are among the recorded commands.
function checkDeviceSide(byTopic, runDir, side, ns) {
  const p = `${ns}/pair0/${side}/`, s = side[0];
  const rows = readCsv(path.join(runDir, `${side}-device.csv`));
  const dev = JSON.parse(fs.readFileSync(path.join(runDir, `${side}-device.json`), "utf8"));
  const ep = JSON.parse(fs.readFileSync(path.join(runDir, `${side}.json`), "utf8")).device;
  const n = Object.keys(rows[0]).filter((c) => c.startsWith(`q${s}_`)).length;
  const model = modelBoundary(runDir, side, n);
  const js = byTopic.get(`${p}measured_js`) ?? [], cmd = byTopic.get(`${p}servo_jf`) ?? [];
  const op = byTopic.get(`${p}operating_state`) ?? [];
  checkJointMessages(`${p}measured_js`, js, n, ["position", "velocity", "effort"], model.names);
  checkJointMessages(`${p}servo_jf`, cmd, n, ["effort"], model.names);
  checkCounts(`${p}measured_js`, js.length, dev.ticks, `published by teleop-device (${side}-device.json ticks)`);
  checkCounts(`${p}servo_jf`, cmd.length, ep.commands_sent, `sent by the ${side} (${side}.json device.commands_sent)`);
  checkCounts(`${p}operating_state`, op.length, dev.operating_state.samples, `${side}-device.json operating_state.samples`);
  const cols = (g) => [...Array(n).keys()].map((j) => `${g}_${j + 1}`);
  const found = matchRows(js, rows, cols(`q${s}`), (m) => m.position);
  checkMatched(`${p}measured_js`, found, `${side}-device.csv q${s}`);
  found.forEach((i, k) => {
    if (i < 0) return;
    const m = js[k].msg;
    cols(`dq${s}`).forEach((c, j) => check(relNear(m.velocity[j], rows[i][c]), `${p}measured_js: velocity[${j}] ${m.velocity[j]} is row ${i}'s ${c} ${rows[i][c]}`));
    if (i > 0)
      cols(`tau${s}`).forEach((c, j) => check(relNear(m.effort[j], rows[i - 1][c]), `${p}measured_js: effort[${j}] ${m.effort[j]} is row ${i - 1}'s ${c} ${rows[i - 1][c]}`));
  });
  const accepted = rows.filter((r) => r.holding === 0 && cols("cmd").some((c) => r[c] !== 0));
  const cmdFound = matchRows(accepted.map((r) => ({ msg: r })), cmd.map(({ msg }) => Object.fromEntries(cols("cmd").map((c, j) => [c, msg.effort[j]]))), cols("cmd"), (r) => cols("cmd").map((c) => r[c]), 4000);
  checkMatched(`${p}servo_jf`, cmdFound, "recorded servo_jf (each accepted command of the CSV)");
  for (const { msg } of op) check(["DISABLED", "ENABLED", "PAUSED", "FAULT"].includes(msg.state), `${p}operating_state: ${msg.state}`);
  check(op.some(({ msg }) => msg.state === "ENABLED"), `${p}operating_state: never ENABLED`);
  if (side !== "follower") return;
  const cf = byTopic.get(`${p}measured_cf`) ?? [];
  checkCounts(`${p}measured_cf`, cf.length, dev.ticks, "published by the follower's teleop-device (ticks in its JSON)");
  const byStamp = new Map(js.map(({ pub }, k) => [pub, found[k]]));
  let compared = 0;
  for (const { pub, msg } of cf) {
    check(stampNs(msg.header) === pub, `${p}measured_cf: publish_time is header.stamp`);
    check(msg.header.frame_id === model.frame, `${p}measured_cf: frame_id "${msg.header.frame_id}", expected "${model.frame}"`);
    const i = byStamp.get(pub);
    if (i === undefined || i < 0) continue;
    const f = Math.hypot(msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z);
    check(Math.abs(f - Math.abs(rows[i].fe_meas)) <= 1e-9 * Math.max(1, f),
          `${p}measured_cf: |force| ${f} is row ${i}'s fe_meas ${rows[i].fe_meas}`);
    ++compared;
  }
  check(compared >= 0.9 * cf.length, `${p}measured_cf: only ${compared} of ${cf.length} compared with the CSV`);
  console.log(`${p}measured_cf: ${compared} wrenches equal follower-device.csv's fe_meas`);
}

// joint_states (every run): each endpoint's q, q̇ and τ of one of its CSV rows, as many as
// <side>.json device.joint_states.published.
function checkJointStates(byTopic, runDir, ns) {
  for (const side of ["leader", "follower"]) {
    const topic = `${ns}/pair0/${side}/joint_states`, s = side[0];
    const json = JSON.parse(fs.readFileSync(path.join(runDir, `${side}.json`), "utf8")).device.joint_states;
    const recs = byTopic.get(topic) ?? [];
    const rows = readCsv(path.join(runDir, `${side}.csv`));
    const n = Object.keys(rows[0]).filter((c) => c.startsWith(`q${s}_`)).length;
    checkJointMessages(topic, recs, n, ["position", "velocity", "effort"], modelBoundary(runDir, side, n).names);
    checkCounts(topic, recs.length, json.published, `published by the ${side} (${side}.json)`);
    const cols = (g) => [...Array(n).keys()].map((j) => `${g}_${j + 1}`);
    const found = matchRows(recs, rows, [...cols(`q${s}`), ...cols(`dq${s}`)], (m) => [...m.position, ...m.velocity], 4000);
    checkMatched(topic, found, `${side}.csv q${s}, dq${s}`);
  }
}

function checkBoundary(byTopic, runDir) {
  const scenario = JSON.parse(fs.readFileSync(path.join(runDir, "scenario.json"), "utf8"));
  const ns = (scenario.device ?? {}).namespace ?? "/teleop";
  checkJointStates(byTopic, runDir, ns);
  let devices = 0;
  for (const side of ["leader", "follower"]) {
    const has = fs.existsSync(path.join(runDir, `${side}-device.json`));
    const topics = [...byTopic.keys()].filter((t) => t.startsWith(`${ns}/pair0/${side}/`) && !t.endsWith("/joint_states"));
    check(has ? topics.length === (side === "follower" ? 4 : 3) : topics.length === 0,
          `${side}: device channels ${topics} (teleop-device ${has ? "ran" : "did not run"})`);
    if (has) checkDeviceSide(byTopic, runDir, side, ns), ++devices;
  }
  console.log(`check_recording: joint_states${devices ? ` and ${devices} devices' topics` : ""} checked`);
}

// A file without its summary: the indexed reader refuses it, the stream reader reads the
// complete chunks (as many messages as the project's reader found) and then runs out of bytes.
async function checkKilled(file, expected) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  let refused = false;
  try {
    await openIndexed(bytes);
  } catch (e) {
    refused = true;
    console.log(`McapIndexedReader refuses it: ${e.message}`);
  }
  check(refused, "McapIndexedReader refuses a file without its footer");
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  let n = 0;
  for (let rec; (rec = reader.nextRecord()); ) if (rec.type === "Message") ++n;
  check(!reader.done(), "McapStreamReader sees the file is incomplete");
  check(n === expected, `McapStreamReader read ${n} messages, the project's reader ${expected}`);
  console.log(`check_recording: the killed recording has ${n} readable messages`);
}

// What a `teleop view` client decoded (tests/js/view_client.mjs's "samples": the state topics'
// messages, seq as a number) against the run's CSV logs: q, qd and tau of the own topics, and
// the wire fields as checkControllerFields has them.
function checkViewed(file, runDir) {
  const { samples } = JSON.parse(fs.readFileSync(file, "utf8"));
  const byTopic = new Map(Object.entries(samples).map(([t, msgs]) => [t, msgs.map((msg) => ({ msg }))]));
  const csv = { leader: readCsv(path.join(runDir, "leader.csv")), follower: readCsv(path.join(runDir, "follower.csv")) };
  for (const [side, prefix] of [["leader", "l"], ["follower", "f"]]) {
    const own = byTopic.get(`/teleop-pair-0/teleop/${side}/state`);
    check(own && own.length > 100, `view: ${own ? own.length : 0} ${side}/state samples`);
    checkValues(`view ${side}/state`, own, csv[side], prefix);
  }
  checkControllerFields(runDir, byTopic, csv, { relayed: 0, checked: 0.01 });
  console.log("check_recording: the view client's samples agree with the CSV logs");
}

// What view_device_client.mjs decoded from measured_js: each sample a tick of
// <side>-device.csv (q and q̇), nearly all of them.
function checkViewedDevice(file, runDir) {
  const { samples } = JSON.parse(fs.readFileSync(file, "utf8"));
  for (const side of ["leader", "follower"]) {
    const topic = `/teleop/pair0/${side}/measured_js`, s = side[0];
    const recs = (samples[topic] ?? []).map((msg) => ({ msg }));
    check(recs.length > 50, `view: ${recs.length} ${topic} samples`);
    const rows = readCsv(path.join(runDir, `${side}-device.csv`));
    const n = recs[0].msg.position.length;
    const cols = [...Array(n).keys()].flatMap((j) => [`q${s}_${j + 1}`, `dq${s}_${j + 1}`]);
    const found = matchRows(recs, rows, cols, (m) => m.position.flatMap((q, j) => [q, m.velocity[j]]), 4000);
    checkMatched(`view ${topic}`, found, `${side}-device.csv q${s}, dq${s}`);
    const model = modelBoundary(runDir, side, n);
    for (const { msg } of recs) {
      check(model.names ? JSON.stringify(msg.name) === JSON.stringify(model.names) : msg.name.length === n,
            `view ${topic}: joint names [${msg.name}], expected [${model.names ?? `${n} names`}]`);
      check(msg.frame_id === "", `view ${topic}: frame_id "${msg.frame_id}", expected ""`);
    }
    if (side !== "follower") continue;
    const cf = samples[`/teleop/pair0/${side}/measured_cf`] ?? [];
    check(cf.length > 0 && cf.every((w) => w.frame_id === model.frame),
          `view measured_cf: frame_ids [${[...new Set(cf.map((w) => w.frame_id))]}] of ${cf.length}, expected "${model.frame}"`);
  }
  console.log("check_recording: the view client's measured_js agree with teleop-device's CSV logs, names and frames with the model");
}

async function main() {
  if (process.argv[2] === "--view-device") return checkViewedDevice(process.argv[3], process.argv[4]);
  if (process.argv[2] === "--killed") return checkKilled(process.argv[3], Number(process.argv[4]));
  if (process.argv[2] === "--view") return checkViewed(process.argv[3], process.argv[4]);
  const [recFile, runDir, recLog] = process.argv.slice(2);
  check(recLog !== undefined, "usage: check_recording.js REC.mcap RUN_DIR RECORDER_LOG");
  const bytes = new Uint8Array(fs.readFileSync(recFile));
  const reader = await openIndexed(bytes);
  const byTopic = await readAll(reader);
  const report = recorderReport(recLog);
  checkSummary(reader, bytes, byTopic, report);
  checkRun(byTopic, runDir, report);
  console.log("check_recording: all checks passed");
}

if (require.main === module)
  main().catch((e) => {
    console.error(`check_recording: FAILED: ${e.stack || e}`);
    process.exit(1);
  });
