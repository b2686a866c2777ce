#pragma once
// URDF documents for the tests: the planar arms of docs/models.md §1–3 written as URDF
// (docs/models.md §8, "Planar arms as URDF"), a writer to a temporary file, and the
// random arms and states of the model tests.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>

#include "teleop/model/planar2.hpp"

namespace teleop::testing {

/// n uniform numbers in [lo, hi).
inline Eigen::VectorXd random_vector(std::mt19937& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

/// Random positive chain parameters: m ∈ [0.1, 1] kg, l ∈ [0.2, 0.6] m,
/// I ∈ [0.005, 0.05] kg·m² (the order of the paper's arms).
inline model::PlanarParams random_chain(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> m(0.1, 1.0), l(0.2, 0.6), inertia(0.005, 0.05);
  model::PlanarParams p;
  p.m.resize(n);
  p.l.resize(n);
  p.I.resize(n);
  for (int i = 0; i < n; ++i) {
    p.m[i] = m(rng);
    p.l[i] = l(rng);
    p.I[i] = inertia(rng);
  }
  p.gravity = 9.81;
  return p;
}

/// The planar arm `p` as a URDF chain base → link1 … linkN → tool: joint i turns about −z
/// (positive q clockwise seen from +z), link i points along +y of its frame, the point mass
/// m_i sits at the link's end (0, l_i, 0) with rotational inertia I_i about z (and I_i about
/// x and y, which planar motion never excites), joint i+1 and the tool at the link's end.
/// Gravity is along −y of the base (UrdfParams::gravity).
inline std::string planar_urdf(const model::PlanarParams& p, const std::string& name = "planar") {
  std::ostringstream u;
  u << std::setprecision(17);
  u << "<?xml version=\"1.0\"?>\n<robot name=\"" << name << "\">\n  <link name=\"base\"/>\n";
  const int n = static_cast<int>(p.m.size());
  for (int i = 0; i < n; ++i) {
    const double I = p.I[i];
    u << "  <link name=\"link" << i + 1 << "\">\n    <inertial>\n      <origin xyz=\"0 " << p.l[i]
      << " 0\"/>\n      <mass value=\"" << p.m[i] << "\"/>\n      <inertia ixx=\"" << I
      << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << I << "\" iyz=\"0\" izz=\"" << I
      << "\"/>\n    </inertial>\n  </link>\n";
    u << "  <joint name=\"joint" << i + 1 << "\" type=\"continuous\">\n    <parent link=\""
      << (i == 0 ? std::string("base") : "link" + std::to_string(i))
      << "\"/>\n    <child link=\"link" << i + 1 << "\"/>\n    <origin xyz=\"0 "
      << (i == 0 ? 0.0 : p.l[i - 1]) << " 0\"/>\n    <axis xyz=\"0 0 -1\"/>\n  </joint>\n";
  }
  u << "  <link name=\"tool\"/>\n  <joint name=\"tool_joint\" type=\"fixed\">\n    <parent "
       "link=\"link"
    << n << "\"/>\n    <child link=\"tool\"/>\n    <origin xyz=\"0 " << p.l[n - 1]
    << " 0\"/>\n  </joint>\n</robot>\n";
  return u.str();
}

/// Writes `text` to a fresh file under the system's temporary folder and returns its path.
inline std::string write_temp_file(const std::string& stem, const std::string& text) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("teleop_urdf_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path f = dir / stem;
  std::ofstream(f) << text;
  return f.string();
}

}  // namespace teleop::testing
