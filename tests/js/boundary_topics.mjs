// The device boundary's topics of pair 0 as `teleop view` advertises them (docs/view.md,
// "Device boundary"), shared by view_client.mjs and view_device_client.mjs.
// The device boundary's topics of pair 0 (advertised in every run; only joint_states carry
// messages without teleop-device).
export const BOUNDARY = {};
for (const side of ["leader", "follower"]) {
  const p = `/teleop/pair0/${side}/`;
  BOUNDARY[`${p}measured_js`] = ["sensor_msgs/msg/JointState"];
  if (side === "follower") BOUNDARY[`${p}measured_cf`] = ["geometry_msgs/msg/WrenchStamped"];
  BOUNDARY[`${p}servo_jf`] = ["sensor_msgs/msg/JointState"];
  BOUNDARY[`${p}operating_state`] = ["crtk_msgs/msg/OperatingState"];
  BOUNDARY[`${p}joint_states`] = ["sensor_msgs/msg/JointState"];
}
// A boundary message as it should decode: header.stamp, the arrays' values finite.
export function boundaryDecoded(topic, m) {
  const stamp = m.header && Number.isInteger(m.header.stamp.sec) && m.header.stamp.nanosec < 1e9;
  if (topic.endsWith("/measured_cf"))
    return stamp && [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z].every(Number.isFinite);
  if (topic.endsWith("/operating_state"))
    return stamp && ["DISABLED", "ENABLED", "PAUSED", "FAULT"].includes(m.state);
  const arrays = topic.endsWith("/servo_jf") ? [m.effort] : [m.position, m.velocity, m.effort];
  return stamp && arrays.every((a) => a.length > 0 && Array.from(a).every(Number.isFinite));
}
