# teleop_idl::StateSample (idl/teleop.idl): one per control tick per side, on
# teleop/{leader,follower}/state and, relayed by teleop-channel, .../state/delayed.
uint32 pair            # teleoperation pair id (the DDS key)
uint16 wire_version    # this layout: 2 (transport::kWireVersion; docs/transport.md)
uint8 role             # 0 leader, 1 follower
uint64 session         # sender's random id, fixed for its lifetime (never 0)
int64 seq              # sender's tick counter, strictly increasing
int64 t_send_ns        # sender's CLOCK_REALTIME at publish (ns)
int64 echo_seq         # newest remote seq the sender had received
int64 echo_t_send_ns   # ... its t_send_ns (remote clock, ns)
int64 echo_hold_ns     # ... and how long the sender held it before this publish (ns)
uint8 mode             # 0 starting, 1 engaged, 2 safe-hold, 3 stopped
float64[<=32] q        # rad
float64[<=32] qd       # rad/s
float64[<=32] tau      # N m, applied torque
float64[<=6] force     # follower: measured contact force; leader: rendered (N)
float64[<=32] wave     # the sender's wave variable per joint (controller wave; zeros otherwise)
float64 energy         # J the sender's port put into the channel so far (tdpa; 0 otherwise)
