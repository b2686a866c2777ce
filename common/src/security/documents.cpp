// Governance and permissions documents: writing them (docs/security.md, "Governance",
// "Permissions of each program") and reading them back as the access control plugin does.
#include "documents.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <set>
#include <sstream>

#include "teleop/transport/transport.hpp"
#include "xml_tree.hpp"

namespace teleop::security {
namespace detail {

std::string xml_time(std::int64_t unix_s) {
  const auto t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool parse_xml_time(const std::string& t, std::int64_t& unix_s) {
  std::tm tm{};
  int consumed = 0;
  if (std::sscanf(t.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &consumed) != 6 ||
      consumed != 19)
    return false;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  std::int64_t s = static_cast<std::int64_t>(timegm(&tm));
  std::string rest = t.substr(19);
  if (!rest.empty() && rest[0] == '.') {  // fractional seconds: ignored
    std::size_t i = 1;
    while (i < rest.size() && std::isdigit(static_cast<unsigned char>(rest[i]))) ++i;
    rest = rest.substr(i);
  }
  if (rest.empty() || rest == "Z") {
    unix_s = s;
    return true;
  }
  int hh = 0, mm = 0;
  if ((rest[0] == '+' || rest[0] == '-') &&
      std::sscanf(rest.c_str() + 1, "%2d:%2d", &hh, &mm) == 2 && rest.size() == 6) {
    const std::int64_t off = (hh * 60 + mm) * 60;
    unix_s = rest[0] == '+' ? s - off : s + off;
    return true;
  }
  return false;
}

namespace {

std::string escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string domains_xml(int lo, int hi, const char* indent) {
  std::ostringstream o;
  o << indent << "<domains>\n"
    << indent << "  <id_range><min>" << lo << "</min><max>" << hi << "</max></id_range>\n"
    << indent << "</domains>\n";
  return o.str();
}

bool has_pattern(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }
bool matches(const std::string& pattern, const std::string& name) {
  return fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
}

// <domains>: <id>N</id> and <id_range><min>A</min><max>B</max></id_range> (max optional).
bool domain_in(const XmlElement* domains, int domain) {
  if (domains == nullptr) return false;
  if (domain < 0) return !domains->children.empty();
  for (const auto& c : domains->children) {
    try {
      if (c->name == "id" && std::stoi(c->text) == domain) return true;
      if (c->name == "id_range") {
        const std::string lo = c->child_text("min"), hi = c->child_text("max");
        if (!lo.empty() && std::stoi(lo) <= domain && (hi.empty() || domain <= std::stoi(hi)))
          return true;
      }
    } catch (const std::exception&) {
      // A malformed number covers nothing.
    }
  }
  return false;
}

struct Criteria {
  Access access;
  std::vector<std::string> topics, partitions;  // partitions empty: the default one only
};
struct Rule {
  bool allow = true;
  const XmlElement* domains = nullptr;
  std::vector<Criteria> criteria;
};

std::vector<Criteria> criteria_of(const XmlElement& rule) {
  std::vector<Criteria> v;
  for (const auto& c : rule.children) {
    if (c->name != "publish" && c->name != "subscribe") continue;
    Criteria k;
    k.access = c->name == "publish" ? Access::kPublish : Access::kSubscribe;
    if (const XmlElement* t = c->first("topics"))
      for (const XmlElement* x : t->all("topic")) k.topics.push_back(x->text);
    if (const XmlElement* p = c->first("partitions"))
      for (const XmlElement* x : p->all("partition")) k.partitions.push_back(x->text);
    if (k.partitions.empty()) k.partitions.push_back("");
    v.push_back(std::move(k));
  }
  return v;
}

bool covers(const Criteria& k, const TopicAccess& a) {
  if (k.access != a.access) return false;
  const bool topic = std::any_of(k.topics.begin(), k.topics.end(),
                                 [&](const std::string& t) { return matches(t, a.topic); });
  const bool part = std::any_of(k.partitions.begin(), k.partitions.end(),
                                [&](const std::string& p) { return matches(p, a.partition); });
  return topic && part;
}

}  // namespace

std::string permissions_problem(const std::string& xml, const std::string& subject,
                                const std::vector<TopicAccess>& needed, int domain, bool exact,
                                std::int64_t now_s, std::int64_t* not_after) {
  std::unique_ptr<XmlElement> root;
  try {
    root = parse_xml(xml);
  } catch (const std::exception& e) {
    return std::string("the signed permissions document is not well-formed: ") + e.what();
  }
  const XmlElement* perms = root->name == "dds" ? root->first("permissions") : nullptr;
  if (perms == nullptr) return "not a permissions document (no <dds><permissions>)";
  const XmlElement* grant = nullptr;
  for (const XmlElement* g : perms->all("grant"))
    if (g->child_text("subject_name") == subject) grant = g;
  if (grant == nullptr)
    return "no <grant> for the certificate's subject " + subject +
           " (permissions issued for another identity)";
  const XmlElement* validity = grant->first("validity");
  std::int64_t nb = 0, na = 0;
  if (validity == nullptr || !parse_xml_time(validity->child_text("not_before"), nb) ||
      !parse_xml_time(validity->child_text("not_after"), na))
    return "the grant's <validity> is missing or malformed";
  if (not_after != nullptr) *not_after = na;
  if (now_s < nb) return "the permissions are not valid yet (not before " + xml_time(nb) + ")";
  if (now_s >= na) return "the permissions have expired (not after " + xml_time(na) + ")";

  std::vector<Rule> rules;
  for (const auto& c : grant->children) {
    if (c->name != "allow_rule" && c->name != "deny_rule") continue;
    Rule r;
    r.allow = c->name == "allow_rule";
    r.domains = c->first("domains");
    r.criteria = criteria_of(*c);
    rules.push_back(std::move(r));
  }
  const bool default_allow = grant->child_text("default") == "ALLOW";
  if (exact && default_allow)
    return "the grant's <default> is ALLOW: everything not denied is allowed";
  if (!std::any_of(rules.begin(), rules.end(),
                   [&](const Rule& r) { return r.allow && domain_in(r.domains, domain); }))
    return domain >= 0 ? "no allow rule covers domain " + std::to_string(domain)
                       : std::string("no allow rule with a domain");
  // The first rule whose criteria match decides, else the default (as the plugin evaluates).
  for (const TopicAccess& a : needed) {
    bool allowed = default_allow;
    for (const Rule& r : rules) {
      if (!domain_in(r.domains, domain)) continue;
      const bool hit = std::any_of(r.criteria.begin(), r.criteria.end(),
                                   [&](const Criteria& k) { return covers(k, a); });
      if (hit) {
        allowed = r.allow;
        break;
      }
    }
    if (!allowed) return "does not grant what the program needs: " + a.describe();
  }
  if (exact) {
    const std::set<TopicAccess> want(needed.begin(), needed.end());
    for (const Rule& r : rules) {
      if (!r.allow) continue;
      for (const Criteria& k : r.criteria)
        for (const std::string& t : k.topics)
          for (const std::string& p : k.partitions) {
            if (has_pattern(t) || has_pattern(p))
              return "grants a pattern (topic '" + t + "', partition '" + p +
                     "'): more than the program needs";
            const TopicAccess a{k.access, t, p};
            if (want.count(a) == 0) return "grants more than the program needs: " + a.describe();
          }
    }
  }
  return "";
}

std::string governance_problem(const std::string& xml, int domain, bool policy) {
  std::unique_ptr<XmlElement> root;
  try {
    root = parse_xml(xml);
  } catch (const std::exception& e) {
    return std::string("the signed governance document is not well-formed: ") + e.what();
  }
  const XmlElement* rules = root->name == "dds" ? root->first("domain_access_rules") : nullptr;
  if (rules == nullptr) return "not a governance document (no <dds><domain_access_rules>)";
  const XmlElement* rule = nullptr;
  for (const XmlElement* r : rules->all("domain_rule"))
    if (rule == nullptr && domain_in(r->first("domains"), domain)) rule = r;
  if (rule == nullptr)
    return domain >= 0 ? "no <domain_rule> covers domain " + std::to_string(domain)
                       : std::string("no <domain_rule> with a domain");
  if (!policy) return "";
  const auto want = [&](const char* field, std::initializer_list<const char*> ok) -> std::string {
    const std::string v = rule->child_text(field);
    for (const char* o : ok)
      if (v == o) return "";
    return std::string("<") + field + "> is '" + v + "', the policy of docs/security.md is " +
           *ok.begin();
  };
  for (const std::string& p :
       {want("allow_unauthenticated_participants", {"false"}),
        want("enable_join_access_control", {"true"}),
        want("discovery_protection_kind", {"ENCRYPT", "ENCRYPT_WITH_ORIGIN_AUTHENTICATION"}),
        want("liveliness_protection_kind", {"ENCRYPT", "ENCRYPT_WITH_ORIGIN_AUTHENTICATION"}),
        want("rtps_protection_kind", {"SIGN", "SIGN_WITH_ORIGIN_AUTHENTICATION", "ENCRYPT",
                                      "ENCRYPT_WITH_ORIGIN_AUTHENTICATION"})})
    if (!p.empty()) return p;
  const XmlElement* topics = rule->first("topic_access_rules");
  if (topics == nullptr) return "no <topic_access_rules>";
  // The rule that applies to a topic is the first whose expression matches it.
  for (const char* topic : {transport::kLeaderStateTopic, transport::kFollowerStateTopic,
                            transport::kLeaderDelayedTopic, transport::kFollowerDelayedTopic}) {
    const XmlElement* tr = nullptr;
    for (const XmlElement* r : topics->all("topic_rule"))
      if (tr == nullptr && matches(r->child_text("topic_expression"), topic)) tr = r;
    if (tr == nullptr) return std::string("no <topic_rule> for ") + topic;
    if (tr->child_text("data_protection_kind") != "ENCRYPT")
      return std::string("<data_protection_kind> of ") + topic + " is '" +
             tr->child_text("data_protection_kind") + "', the policy is ENCRYPT";
    for (const char* f : {"enable_read_access_control", "enable_write_access_control",
                          "enable_discovery_protection", "enable_liveliness_protection"})
      if (tr->child_text(f) != "true")
        return std::string("<") + f + "> of " + topic + " is not true";
  }
  return "";
}

}  // namespace detail

namespace {
const char* kind(DataProtection d) { return d == DataProtection::kSign ? "SIGN" : "ENCRYPT"; }
}  // namespace

// The policy of docs/security.md, "Governance", for every domain of the deployment.
std::string governance_xml(DataProtection data, int domain_min, int domain_max) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<!-- teleop governance, written by `teleop pki init` (docs/security.md, \"Governance\") "
       "-->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
    << detail::domains_xml(domain_min, domain_max, "      ")
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
       "      <topic_access_rules>\n"
       "        <topic_rule>\n"
       "          <topic_expression>*</topic_expression>\n"
       "          <enable_discovery_protection>true</enable_discovery_protection>\n"
       "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
       "          <enable_read_access_control>true</enable_read_access_control>\n"
       "          <enable_write_access_control>true</enable_write_access_control>\n"
       "          <metadata_protection_kind>SIGN</metadata_protection_kind>\n"
       "          <data_protection_kind>"
    << kind(data)
    << "</data_protection_kind>\n"
       "        </topic_rule>\n"
       "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return o.str();
}

// One <publish> or <subscribe> per topic and partition: the grant lists exactly what the
// program uses, so `teleop pki check` can compare it entry by entry.
std::string permissions_xml(const std::string& identity, const std::vector<TopicAccess>& access,
                            std::int64_t not_before_s, std::int64_t not_after_s, int domain_min,
                            int domain_max) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<!-- permissions of "
    << identity
    << ", written by `teleop pki init` (docs/security.md, \"Permissions of each program\") -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n"
       "    <grant name=\""
    << detail::escape(identity) << "\">\n"
    << "      <subject_name>" << detail::escape(subject_of(identity)) << "</subject_name>\n"
    << "      <validity>\n"
    << "        <not_before>" << detail::xml_time(not_before_s) << "</not_before>\n"
    << "        <not_after>" << detail::xml_time(not_after_s) << "</not_after>\n"
    << "      </validity>\n"
    << "      <allow_rule>\n"
    << detail::domains_xml(domain_min, domain_max, "        ");
  for (const TopicAccess& a : access) {
    const char* tag = a.access == Access::kPublish ? "publish" : "subscribe";
    o << "        <" << tag << ">\n"
      << "          <topics><topic>" << detail::escape(a.topic) << "</topic></topics>\n"
      << "          <partitions><partition>" << detail::escape(a.partition)
      << "</partition></partitions>\n"
      << "        </" << tag << ">\n";
  }
  o << "      </allow_rule>\n"
       "      <default>DENY</default>\n"
       "    </grant>\n"
       "  </permissions>\n"
       "</dds>\n";
  return o.str();
}

}  // namespace teleop::security
