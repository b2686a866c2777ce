// The samples a client read off the device boundary of a run, matched against what the devices
// logged (issue 24; docs/devices.md, "Checked by"). A sample is matched by its header.stamp to
// the row of its tick in <side>-device.csv: the device stamps a measured state with the
// realtime clock right after it woke for tick k, so the stamp is start_at_ns + t_k + the row's
// wake_late_us (and the few µs of measuring); the row whose implied stamp is nearest, within
// half a tick, is the sample's. Its values must then equal the row's to the CSV's printed
// precision (10 significant digits, sim::append_number): |wire − csv| ≤ 5e-10·max(|wire|, |csv|).
//   measured_js:     position = q_i, velocity = dq_i of the row; effort = tau_i of the row before
//                    (the effort applied up to t_k; the row logs the one applied from t_k);
//   measured_cf:     |force| = |fe_meas| of the row (the force along the line of action),
//                    torque 0;
//   servo_jf:        echoes the stamp of the state it was computed from (row k); its effort is
//                    the command the device took at a later tick: cmd_i of one of rows k+1..k+3
//                    (none for the last row's: the device has ended), or, when it came late and
//                    was taken in one tick with a later one, which the device kept (the
//                    newest), the command of a state k' in k+1..k+3 is in rows k'+1..k'+3
//                    (counted: superseded);
//   operating_state: stamped in the tick after its row was logged: the row's state (0 DISABLED,
//                    1 ENABLED, 2 PAUSED, 3 FAULT); DISABLED also once the last row is done
//                    (the run's end);
//   joint_states:    the endpoint's, stamped start_at_ns + k·h + its phase: position and
//                    velocity the newest measured state it had, one of the device's rows
//                    k−3..k+3 (a late endpoint tick takes a state the device published after
//                    t_k + phase).
"use strict";
const fs = require("fs");
const path = require("path");

const kRelTol = 5e-10;
const kStates = ["DISABLED", "ENABLED", "PAUSED", "FAULT"];

function close(a, b) {
  return Math.abs(a - b) <= kRelTol * Math.max(Math.abs(a), Math.abs(b));
}

// One side's device log: its rows, the column index, the period and the start.
function loadDevice(runDir, side) {
  const summary = JSON.parse(fs.readFileSync(path.join(runDir, `${side}-device.json`), "utf8"));
  const scenario = JSON.parse(fs.readFileSync(path.join(runDir, "scenario.json"), "utf8"));
  const lines = fs.readFileSync(path.join(runDir, `${side}-device.csv`), "utf8").trim().split("\n");
  const names = lines[0].split(",");
  const col = (n) => {
    const i = names.indexOf(n);
    if (i < 0) throw new Error(`${side}-device.csv has no column ${n}`);
    return i;
  };
  const s = side === "leader" ? "l" : "f";
  const dof = names.filter((n) => n.startsWith(`q${s}_`)).length;
  const group = (g) => Array.from({ length: dof }, (_, i) => col(`${g}_${i + 1}`));
  return {
    side,
    dof,
    h: Number(scenario.control_period),
    t0: BigInt(summary.start_at_ns),
    rows: lines.slice(1).map((l) => l.split(",").map(Number)),
    t: col("t"),
    late: col("wake_late_us"),
    state: col("state"),
    q: group(`q${s}`),
    dq: group(`dq${s}`),
    tau: group(`tau${s}`),
    cmd: group("cmd"),
    commands: new Map(),
    fe: side === "follower" ? col("fe_meas") : -1,
  };
}

// Seconds since the run's origin of a stamp (BigInt ns), and the index of the row of tick
// floor(that / h) (rows start at the first tick).
function tickOf(dev, stamp) {
  const since = Number(stamp - dev.t0) * 1e-9;
  const first = dev.rows.length ? dev.rows[0][dev.t] : 0;
  return { since, k: Math.floor((since - first) / dev.h + 1e-6) };
}

// The row of the tick whose state carried `stamp`, or -1.
function rowOf(dev, stamp) {
  const { since, k } = tickOf(dev, stamp);
  let best = -1, bestErr = Infinity;
  for (let r = Math.max(0, k - 5); r <= Math.min(dev.rows.length - 1, k); ++r) {
    const row = dev.rows[r];
    const err = Math.abs(since - (row[dev.t] + row[dev.late] * 1e-6));
    if (err < bestErr) [best, bestErr] = [r, err];
  }
  return bestErr < 0.5 * dev.h ? best : -1;
}

function sameVector(got, row, cols) {
  return got.length === cols.length && got.every((v, i) => close(v, row[cols[i]]));
}

function anyRow(dev, from, to, ok) {
  for (let r = Math.max(0, from); r <= Math.min(to, dev.rows.length - 1); ++r)
    if (ok(dev.rows[r])) return true;
  return false;
}

function jointStatesMismatch(dev, s) {
  const { k } = tickOf(dev, s.stamp);
  if (s.names.length !== dev.dof) return `${s.names.length} joint names, ${dev.dof} joints`;
  const ok = (row) => sameVector(s.position, row, dev.q) && sameVector(s.velocity, row, dev.dq);
  return anyRow(dev, k - 3, k + 3, ok) ? "" : `tick ${k}: ${s.position} in none of rows k-3..k+3`;
}

// "" when the sample (a parsed record, see parseLine) matches the log, else what differs.
// Counts what has no row to compare with in stats: a measured_js of the first row (no effort
// before it), a command on the last row's state (no row after it), the final DISABLED.
function mismatch(dev, s, stats) {
  if (s.leaf === "joint_states") return jointStatesMismatch(dev, s);
  const r = rowOf(dev, s.stamp);
  const last = dev.rows[dev.rows.length - 1];
  // The run's end: DISABLED published after the last tick (within it or after).
  if (s.leaf === "operating_state" && s.state === "DISABLED" &&
      (r === dev.rows.length - 1 || (r < 0 && tickOf(dev, s.stamp).since > last[dev.t]))) {
    stats.end += 1;
    return "";
  }
  if (r < 0) return `stamp ${s.stamp}: no tick of ${dev.side}-device.csv within half a tick`;
  const row = dev.rows[r];
  const at = `t = ${row[dev.t]}`;
  if (s.leaf === "measured_js") {
    if (s.names.length !== dev.dof) return `${at}: ${s.names.length} joint names, ${dev.dof} joints`;
    if (!sameVector(s.position, row, dev.q)) return `${at}: position ${s.position}`;
    if (!sameVector(s.velocity, row, dev.dq)) return `${at}: velocity ${s.velocity}`;
    if (r === 0) stats.first += 1;
    else if (!sameVector(s.effort, dev.rows[r - 1], dev.tau)) return `${at}: effort ${s.effort}`;
    return "";
  }
  if (s.leaf === "measured_cf") {
    const norm = Math.hypot(...s.force);
    if (!close(norm, Math.abs(row[dev.fe]))) return `${at}: |force| ${norm}, fe_meas ${row[dev.fe]}`;
    if (!s.torque.every((v) => v === 0)) return `${at}: torque ${s.torque}`;
    return "";
  }
  if (s.leaf === "operating_state")
    return kStates[row[dev.state]] === s.state ? "" : `${at}: ${s.state}, logged ${row[dev.state]}`;
  // servo_jf: a command computed from the last tick's state comes after the device's end.
  if (r === dev.rows.length - 1) {
    stats.last += 1;
    return "";
  }
  const applied = (effort, from) => anyRow(dev, from, from + 2, (x) => sameVector(effort, x, dev.cmd));
  if (applied(s.effort, r + 1)) return "";
  // Taken in one tick with a later state's command, which the device kept (the newest).
  for (let later = r + 1; later <= r + 3; ++later) {
    const c = dev.commands.get(later);
    if (c && applied(c, later + 1)) {
      stats.superseded += 1;
      return "";
    }
  }
  return `${at}: command ${s.effort} in none of the device's cmd columns of the next 3 ticks`;
}

// The commands (servo_jf efforts) by the row of the state they echo, for mismatch.
function indexCommands(devices, samples) {
  for (const s of samples) {
    if (s.leaf !== "servo_jf" || !devices[s.side]) continue;
    const dev = devices[s.side];
    dev.commands.set(rowOf(dev, s.stamp), s.effort);
  }
}

// A line as ros2_fastdds_reader prints a sample (tests/support/ros2_fastdds_reader.cpp):
//   js,<topic>,<stamp_ns>,<names ;-joined>,<n_pos>,<n_vel>,<n_eff>,<values…>
//   cf,<topic>,<stamp_ns>,<frame>,<fx>,<fy>,<fz>,<tx>,<ty>,<tz>
//   os,<topic>,<stamp_ns>,<state>,<is_homed>,<is_busy>
function parseLine(line) {
  const f = line.split(",");
  const [kind, topic, stamp, label] = f;
  const leaf = topic.slice(topic.lastIndexOf("/") + 1);
  const side = topic.includes("/leader/") ? "leader" : "follower";
  const s = { topic, leaf, side, stamp: BigInt(stamp) };
  if (kind === "os") return { ...s, state: label };
  const nums = f.slice(kind === "js" ? 7 : 4).map(Number);
  if (kind === "cf") return { ...s, frame: label, force: nums.slice(0, 3), torque: nums.slice(3) };
  const [np, nv] = [Number(f[4]), Number(f[5])];
  return {
    ...s,
    names: label ? label.split(";") : [],
    position: nums.slice(0, np),
    velocity: nums.slice(np, np + nv),
    effort: nums.slice(np + nv),
  };
}

// The fewest distinct samples (by stamp) a client must have of a topic: 90 % of the device's
// ticks for the 1 kHz topics, of its ticks / 10 for joint_states (100 Hz), and 10 operating
// states (10 Hz and on change).
function fewest(dev, leaf) {
  if (leaf === "operating_state") return 10;
  return Math.floor(0.9 * (leaf === "joint_states" ? dev.rows.length / 10 : dev.rows.length));
}

// The samples matched against the logs of runDir: per topic the samples, the distinct stamps
// and the fewest expected; throws with the first mismatch.
function matchAll(runDir, samples) {
  const devices = {};
  for (const side of new Set(samples.map((s) => s.side))) devices[side] = loadDevice(runDir, side);
  indexCommands(devices, samples);
  const topics = {};
  const stats = { first: 0, last: 0, end: 0, superseded: 0 };
  for (const s of samples) {
    const dev = devices[s.side];
    const why = mismatch(dev, s, stats);
    if (why) throw new Error(`${s.topic}: ${why}`);
    const t = (topics[s.topic] ??= { samples: 0, stamps: new Set(), fewest: fewest(dev, s.leaf) });
    t.samples += 1;
    t.stamps.add(s.stamp);
  }
  return { topics, stats };
}

module.exports = { matchAll, parseLine, kRelTol };
