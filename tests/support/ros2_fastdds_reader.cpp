// ros2_fastdds_reader: a plain Fast DDS 2.9 subscriber of ROS 2's sensor_msgs/msg/JointState
// and geometry_msgs/msg/WrenchStamped, built only from Fast DDS and the C++ that
// `fastddsgen -typeros2` generated from the IDL of msg/ (common/ros2_msgs.cmake): none of the
// project's transport code. It is what a Fast DDS user would write to read the boundary
// (docs/devices.md, "Checked by"). It reads --js-topic and --cf-topic with the sensor-data
// QoS (best effort) until --count samples of each arrived or --timeout-ms passed, printing
// each as device_probe prints what it wrote:
//   js,<stamp_ns>,<names ;-joined>,<p0>,...   cf,<stamp_ns>,<frame>,<fx>,...
// The network configuration is the participant profile --profile-name of --profiles (the
// project's loopback profile in the tests). Exit 0 when both counts were reached, else 1.

#include <chrono>
#include <cstdio>
#include <cstdlib>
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

#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

long long stamp(const builtin_interfaces::msg::Time& t) {
  return static_cast<long long>(t.sec()) * 1000000000LL + t.nanosec();
}

void print(const sensor_msgs::msg::JointState& m) {
  std::printf("js,%lld,", stamp(m.header().stamp()));
  for (std::size_t i = 0; i < m.name().size(); ++i)
    std::printf("%s%s", i ? ";" : "", m.name()[i].c_str());
  for (const auto* v : {&m.position(), &m.velocity(), &m.effort()})
    for (double x : *v) std::printf(",%.17g", x);
  std::printf("\n");
}

void print(const geometry_msgs::msg::WrenchStamped& m) {
  const auto& f = m.wrench().force();
  const auto& t = m.wrench().torque();
  std::printf("cf,%lld,%s,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", stamp(m.header().stamp()),
              m.header().frame_id().c_str(), f.x(), f.y(), f.z(), t.x(), t.y(), t.z());
}

const char* arg(int argc, char** argv, const char* name, const char* fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == name) return argv[i + 1];
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const int domain = std::atoi(arg(argc, argv, "--domain", "0"));
  const int count = std::atoi(arg(argc, argv, "--count", "100"));
  const int timeout_ms = std::atoi(arg(argc, argv, "--timeout-ms", "20000"));
  const std::string js_topic = arg(argc, argv, "--js-topic", "");
  const std::string cf_topic = arg(argc, argv, "--cf-topic", "");
  const char* profiles = arg(argc, argv, "--profiles", "");
  const char* profile_name = arg(argc, argv, "--profile-name", "teleop");
  if (js_topic.empty() || cf_topic.empty() || *profiles == '\0') {
    std::fprintf(stderr,
                 "usage: ros2_fastdds_reader --domain D --js-topic T --cf-topic T "
                 "--profiles FILE [--profile-name N] [--count N] [--timeout-ms MS]\n");
    return 2;
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profiles) != ReturnCode_t::RETCODE_OK) return 2;
  fdds::DomainParticipant* p = factory->create_participant_with_profile(domain, profile_name);
  if (p == nullptr) return 2;
  fdds::TypeSupport js_type(new sensor_msgs::msg::JointStatePubSubType());
  fdds::TypeSupport cf_type(new geometry_msgs::msg::WrenchStampedPubSubType());
  js_type.register_type(p);
  cf_type.register_type(p);
  std::fprintf(stderr, "ros2_fastdds_reader: types %s, %s\n", js_type.get_type_name().c_str(),
               cf_type.get_type_name().c_str());
  fdds::Topic* jt = p->create_topic(js_topic, js_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* ct = p->create_topic(cf_topic, cf_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;  // ROS 2's sensor-data profile
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 5;
  fdds::DataReader* jr = sub->create_datareader(jt, q);
  fdds::DataReader* cr = sub->create_datareader(ct, q);
  if (jr == nullptr || cr == nullptr) return 2;
  sensor_msgs::msg::JointState js;
  geometry_msgs::msg::WrenchStamped cf;
  fdds::SampleInfo info;
  int n_js = 0, n_cf = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while ((n_js < count || n_cf < count) && std::chrono::steady_clock::now() < deadline) {
    while (jr->take_next_sample(&js, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && n_js < count) {
        print(js);
        ++n_js;
      }
    while (cr->take_next_sample(&cf, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && n_cf < count) {
        print(cf);
        ++n_cf;
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::fflush(stdout);
  std::fprintf(stderr, "ros2_fastdds_reader: %d JointState, %d WrenchStamped\n", n_js, n_cf);
  p->delete_contained_entities();
  factory->delete_participant(p);
  return n_js >= count && n_cf >= count ? 0 : 1;
}
