# teleop_idl::ProcessStatus (idl/teleop.idl): every process at 10 Hz on teleop/status.
string<=16 role                # "leader", "follower", "channel", ...
uint32 pair
uint8 mode                     # as StateSample.mode
float64 run_time_s             # t = now - t0 of the sender (s)
float64 coupling               # 0 safe-hold, ramping to 1 on re-arm, 1 engaged
float64 measured_delay_s       # newest measured one-way delay of the remote data (s)
float64 tracking_error         # follower: |q_l^d - q_f|, leader: |q_l - q_f^d| (rad)
uint64 ticks
uint64 overruns
uint64 rejected
uint64 samples_received
uint64 safe_hold_entries
uint64 lost                    # endpoints: remote seq numbers never accepted (gaps)
uint8 fault                    # 0 none, 1 duplicate peer, 2 peer never heard
