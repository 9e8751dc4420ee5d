// SPDX-License-Identifier: MIT
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"

namespace ipend {

/// Link direction at θ = 0 (docs/MODEL.md §2): top φ_ref = 0, right π/2, bottom π, left −π/2.
enum class Reference { top, right, bottom, left };
/// Sense in which θ grows: cw (s = +1) or ccw (s = −1); φ_i = φ_ref + s θ_i.
enum class Direction { cw, ccw };
/// absolute: every θ_i from the reference; relative: θ_i (i ≥ 2) from link i−1.
enum class Angles { absolute, relative };
/// Joint friction (viscous δ and Coulomb c) acts on ω_i = φ̇_i − φ̇_{i−1} (relative, the physical
/// joint) or ω_i = φ̇_i.
enum class Friction { relative, absolute };
/// What the single input is: the cart force F [N] or the cart acceleration ẍ [m/s²].
enum class Input { force, acceleration };
enum class Shape { none, point, sphere, cylinder, ring, custom };
/// Cylinder axis: normal to the plane (like a wheel) or along the link.
enum class Axis { normal, along };

/// A rigid body fixed to a link (docs/MODEL.md §3). Fields a shape does not use are ignored.
struct WeightSpec {
  Shape shape = Shape::none;
  double mass = 0.0;
  std::optional<double> position;  ///< from the link's pivot along the link; default its length
  double radius = 0.0;             ///< sphere, cylinder
  double height = 0.0;             ///< cylinder
  Axis axis = Axis::normal;        ///< cylinder
  double inner_radius = 0.0;       ///< ring
  double outer_radius = 0.0;       ///< ring
  double inertia = 0.0;            ///< custom: J_w about the weight's centre
};

/// One pendulum link; com and inertia default to a thin homogeneous rod (L/2, m L²/12).
struct LinkSpec {
  double mass = 0.0;
  double length = 0.0;
  std::optional<double> com;      ///< CoG distance c_i from the pivot
  std::optional<double> inertia;  ///< J_i about the CoG
  double damping = 0.0;           ///< δ_i [N·m·s/rad]
  double coulomb = 0.0;           ///< c_i [N·m]: the smooth Coulomb law c tanh(ω/v_c)
  WeightSpec weight;

  /// c_i: com, or the thin rod's L/2 when it is not given. The one home of this default.
  double com_or_default() const { return com.value_or(0.5 * length); }
  /// J_i: inertia, or the thin rod's m L²/12 when it is not given. The one home of this default.
  double inertia_or_default() const { return inertia.value_or(mass * length * length / 12.0); }
};

/// A thin homogeneous rod: c = L/2, J = m L²/12 (the defaults), with joint damping δ.
inline LinkSpec rod(double mass, double length, double damping = 0.0) {
  LinkSpec l;
  l.mass = mass;
  l.length = length;
  l.damping = damping;
  return l;
}

struct CartSpec {
  double mass = 0.0;
  double damping = 0.0;  ///< δ_0 [N·s/m]
  double coulomb = 0.0;  ///< c_0 [N]: the smooth Coulomb law c tanh(ẋ/v_c)
};

struct Frame {
  Reference reference = Reference::top;
  Direction direction = Direction::cw;
};

/// Everything docs/MODEL.md §7 lets a model file say, in SI units. Plain data; Model validates it.
struct Description {
  double gravity = 9.81;
  Frame frame;
  Angles angles = Angles::absolute;
  Friction friction = Friction::relative;
  bool simplified = false;
  Input input = Input::force;
  /// v_c of the smooth Coulomb law tanh(ω/v_c) [m/s for the cart, rad/s for the links], > 0.
  double coulomb_velocity = 0.01;
  CartSpec cart;
  std::vector<LinkSpec> links;
};

/// Whether any joint of d has Coulomb friction (cart.coulomb or a links[i].coulomb other than 0).
inline bool has_coulomb_friction(const Description& d) {
  return d.cart.coulomb != 0.0 || std::any_of(d.links.begin(), d.links.end(),
                                              [](const LinkSpec& l) { return l.coulomb != 0.0; });
}

inline const char* to_string(Reference r) {
  switch (r) {
    case Reference::top:
      return "top";
    case Reference::right:
      return "right";
    case Reference::bottom:
      return "bottom";
    case Reference::left:
      return "left";
  }
  return "?";
}
inline const char* to_string(Direction d) { return d == Direction::cw ? "cw" : "ccw"; }
inline const char* to_string(Angles a) { return a == Angles::absolute ? "absolute" : "relative"; }
inline const char* to_string(Friction f) {
  return f == Friction::relative ? "relative" : "absolute";
}
inline const char* to_string(Input i) { return i == Input::force ? "force" : "acceleration"; }
inline const char* to_string(Axis a) { return a == Axis::normal ? "normal" : "along"; }
inline const char* to_string(Shape s) {
  switch (s) {
    case Shape::none:
      return "none";
    case Shape::point:
      return "point";
    case Shape::sphere:
      return "sphere";
    case Shape::cylinder:
      return "cylinder";
    case Shape::ring:
      return "ring";
    case Shape::custom:
      return "custom";
  }
  return "?";
}

namespace detail {
template <typename Enum, std::size_t K>
Enum parse_enum(const std::string& field, const std::string& text, const Enum (&all)[K]) {
  std::string names;
  for (Enum e : all) {
    if (text == to_string(e)) return e;
    names += names.empty() ? "" : ", ";
    names += to_string(e);
  }
  fail(field, "unknown value '" + text + "' (expected one of " + names + ")");
}
}  // namespace detail

/// Parse an option name; `field` names it in the error ("frame.reference: unknown value ...").
inline Reference parse_reference(const std::string& text, const std::string& field = "reference") {
  static constexpr Reference all[] = {Reference::top, Reference::right, Reference::bottom,
                                      Reference::left};
  return detail::parse_enum(field, text, all);
}
inline Direction parse_direction(const std::string& text, const std::string& field = "direction") {
  static constexpr Direction all[] = {Direction::cw, Direction::ccw};
  return detail::parse_enum(field, text, all);
}
inline Angles parse_angles(const std::string& text, const std::string& field = "angles") {
  static constexpr Angles all[] = {Angles::absolute, Angles::relative};
  return detail::parse_enum(field, text, all);
}
inline Friction parse_friction(const std::string& text, const std::string& field = "friction") {
  static constexpr Friction all[] = {Friction::relative, Friction::absolute};
  return detail::parse_enum(field, text, all);
}
inline Input parse_input(const std::string& text, const std::string& field = "input") {
  static constexpr Input all[] = {Input::force, Input::acceleration};
  return detail::parse_enum(field, text, all);
}
inline Shape parse_shape(const std::string& text, const std::string& field = "shape") {
  static constexpr Shape all[] = {Shape::none,     Shape::point, Shape::sphere,
                                  Shape::cylinder, Shape::ring,  Shape::custom};
  return detail::parse_enum(field, text, all);
}
inline Axis parse_axis(const std::string& text, const std::string& field = "axis") {
  static constexpr Axis all[] = {Axis::normal, Axis::along};
  return detail::parse_enum(field, text, all);
}

/// φ_ref of a reference position in units of a quarter turn (top 0, right 1, bottom 2, left −1).
inline int quarter_turns(Reference r) {
  switch (r) {
    case Reference::top:
      return 0;
    case Reference::right:
      return 1;
    case Reference::bottom:
      return 2;
    case Reference::left:
      return -1;
  }
  return 0;
}

/// Moment of inertia of a weight about its own centre, normal to the plane (docs/MODEL.md §3 table).
inline double weight_inertia(const WeightSpec& w) {
  switch (w.shape) {
    case Shape::none:
    case Shape::point:
      return 0.0;
    case Shape::sphere:
      return 0.4 * w.mass * w.radius * w.radius;
    case Shape::cylinder:
      return w.axis == Axis::normal
                 ? 0.5 * w.mass * w.radius * w.radius
                 : w.mass * (3.0 * w.radius * w.radius + w.height * w.height) / 12.0;
    case Shape::ring:
      return 0.5 * w.mass * (w.inner_radius * w.inner_radius + w.outer_radius * w.outer_radius);
    case Shape::custom:
      return w.inertia;
  }
  return 0.0;
}

namespace detail {
inline void require(bool ok, const std::string& field, const char* rule, double x) {
  if (!ok) fail(field, std::string("must be ") + rule + ", got " + format_number(x));
}
inline void positive(const std::string& field, double x) {
  require(std::isfinite(x) && x > 0.0, field, "> 0", x);
}
inline void nonnegative(const std::string& field, double x) {
  require(std::isfinite(x) && x >= 0.0, field, ">= 0", x);
}
/// positive and nonnegative with the field's name made by name() only when the check fails:
/// validate() runs at every model construction (a randomized vector env builds one per reset),
/// and building the names cost more than the checks.
template <typename Name>
void positive_named(const Name& name, double x) {
  if (!(std::isfinite(x) && x > 0.0)) positive(name(), x);
}
template <typename Name>
void nonnegative_named(const Name& name, double x) {
  if (!(std::isfinite(x) && x >= 0.0)) nonnegative(name(), x);
}
}  // namespace detail

/// Throws InvalidArgument naming the first non-physical field of a weight; `wt` is its path.
inline void validate_weight(const std::string& wt, const WeightSpec& w) {
  using namespace detail;
  nonnegative(wt + ".mass", w.mass);
  if (w.position) nonnegative(wt + ".position", *w.position);
  switch (w.shape) {
    case Shape::sphere:
      nonnegative(wt + ".radius", w.radius);
      break;
    case Shape::cylinder:
      nonnegative(wt + ".radius", w.radius);
      nonnegative(wt + ".height", w.height);
      break;
    case Shape::ring:
      nonnegative(wt + ".inner_radius", w.inner_radius);
      nonnegative(wt + ".outer_radius", w.outer_radius);
      if (w.inner_radius > w.outer_radius)
        fail(wt + ".inner_radius", "must be <= outer_radius (" + format_number(w.outer_radius) +
                                       "), got " + format_number(w.inner_radius));
      break;
    case Shape::custom:
      nonnegative(wt + ".inertia", w.inertia);
      if (w.mass == 0.0 && w.inertia != 0.0)
        fail(wt + ".inertia", "must be 0 for a weight of mass 0, got " + format_number(w.inertia));
      break;
    default:
      break;
  }
}

/// The number at the model-file path `path` of d (docs/MODEL_FILES.md): "gravity",
/// "coulomb_velocity", "cart.mass", "cart.damping", "cart.coulomb", "links.K.mass", ".length",
/// ".com", ".inertia", ".damping", ".coulomb", ".weight.mass", ".weight.position" (links count
/// from 1; the weight's fields only for a link with a weight), with com, inertia and
/// weight.position made explicit from their defaults; null for any other path. The one reader
/// of field paths: identification's fitted fields and the randomized environments' are subsets.
inline double* number_field(Description& d, const std::string& path) {
  if (path == "gravity") return &d.gravity;
  if (path == "coulomb_velocity") return &d.coulomb_velocity;
  if (path == "cart.mass") return &d.cart.mass;
  if (path == "cart.damping") return &d.cart.damping;
  if (path == "cart.coulomb") return &d.cart.coulomb;
  if (path.rfind("links.", 0) != 0) return nullptr;
  const std::size_t dot = path.find('.', 6);
  if (dot == std::string::npos || dot == 6) return nullptr;
  const std::string index = path.substr(6, dot - 6), name = path.substr(dot + 1);
  if (index.find_first_not_of("0123456789") != std::string::npos || index.size() > 6) return nullptr;
  const std::size_t i = static_cast<std::size_t>(std::stoul(index));
  if (i < 1 || i > d.links.size()) return nullptr;
  LinkSpec& l = d.links[i - 1];
  if (name == "mass") return &l.mass;
  if (name == "length") return &l.length;
  if (name == "damping") return &l.damping;
  if (name == "coulomb") return &l.coulomb;
  if (name == "com") {
    l.com = l.com_or_default();
    return &*l.com;
  }
  if (name == "inertia") {
    l.inertia = l.inertia_or_default();
    return &*l.inertia;
  }
  if (l.weight.shape == Shape::none) return nullptr;
  if (name == "weight.mass") return &l.weight.mass;
  if (name == "weight.position") {
    if (!l.weight.position) l.weight.position = l.length;
    return &*l.weight.position;
  }
  return nullptr;
}

/// Throws InvalidArgument naming the first non-physical field of d (docs/MODEL.md §7).
inline void validate(const Description& d) {
  using namespace detail;
  nonnegative("gravity", d.gravity);
  positive("cart.mass", d.cart.mass);
  nonnegative("cart.damping", d.cart.damping);
  nonnegative("cart.coulomb", d.cart.coulomb);
  positive("coulomb_velocity", d.coulomb_velocity);
  if (d.links.empty()) fail("links", "must hold at least 1 link, got 0");
  for (std::size_t i = 0; i < d.links.size(); ++i) {
    const LinkSpec& l = d.links[i];
    const auto at = [i](const char* field) { return "links[" + std::to_string(i) + "]" + field; };
    positive_named([&] { return at(".mass"); }, l.mass);
    positive_named([&] { return at(".length"); }, l.length);
    if (l.com) nonnegative_named([&] { return at(".com"); }, *l.com);
    if (l.inertia) nonnegative_named([&] { return at(".inertia"); }, *l.inertia);
    nonnegative_named([&] { return at(".damping"); }, l.damping);
    nonnegative_named([&] { return at(".coulomb"); }, l.coulomb);
    const WeightSpec& w = l.weight;
    if (w.shape != Shape::none) validate_weight(at(".weight"), w);
    const double c = l.com_or_default(),
                 J = l.inertia_or_default();
    const bool weighted = w.shape != Shape::none && w.mass > 0.0 &&
                          (w.position.value_or(l.length) > 0.0 || weight_inertia(w) > 0.0);
    if (J == 0.0 && c == 0.0 && !weighted)
      fail(at(""),
           "has no moment of inertia about its pivot (com 0 and inertia 0): its angle has no "
           "dynamics");
  }
}

}  // namespace ipend
