// SPDX-License-Identifier: MIT
#pragma once

/// MuJoCo model (MJCF) of an ipend model: the same cart and links, so MuJoCo can be used as a
/// second, independent implementation of the same equations of motion.

#include <cmath>
#include <sstream>
#include <string>

#include "ipend/core/check.hpp"
#include "ipend/model/description.hpp"

namespace ipend {

/// One link of an MJCF chain: the link and its weight as one rigid body.
struct MjcfBody {
  double mass;     ///< m_i + m_w
  double com;      ///< (m_i c_i + m_w p) / (m_i + m_w), from the pivot along the link
  double inertia;  ///< about the combined CoG: J_i + m_i (c_i − com)² + J_w + m_w (p − com)²
};

/// The combined rigid body of link i (0-based) of d, as written into the MJCF.
inline MjcfBody mjcf_body(const LinkSpec& l) {
  const double c = l.com_or_default();
  const double J = l.inertia_or_default();
  const WeightSpec& w = l.weight;
  if (w.shape == Shape::none || w.mass == 0.0) return {l.mass, c, J};
  const double p = w.position.value_or(l.length);
  const double m = l.mass + w.mass;
  const double com = (l.mass * c + w.mass * p) / m;
  const double inertia = J + l.mass * (c - com) * (c - com) + weight_inertia(w) +
                         w.mass * (p - com) * (p - com);
  return {m, com, inertia};
}

/// The MJCF text of d (validated first; throws InvalidArgument naming the field).
///
/// MuJoCo's world is x along the rail, z up; the plane of motion is x–z and every hinge turns
/// about ±y: about +y a rotation by φ takes the upward z axis to (sin φ, 0, cos φ), which is
/// exactly docs/MODEL.md's clockwise φ. So:
///  - joint `x`: slide along x, damping δ_0; the cart body carries m_0 (its rotational inertia,
///    never excited by a slide joint, is set to m_0 · 1e-2 kg·m² about every axis);
///  - joint `theta1`: hinge about (0, s, 0) (s = +1 cw, −1 ccw) with ref = −s·φ_ref, so
///    MuJoCo's qpos[1] is θ_1 and its default pose (qpos0) is the upright equilibrium;
///  - joint `theta<i>`, i ≥ 2: hinge about (0, s, 0), ref 0: qpos[i] = θ_i for relative angles
///    and θ_i − θ_{i−1} for absolute angles (MuJoCo joints are relative); damping δ_i;
///  - each link body: its link and weight as one <inertial> (mjcf_body), diaginertia J J J;
///  - `<motor name="F" joint="x" gear="1"/>`: ctrl[0] is the cart force F, also for models with
///    `input: acceleration` (MuJoCo has no acceleration input; the mechanics are the same);
///  - gravity (0, 0, −g), no contacts (contype = conaffinity = 0), geoms for display only
///    (inertiafromgeom = false), angles in radians.
/// The simplified model (no reaction of the links on the cart), absolute friction with
/// non-zero joint damping and Coulomb friction have no MJCF equivalent: they throw. (MuJoCo's
/// `frictionloss` is dry friction as a constraint, a different model from the smooth c tanh(ω/v_c)
/// of docs/MODEL.md §4: an export would simulate another system.) MuJoCo's XML parser (tinyxml2)
/// refuses elements nested deeper than 100 levels: MuJoCo 2.2.2 reads chains of up to 95 links
/// and refuses 96 (measured; `ipend export-mjcf` warns beyond 95).
inline std::string to_mjcf(const Description& d, const std::string& name = "ipend") {
  validate(d);
  if (name.empty() || name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                             "0123456789_-.") != std::string::npos)
    detail::fail("name", "must be letters, digits, '_', '-' or '.', got '" + name + "'");
  if (d.simplified)
    detail::fail("simplified",
                 "the simplified model (links do not act on the cart) has no MJCF equivalent");
  if (d.friction == Friction::absolute)
    for (std::size_t i = 0; i < d.links.size(); ++i)
      if (d.links[i].damping != 0.0)
        detail::fail("friction", "absolute joint friction has no MJCF equivalent (MuJoCo damps "
                                 "each joint's relative rate); links[" + std::to_string(i) +
                                     "].damping is " + format_number(d.links[i].damping));
  const auto no_coulomb = [](const std::string& field, double c) {
    if (c != 0.0)
      detail::fail(field, "Coulomb friction has no MJCF equivalent (MuJoCo's frictionloss is a "
                          "constraint model, not c tanh(w/v_c)); got " + format_number(c));
  };
  no_coulomb("cart.coulomb", d.cart.coulomb);
  for (std::size_t i = 0; i < d.links.size(); ++i)
    no_coulomb("links[" + std::to_string(i) + "].coulomb", d.links[i].coulomb);
  const auto num = [](double x) { return format_number(x); };
  const double s = d.frame.direction == Direction::cw ? 1.0 : -1.0;
  int quarter = 0;
  switch (d.frame.reference) {
    case Reference::top: quarter = 0; break;
    case Reference::right: quarter = 1; break;
    case Reference::bottom: quarter = 2; break;
    case Reference::left: quarter = -1; break;
  }
  const double phi_ref = quarter * (EIGEN_PI / 2);
  std::ostringstream o;
  o << "<mujoco model=\"" << name << "\">\n"
    << "  <!-- Generated by ipend export-mjcf: a cart on a rail carrying " << d.links.size()
    << " link(s). -->\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option gravity=\"0 0 " << num(-d.gravity) << "\" timestep=\"0.001\"/>\n"
    << "  <default>\n    <geom contype=\"0\" conaffinity=\"0\"/>\n  </default>\n"
    << "  <worldbody>\n"
    << "    <body name=\"cart\" pos=\"0 0 0\">\n"
    << "      <joint name=\"x\" type=\"slide\" axis=\"1 0 0\" damping=\"" << num(d.cart.damping)
    << "\"/>\n"
    << "      <inertial pos=\"0 0 0\" mass=\"" << num(d.cart.mass) << "\" diaginertia=\""
    << num(d.cart.mass * 1e-2) << " " << num(d.cart.mass * 1e-2) << " "
    << num(d.cart.mass * 1e-2) << "\"/>\n"
    << "      <geom type=\"box\" size=\"0.1 0.05 0.05\" rgba=\"0.3 0.3 0.8 1\"/>\n";
  std::string indent = "      ";
  double parent_length = 0.0;
  for (std::size_t i = 0; i < d.links.size(); ++i) {
    const LinkSpec& l = d.links[i];
    const MjcfBody b = mjcf_body(l);
    const std::string k = std::to_string(i + 1);
    const double ref = i == 0 ? -s * phi_ref : 0.0;
    o << indent << "<body name=\"link" << k << "\" pos=\"0 0 " << num(parent_length) << "\">\n";
    const std::string in = indent + "  ";
    o << in << "<joint name=\"theta" << k << "\" type=\"hinge\" axis=\"0 " << num(s) << " 0\"";
    if (ref != 0.0) o << " ref=\"" << num(ref) << "\"";
    o << " damping=\"" << num(l.damping) << "\"/>\n"
      << in << "<inertial pos=\"0 0 " << num(b.com) << "\" mass=\"" << num(b.mass)
      << "\" diaginertia=\"" << num(b.inertia) << " " << num(b.inertia) << " " << num(b.inertia)
      << "\"/>\n"
      << in << "<geom type=\"capsule\" fromto=\"0 0 0 0 0 " << num(l.length) << "\" size=\""
      << num(0.02 * l.length) << "\" rgba=\"0.8 0.4 0.2 1\"/>\n";
    if (l.weight.shape != Shape::none && l.weight.mass != 0.0)
      o << in << "<geom type=\"sphere\" pos=\"0 0 " << num(l.weight.position.value_or(l.length))
        << "\" size=\"" << num(0.05 * l.length) << "\" rgba=\"0.2 0.7 0.2 1\"/>\n";
    indent = in;
    parent_length = l.length;
  }
  for (std::size_t i = d.links.size(); i > 0; --i) {
    indent.resize(indent.size() - 2);
    o << indent << "</body>\n";
  }
  o << "    </body>\n  </worldbody>\n"
    << "  <actuator>\n    <motor name=\"F\" joint=\"x\" gear=\"1\"/>\n  </actuator>\n"
    << "</mujoco>\n";
  return o.str();
}

}  // namespace ipend
