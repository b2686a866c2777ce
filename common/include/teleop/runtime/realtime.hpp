#pragma once

// Real-time set-up of a program (docs/runtime.md): the CPU list of --cpus and the process's
// affinity, SCHED_FIFO and locked memory for the loop's thread (enter_realtime, reported in
// <role>.json), and the promotion of DDS's receive threads. Called at start-up, never in
// the tick.

#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace teleop::runtime {

/// Parses a CPU list in the form taskset -c and the kernel's cpulist files use: "0",
/// "0-1", "0,2-3". Returns the CPU numbers, ascending, without repeats. Throws
/// InputError with the reason for anything else.
std::vector<int> parse_cpu_list(const std::string& text);

/// Restricts the calling thread to `cpus`, and with it every thread it creates from then
/// on: called in main before any other thread exists (pin_program_cpus does it for
/// --cpus), it pins the whole process, Cyclone DDS's threads included. Throws
/// std::system_error (EINVAL: none of the CPUs is online).
void set_cpu_affinity(const std::vector<int>& cpus);

/// What enter_realtime obtained: each program's <role>.json reports it as "realtime"
/// (realtime_json), so that a run in a container or on a machine without the rights says
/// whether its loop ran with SCHED_FIFO and locked memory.
struct RealtimeStatus {
  int requested_priority = 0;     // --rt-priority; 0 = real time not asked for
  bool sched_fifo = false;        // the loop's thread runs SCHED_FIFO requested_priority
  std::string sched_fifo_error;   // why not (strerror, or "not requested"); empty if obtained
  bool memory_locked = false;     // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  std::string memory_lock_error;  // why not; empty if locked
  std::int64_t memlock_limit_bytes = -1;  // RLIMIT_MEMLOCK (soft) when it was tried; -1 = unlimited
  int receive_threads_promoted = -1;      // DDS receive threads made SCHED_FIFO; -1 = not tried
};

/// Real-time habits for the calling thread (the 1 kHz loop, the channel's release thread):
/// 1 ns timer slack, and SCHED_FIFO at `priority` (1..99; 0 = keep the normal policy).
/// Call it from that thread after the helper threads were started, so they keep the
/// normal policy. Also locks the process's memory (mlockall) so no page fault stalls the
/// loop. Failures (no permission, RLIMIT_MEMLOCK too small without CAP_IPC_LOCK) are
/// reported on stderr (the SCHED_FIFO one even when quiet), the run goes on without, and
/// the returned status says what was obtained.
RealtimeStatus enter_realtime(const char* program, int priority, bool quiet);

/// The "realtime" object of <role>.json: {"requested_priority", "sched_fifo",
/// "sched_fifo_error", "memory_locked", "memory_lock_error", "memlock_limit_bytes",
/// "receive_threads_promoted"} (errors null when obtained, the limit null when unlimited).
nlohmann::json realtime_json(const RealtimeStatus& s);

/// The threads of this process whose name (/proc/self/task/<tid>/comm) is one of `names`
/// switch to SCHED_FIFO `priority`; returns how many did. For Cyclone DDS's receive
/// threads ("recv", "recvUC", "recvMC"), which deliver the samples and run the listeners:
/// with SCHED_OTHER they wait behind every real-time loop of the machine. priority ≤ 0:
/// nothing. A failure (no permission) is reported once on stderr unless quiet.
int promote_threads(const char* program, std::initializer_list<const char*> names, int priority,
                    bool quiet);
/// The SCHED_FIFO priority of Cyclone's receive threads (--rx-priority): rx_priority if
/// given (>= 0), else the loop's rt_priority. Equal by default because that measured best
/// with many pairs on 2 vCPUs: one above the loops, the receive threads (the channel's
/// relay every pair's samples) starved the loops at 10 pairs (and with only the endpoints'
/// above, the channel's starved at 4 and 10). With a
/// pair's three programs on one CPU (--cpus), one above gives the lowest latency: a sample
/// arriving during a tick then does not wait for the tick (docs/results.md).
inline int receive_priority(int rt_priority, int rx_priority) noexcept {
  return rx_priority >= 0 ? rx_priority : (rt_priority > 0 ? rt_priority : 0);
}

/// promote_threads for Cyclone DDS 0.10's receive threads; call it after the bus exists.
int promote_dds_receive_threads(const char* program, int priority, bool quiet);

}  // namespace teleop::runtime
