#include "teleop/model/urdf_check.hpp"

#include <tinyxml2.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "teleop/util/number_text.hpp"

namespace teleop::model {
namespace {

using tinyxml2::XMLElement;

std::string quoted(const std::string& kind, const std::string& name) {
  return kind + " \"" + name + "\"";
}

std::string line_of(const XMLElement& e) { return "line " + std::to_string(e.GetLineNum()); }

/// The document's links and joints by name, and each link's parent joint.
struct Tree {
  std::map<std::string, const XMLElement*> links;
  std::map<std::string, const XMLElement*> joints;
  std::map<std::string, std::string> parent_joint;  // child link → its joint
  std::map<std::string, std::string> parent_link;   // child link → the joint's parent link
};

/// The name="…" of a <link> or <joint>: present, non-empty, unique among its kind.
std::string element_name(const XMLElement& e, const std::map<std::string, const XMLElement*>& seen,
                         const std::string& file) {
  const char* n = e.Attribute("name");
  if (n == nullptr || *n == '\0')
    throw UrdfError(quoted("file", file),
                    std::string("a <") + e.Name() + "> without a name (" + line_of(e) + ")");
  const auto it = seen.find(n);
  if (it != seen.end())
    throw UrdfError(quoted(e.Name(), n), "defined twice (" + line_of(*it->second) + " and " +
                                             line_of(e) + "); names must be unique");
  return n;
}

/// <parent link="…"> or <child link="…"> of a joint, naming a link of the document.
std::string joint_end(const XMLElement& joint, const char* end, const Tree& t,
                      const std::string& name) {
  const XMLElement* e = joint.FirstChildElement(end);
  const char* link = e ? e->Attribute("link") : nullptr;
  if (link == nullptr || *link == '\0')
    throw UrdfError(quoted("joint", name), std::string("has no <") + end + " link=\"…\">");
  if (t.links.count(link) == 0)
    throw UrdfError(quoted("joint", name),
                    std::string("<") + end + " link=\"" + link + "\"> names no <link> of the URDF");
  return link;
}

/// The links and joints of <robot> (urdfdom reads its direct children only), bounded in
/// number, each joint joining two links of the document, each link the child of one joint
/// at most.
Tree read_tree(const XMLElement& robot, const std::string& file) {
  Tree t;
  for (const char* kind : {"link", "joint"}) {
    auto& into = kind[0] == 'l' ? t.links : t.joints;
    for (const XMLElement* e = robot.FirstChildElement(kind); e; e = e->NextSiblingElement(kind)) {
      if (into.size() == static_cast<std::size_t>(kMaxUrdfLinks))
        throw UrdfError(quoted("file", file), "more than " + std::to_string(kMaxUrdfLinks) + " <" +
                                                  kind + "> elements (the bound; " + line_of(*e) +
                                                  ")");
      into[element_name(*e, into, file)] = e;
    }
  }
  for (const auto& [name, joint] : t.joints) {
    const std::string parent = joint_end(*joint, "parent", t, name);
    const std::string child = joint_end(*joint, "child", t, name);
    if (parent == child)
      throw UrdfError(quoted("joint", name),
                      "joins link \"" + child + "\" to itself (a closed loop; a URDF is a tree)");
    const auto [it, fresh] = t.parent_joint.emplace(child, name);
    if (!fresh)
      throw UrdfError(quoted("link", child),
                      "is the child of two joints, \"" + it->second + "\" and \"" + name +
                          "\" (a URDF is a tree: a link has at most one parent joint; closed "
                          "kinematic loops cannot be modelled)");
    t.parent_link[child] = parent;
  }
  return t;
}

/// No loop of joints (each link has one parent at most, so a loop is a cycle of parent
/// links), and exactly one root.
void check_tree_shape(const Tree& t, const std::string& file) {
  std::map<std::string, int> state;  // 0 unseen, 1 on the current walk up, 2 reaches a root
  for (const auto& [start, element] : t.links) {
    std::vector<std::string> walk;  // start, its parent, its parent's parent, …
    for (std::string l = start; state[l] != 2;) {
      if (state[l] == 1) {
        // Back on the walk: l, its parent, … lead back to l. Named parent to child.
        const auto from = std::find(walk.begin(), walk.end(), l);
        std::string joints;
        for (auto it = walk.end(); it != from;)
          joints += (joints.empty() ? "\"" : " → \"") + t.parent_joint.at(*--it) + "\"";
        throw UrdfError(quoted("joint", t.parent_joint.at(l)),
                        "closes a loop: from link \"" + l + "\" the joints " + joints +
                            " lead back to it (a URDF is a tree; closed kinematic loops "
                            "cannot be modelled)");
      }
      state[l] = 1;
      walk.push_back(l);
      const auto up = t.parent_link.find(l);
      if (up == t.parent_link.end()) break;
      l = up->second;
    }
    for (const std::string& w : walk) state[w] = 2;
  }
  std::vector<std::string> roots;
  for (const auto& [name, element] : t.links)
    if (t.parent_link.count(name) == 0) roots.push_back(name);
  if (roots.empty()) throw UrdfError(quoted("file", file), "has no <link>");
  if (roots.size() > 1)
    throw UrdfError(quoted("file", file), "more than one root link (\"" + roots[0] + "\", \"" +
                                              roots[1] +
                                              "\", …): the joints do not join the links into "
                                              "one tree");
}

/// One number as urdfdom reads it (surrounding blanks and a leading '+' allowed), finite.
/// nullopt if the text is not such a number ("nan", "1e400", "abc").
std::optional<double> finite_number(std::string_view text) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!text.empty() && blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && blank(text.back())) text.remove_suffix(1);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

/// The attribute `attr` of `e` as a finite number; `what` names it in the error, e.g.
/// "<inertial><mass value>". Missing: `fallback` if given, else an error.
double number_attr(const XMLElement* e, const char* attr, const std::string& where,
                   const std::string& what, std::optional<double> fallback = std::nullopt) {
  const char* text = e ? e->Attribute(attr) : nullptr;
  if (text == nullptr) {
    if (fallback) return *fallback;
    throw UrdfError(where, what + " is missing");
  }
  const std::optional<double> v = finite_number(text);
  if (!v) throw UrdfError(where, what + " must be a finite number, got \"" + text + "\"");
  return *v;
}

/// The centre of mass <origin xyz="x y z" rpy="r p y"> of an <inertial>: finite numbers,
/// xyz within kMaxLinkOffset (both default to 0, as in urdfdom).
void check_inertial_origin(const XMLElement* origin, const std::string& where) {
  for (const char* attr : {"xyz", "rpy"}) {
    const char* text = origin ? origin->Attribute(attr) : nullptr;
    if (text == nullptr) continue;
    const std::string what = std::string("<inertial><origin ") + attr + ">";
    std::istringstream in(text);
    std::string part;
    int n = 0;
    for (; in >> part; ++n) {
      const std::optional<double> v = finite_number(part);
      if (n == 3 || !v)
        throw UrdfError(where, what + " must be three finite numbers, got \"" + text + "\"");
      if (attr[0] == 'x' && std::fabs(*v) > kMaxLinkOffset)
        throw UrdfError(where, what + ": the centre of mass must be within " +
                                   util::number_text(kMaxLinkOffset) +
                                   " m of the link's frame in each coordinate, got \"" + text +
                                   "\"");
    }
    if (n != 3)
      throw UrdfError(where, what + " must be three finite numbers, got \"" + text + "\"");
  }
}

/// The rotational inertia (kg·m², about the centre of mass): positive definite, principal
/// moments at most kMaxLinkInertia and obeying the triangle inequality, as a rigid body's.
void check_inertia_tensor(const Eigen::Matrix3d& inertia, const std::string& where) {
  const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia).eigenvalues();
  const std::string moments = "principal moments " + util::number_text(e[0]) + ", " +
                              util::number_text(e[1]) + ", " + util::number_text(e[2]) + " kg·m²";
  if (!(e[0] > 0.0))
    throw UrdfError(where, "<inertial><inertia> must be positive definite, got " + moments);
  if (e[2] > kMaxLinkInertia)
    throw UrdfError(where, "<inertial><inertia> must have principal moments at most " +
                               util::number_text(kMaxLinkInertia) + " kg·m², got " + moments);
  // e is ascending: e[0] + e[1] >= e[2] is the only one of the three that can fail.
  if (e[0] + e[1] < e[2] * (1.0 - 1e-9))
    throw UrdfError(where, "<inertial><inertia> is not a rigid body's (" + moments +
                               " break the triangle inequality)");
}

/// One <inertial> of a chain link, as written.
void check_inertial(const XMLElement& inertial, const std::string& where) {
  const double mass =
      number_attr(inertial.FirstChildElement("mass"), "value", where, "<inertial><mass value>");
  if (!(mass > 0.0 && mass <= kMaxLinkMass))
    throw UrdfError(where, "<inertial><mass value> must be in (0, " +
                               util::number_text(kMaxLinkMass) + "] kg, got " +
                               util::number_text(mass));
  check_inertial_origin(inertial.FirstChildElement("origin"), where);
  const XMLElement* in = inertial.FirstChildElement("inertia");
  double v[6];
  const char* names[6] = {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"};
  for (int i = 0; i < 6; ++i)
    v[i] = number_attr(in, names[i], where, std::string("<inertial><inertia ") + names[i] + ">");
  Eigen::Matrix3d inertia;
  inertia << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
  check_inertia_tensor(inertia, where);
}

/// The links from the tool up to the base link (the base excluded, the tool first).
std::vector<std::string> chain_links(const Tree& t, const UrdfParams& p) {
  for (const std::string* l : {&p.base_link, &p.tool_link})
    if (t.links.count(*l) == 0) throw UrdfError(quoted("link", *l), "not in the URDF " + p.file);
  std::vector<std::string> chain;
  for (std::string l = p.tool_link; l != p.base_link;) {
    const auto up = t.parent_link.find(l);
    if (up == t.parent_link.end())
      throw UrdfError(quoted("link", p.tool_link),
                      "no chain from link \"" + p.base_link +
                          "\" to it (the tool link must descend from the base link)");
    chain.push_back(l);
    l = up->second;
  }
  return chain;
}

bool moves(const Tree& t, const std::string& joint) {
  const char* type = t.joints.at(joint)->Attribute("type");
  return type == nullptr || std::string(type) != "fixed";
}

/// The chain's inertials, and its mass: some link has one, and each moving joint moves one
/// (its row of M(q) is zero otherwise). A chain without a moving joint is KdlChain's error.
void check_chain_mass(const Tree& t, const UrdfParams& p) {
  const std::vector<std::string> chain = chain_links(t, p);  // tool to base
  bool any_mass = false, any_moving = false;
  for (const std::string& l : chain) {
    if (const XMLElement* inertial = t.links.at(l)->FirstChildElement("inertial")) {
      check_inertial(*inertial, quoted("link", l));
      any_mass = true;
    }
    any_moving = any_moving || moves(t, t.parent_joint.at(l));
  }
  if (!any_moving) return;
  if (!any_mass)
    throw UrdfError(quoted("link", p.tool_link),
                    "no link of the chain from link \"" + p.base_link +
                        "\" to it has an <inertial>: the arm has no mass (M(q) = 0)");
  bool mass_outboard = false;
  for (const std::string& l : chain) {
    mass_outboard = mass_outboard || t.links.at(l)->FirstChildElement("inertial") != nullptr;
    const std::string& joint = t.parent_joint.at(l);
    if (!mass_outboard && moves(t, joint))
      throw UrdfError(quoted("joint", joint), "moves no mass: no link from it to the tool link \"" +
                                                  p.tool_link +
                                                  "\" has an <inertial> (M(q) would be singular)");
  }
}

}  // namespace

void check_urdf_document(const std::string& text, const UrdfParams& p) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    throw UrdfError(quoted("file", p.file),
                    std::string("not a valid URDF document (XML: ") + doc.ErrorStr() + ")");
  const XMLElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Name()) != "robot")
    throw UrdfError(quoted("file", p.file), "not a valid URDF document (no <robot> element)");
  const Tree t = read_tree(*robot, p.file);
  check_tree_shape(t, p.file);
  check_chain_mass(t, p);
}

}  // namespace teleop::model
