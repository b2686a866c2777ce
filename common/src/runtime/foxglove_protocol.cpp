#include "teleop/runtime/foxglove_protocol.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

namespace teleop::runtime {

using nlohmann::json;

std::string server_info_json(const std::string& name, const std::string& session_id) {
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", json::array()},
              {"sessionId", session_id}}
      .dump();
}

std::string advertise_json(const std::vector<FoxgloveChannel>& channels) {
  json list = json::array();
  for (const FoxgloveChannel& c : channels)
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", "cdr"},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", "ros2msg"}});
  return json{{"op", "advertise"}, {"channels", std::move(list)}}.dump();
}

std::string status_json(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

namespace {

bool is_u32(const json& v) {
  return v.is_number_unsigned() &&
         v.get<std::uint64_t>() <= std::numeric_limits<std::uint32_t>::max();
}

ClientRequest invalid(std::string why) {
  ClientRequest r;
  r.error = std::move(why);
  return r;
}

ClientRequest parse_subscribe(const json& m) {
  const auto it = m.find("subscriptions");
  if (it == m.end() || !it->is_array())
    return invalid("subscribe: expected \"subscriptions\": [{\"id\": N, \"channelId\": N}, ...]");
  ClientRequest r;
  r.kind = ClientRequest::Kind::kSubscribe;
  for (const json& s : *it) {
    if (!s.is_object() || !is_u32(s.value("id", json())) || !is_u32(s.value("channelId", json())))
      return invalid("subscribe: each subscription needs \"id\" and \"channelId\" (uint32)");
    r.subscribe.emplace_back(s["id"].get<std::uint32_t>(), s["channelId"].get<std::uint32_t>());
  }
  return r;
}

ClientRequest parse_unsubscribe(const json& m) {
  const auto it = m.find("subscriptionIds");
  if (it == m.end() || !it->is_array())
    return invalid("unsubscribe: expected \"subscriptionIds\": [N, ...]");
  ClientRequest r;
  r.kind = ClientRequest::Kind::kUnsubscribe;
  for (const json& id : *it) {
    if (!is_u32(id)) return invalid("unsubscribe: subscription ids are uint32");
    r.unsubscribe.push_back(id.get<std::uint32_t>());
  }
  return r;
}

}  // namespace

ClientRequest parse_client_request(std::string_view text) {
  const json m = json::parse(text.begin(), text.end(), nullptr, false);
  if (m.is_discarded() || !m.is_object()) return invalid("not a JSON object");
  const auto op = m.find("op");
  if (op == m.end() || !op->is_string()) return invalid("no \"op\" string");
  const std::string& name = op->get_ref<const std::string&>();
  if (name == "subscribe") return parse_subscribe(m);
  if (name == "unsubscribe") return parse_unsubscribe(m);
  return invalid("op \"" + name + "\" is not supported (this server only streams: subscribe, " +
                 "unsubscribe)");
}

void message_data_frame(std::uint32_t subscription, std::uint64_t receive_time_ns,
                        const std::uint8_t* payload, std::size_t size, std::string& out) {
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the frame copies host-order values");
  out.resize(1 + 4 + 8 + size);
  out[0] = 0x01;
  std::memcpy(&out[1], &subscription, 4);
  std::memcpy(&out[5], &receive_time_ns, 8);
  if (size > 0) std::memcpy(&out[13], payload, size);
}

Decimator::Decimator(double rate_hz)
    : period_ns_(rate_hz > 0 ? static_cast<std::int64_t>(1e9 / rate_hz) : 0) {}

bool Decimator::admit(std::uint64_t source, std::int64_t t_ns) {
  if (period_ns_ == 0) return true;
  auto it =
      std::find_if(due_.begin(), due_.end(), [&](const auto& d) { return d.first == source; });
  if (it == due_.end()) {
    if (due_.size() < kMaxSources) {
      due_.emplace_back(source, t_ns + period_ns_);
      return true;
    }
    it = due_.end() - 1;  // the overflow slot
  }
  // A bucket of two (GCRA): the theoretical time of the next send moves one period per sent
  // sample, and a sample may go up to a period early, so that samples the transport delivers
  // in bunches (a loaded machine, the channel's releases) keep the average at rate_hz; after a
  // lull at most two go out back to back.
  std::int64_t& tat = it->second;
  if (tat - t_ns > 3 * period_ns_) tat = t_ns;  // the clock stepped back: start over
  if (t_ns < tat - period_ns_) return false;
  tat = std::max(tat, t_ns) + period_ns_;
  return true;
}

}  // namespace teleop::runtime
