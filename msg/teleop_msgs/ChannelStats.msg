# teleop_idl::ChannelStats (idl/teleop.idl): what teleop-channel did, per pair and
# direction, on teleop/channel/stats at 10 Hz.
uint32 pair
uint8 direction                # 0 forward (leader -> follower), 1 backward
uint64 received
uint64 forwarded
uint64 dropped
uint64 duplicated
uint64 upstream_lost           # seq numbers the senders used that never reached the channel
uint32 queue_depth             # samples waiting for release now
float64 applied_delay_s        # delay applied to the last released sample (s)
float64 release_error_p50_us   # release time error (actual - scheduled), microseconds
float64 release_error_p99_us
float64 release_error_max_us
