// ros2_fastdds_reader: a plain Fast DDS 2.9 subscriber of ROS 2's sensor_msgs/msg/JointState,
// geometry_msgs/msg/WrenchStamped and crtk_msgs/msg/OperatingState, built only from Fast DDS
// and the C++ that `fastddsgen -typeros2` generated from the IDL of msg/
// (common/ros2_msgs.cmake): none of the project's transport code. It is what a Fast DDS user
// would write to read the boundary (docs/devices.md, "Checked by"): it joins a running
// deployment (teleop run --device both) and reads each --js-topic (JointState), --cf-topic
// (WrenchStamped) and --os-topic (OperatingState; all repeatable) until every topic's writers,
// once matched, are gone (the run ended), SIGINT or SIGTERM, or --timeout-ms passed. The 1 kHz
// topics with ROS 2's sensor-data QoS (best effort, KEEP_LAST 5), operating_state reliable and
// transient-local as the device writes it. Each sample a line on stdout
// (tests/js/device_log_match.js reads them):
//   js,<topic>,<stamp_ns>,<names
//   ;-joined>,<n_pos>,<n_vel>,<n_eff>,<position…>,<velocity…>,<effort…>
//   cf,<topic>,<stamp_ns>,<frame>,<fx>,<fy>,<fz>,<tx>,<ty>,<tz>
//   os,<topic>,<stamp_ns>,<state>,<is_homed>,<is_busy>
// doubles with 17 significant digits. The network configuration is the participant profile
// --profile-name of --profiles (the project's loopback profile in the tests). Exit 0 when
// every topic received at least --count samples, else 1.

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <string>
#include <thread>
#include <vector>

#include "crtk_msgs/msg/OperatingStatePubSubTypes.h"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

long long stamp(const builtin_interfaces::msg::Time& t) {
  return static_cast<long long>(t.sec()) * 1000000000LL + t.nanosec();
}

void print(const std::string& topic, const sensor_msgs::msg::JointState& m) {
  std::printf("js,%s,%lld,", topic.c_str(), stamp(m.header().stamp()));
  for (std::size_t i = 0; i < m.name().size(); ++i)
    std::printf("%s%s", i ? ";" : "", m.name()[i].c_str());
  std::printf(",%zu,%zu,%zu", m.position().size(), m.velocity().size(), m.effort().size());
  for (const auto* v : {&m.position(), &m.velocity(), &m.effort()})
    for (double x : *v) std::printf(",%.17g", x);
  std::printf("\n");
}

void print(const std::string& topic, const geometry_msgs::msg::WrenchStamped& m) {
  const auto& f = m.wrench().force();
  const auto& t = m.wrench().torque();
  std::printf("cf,%s,%lld,%s,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", topic.c_str(),
              stamp(m.header().stamp()), m.header().frame_id().c_str(), f.x(), f.y(), f.z(), t.x(),
              t.y(), t.z());
}

void print(const std::string& topic, const crtk_msgs::msg::OperatingState& m) {
  std::printf("os,%s,%lld,%s,%d,%d\n", topic.c_str(), stamp(m.header().stamp()), m.state().c_str(),
              m.is_homed() ? 1 : 0, m.is_busy() ? 1 : 0);
}

const char* arg(int argc, char** argv, const char* name, const char* fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == name) return argv[i + 1];
  return fallback;
}

std::vector<std::string> args(int argc, char** argv, const char* name) {
  std::vector<std::string> v;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == name) v.emplace_back(argv[i + 1]);
  return v;
}

volatile std::sig_atomic_t g_stop = 0;
void on_stop(int) { g_stop = 1; }

enum class Kind { kJoints, kWrench, kOperatingState };

// One topic's reader and what it took.
struct Read {
  std::string topic;
  Kind kind = Kind::kJoints;
  fdds::DataReader* reader = nullptr;
  int n = 0;
  bool was_matched = false;
};

// Prints every sample that arrived on r.
template <class Msg>
void take_all(Read& r) {
  Msg m;
  fdds::SampleInfo info;
  while (r.reader->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    print(r.topic, m);
    ++r.n;
  }
}

void take(Read& r) {
  switch (r.kind) {
    case Kind::kJoints:
      return take_all<sensor_msgs::msg::JointState>(r);
    case Kind::kWrench:
      return take_all<geometry_msgs::msg::WrenchStamped>(r);
    case Kind::kOperatingState:
      return take_all<crtk_msgs::msg::OperatingState>(r);
  }
}

// True once the topic's writers matched and are all gone again.
bool ended(Read& r) {
  fdds::SubscriptionMatchedStatus st;
  r.reader->get_subscription_matched_status(st);
  if (st.current_count > 0) r.was_matched = true;
  return r.was_matched && st.current_count == 0;
}

fdds::DataReaderQos qos_of(Kind k) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  if (k == Kind::kOperatingState) {  // as the device writes it (docs/devices.md, "QoS")
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().depth = 10;
  } else {  // ROS 2's sensor-data profile
    q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().depth = 5;
  }
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  const int domain = std::atoi(arg(argc, argv, "--domain", "0"));
  const int count = std::atoi(arg(argc, argv, "--count", "1"));
  const int timeout_ms = std::atoi(arg(argc, argv, "--timeout-ms", "20000"));
  const char* profiles = arg(argc, argv, "--profiles", "");
  const char* profile_name = arg(argc, argv, "--profile-name", "teleop");
  std::vector<Read> reads;
  for (const auto& [option, kind] :
       {std::pair{"--js-topic", Kind::kJoints}, std::pair{"--cf-topic", Kind::kWrench},
        std::pair{"--os-topic", Kind::kOperatingState}})
    for (const std::string& t : args(argc, argv, option)) reads.push_back({t, kind});
  if (reads.empty() || *profiles == '\0') {
    std::fprintf(stderr,
                 "usage: ros2_fastdds_reader --domain D [--js-topic T]... [--cf-topic T]... "
                 "[--os-topic T]... --profiles FILE [--profile-name N] [--count N] "
                 "[--timeout-ms MS]\n");
    return 2;
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profiles) != ReturnCode_t::RETCODE_OK) return 2;
  fdds::DomainParticipant* p = factory->create_participant_with_profile(domain, profile_name);
  if (p == nullptr) return 2;
  fdds::TypeSupport types[] = {fdds::TypeSupport(new sensor_msgs::msg::JointStatePubSubType()),
                               fdds::TypeSupport(new geometry_msgs::msg::WrenchStampedPubSubType()),
                               fdds::TypeSupport(new crtk_msgs::msg::OperatingStatePubSubType())};
  for (fdds::TypeSupport& t : types) {
    t.register_type(p);
    std::fprintf(stderr, "ros2_fastdds_reader: type %s\n", t.get_type_name().c_str());
  }
  fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  for (Read& r : reads) {
    fdds::Topic* topic = p->create_topic(r.topic, types[static_cast<int>(r.kind)].get_type_name(),
                                         fdds::TOPIC_QOS_DEFAULT);
    r.reader = topic == nullptr ? nullptr : sub->create_datareader(topic, qos_of(r.kind));
    if (r.reader == nullptr) return 2;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  for (bool all_ended = false;
       !all_ended && g_stop == 0 && std::chrono::steady_clock::now() < deadline;) {
    all_ended = true;
    for (Read& r : reads) {
      take(r);
      all_ended = ended(r) && all_ended;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  for (Read& r : reads) take(r);
  std::fflush(stdout);
  bool enough = true;
  for (const Read& r : reads) {
    std::fprintf(stderr, "ros2_fastdds_reader: %s: %d samples\n", r.topic.c_str(), r.n);
    enough = enough && r.n >= count;
  }
  p->delete_contained_entities();
  factory->delete_participant(p);
  return enough ? 0 : 1;
}
