#pragma once
// The checks a URDF document passes before urdfdom and kdl_parser build anything from it
// (docs/models.md §8, "Checked when read"). urdfdom accepts a document whose joints close a
// loop or give a link two parents, and kdl_parser then recurses without end; urdfdom also
// reads an <inertial> it cannot parse (mass "nan") as mass 0 and carries on. These checks
// read the XML as written and refuse such a document, naming the element.

#include <cstddef>
#include <string>

#include "teleop/model/kdl_chain.hpp"

namespace teleop::model {

/// The largest URDF file read (bytes), refused by its size before it is read. The Panda's
/// is 6 kB; a robot with a thousand links and their visuals stays far below.
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{4} << 20;
/// The most <link> elements, and the most <joint> elements, of a URDF.
inline constexpr int kMaxUrdfLinks = 1024;
/// A chain link's mass (kg) and its largest principal moment of inertia (kg·m²) are at
/// most these: the bounds of the planar arms' m and I (docs/config.md, `leader`, `follower`).
inline constexpr double kMaxLinkMass = 1e4;
inline constexpr double kMaxLinkInertia = 1e4;
/// Each coordinate of a chain link's centre of mass, in the link's frame, is within this (m):
/// the bound of the planar arms' link length l.
inline constexpr double kMaxLinkOffset = 100.0;

/// Checks the text of a URDF document (docs/models.md §8) for what `KdlChain` needs, before
/// any model is built from it:
/// - well-formed XML whose root element is <robot>, at most kMaxUrdfLinks links and joints,
///   each with a unique non-empty name;
/// - a tree: each joint's <parent link> and <child link> name links of the document, no
///   link is the child of two joints, the joints close no loop, exactly one link is the root;
/// - `p.base_link` and `p.tool_link` are links and the tool link descends from the base link;
/// - on that chain (the base link excluded, it does not move), every <inertial> has a mass
///   in (0, kMaxLinkMass], finite inertia and centre-of-mass numbers as written (the text
///   itself, so "nan" is reported as nan), a rotational inertia that is positive definite
///   with principal moments at most kMaxLinkInertia obeying the triangle inequality, and a
///   centre of mass within kMaxLinkOffset of the link's frame;
/// - the chain has mass: some link of it has an <inertial>, and every moving joint of it
///   moves at least one (else M(q) is singular).
/// Throws UrdfError naming the file, a link or a joint.
void check_urdf_document(const std::string& text, const UrdfParams& p);

}  // namespace teleop::model
