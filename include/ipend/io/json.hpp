// SPDX-License-Identifier: MIT
#pragma once

/// Model files (docs/MODEL.md §7): JSON ⇄ Description. The only ipend header that needs nlohmann/json.
///
/// Rules (docs/MODEL_FILES.md): `cart` and `links` are required, so are cart.mass,
/// links[i].mass and links[i].length, and inside a weight its `shape`, its `mass` and the
/// dimensions its shape needs (sphere radius; cylinder radius, and height when axis is `along`;
/// ring inner_radius and outer_radius; custom inertia). A weight field the shape does not use is
/// an error ("links[0].weight.radius: not used by shape 'point'"), as are unknown fields at any
/// level, duplicate keys, wrong JSON types and unknown option names. Every error is an
/// InvalidArgument whose message starts with the field path.

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/model/description.hpp"

namespace ipend {

/// Readers of the fields of a JSON value that name the field in every error they throw
/// (InvalidArgument "links[1].mass: expected a number, got string"): the model files' rules
/// (docs/MODEL_FILES.md), for every JSON file ipend reads. `path` is the field's path as the
/// message shows it ("" for the top level, "links[1]", "links[1].weight").
namespace json_fields {

/// s with control characters escaped (\u00NN), so that every error message stays on one line.
inline std::string printable(const std::string& s) {
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += "\\u00";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out;
}

/// The path of `key` inside `path`: "links[1]" and "mass" give "links[1].mass".
inline std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? printable(key) : path + "." + printable(key);
}

/// "boolean", "number", "string", "array", "object", "null".
inline std::string type_of(const nlohmann::json& v) { return v.type_name(); }

/// Throws "<path>: expected <expected>, got <type_of(v)>".
[[noreturn]] inline void wrong_type(const std::string& path, const char* expected,
                                    const nlohmann::json& v) {
  detail::fail(path, std::string("expected ") + expected + ", got " + type_of(v));
}

/// v, if it is an object ("<path>: expected an object, got array" otherwise).
inline const nlohmann::json& object(const nlohmann::json& v, const std::string& path) {
  if (!v.is_object()) wrong_type(path, "an object", v);
  return v;
}

/// Throws "<path>.<key>: unknown field" on the first key of obj that is not in `allowed`.
inline void only(const nlohmann::json& obj, const std::string& path,
                 std::initializer_list<const char*> allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const bool known =
        std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return it.key() == a; });
    if (!known) detail::fail(join(path, it.key()), "unknown field");
  }
}

/// obj[key], or nullptr where obj has no such key.
inline const nlohmann::json* find(const nlohmann::json& obj, const char* key) {
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

/// obj[key] ("<path>.<key>: missing required field" where obj has no such key).
inline const nlohmann::json& required(const nlohmann::json& obj, const std::string& path,
                                      const char* key) {
  const nlohmann::json* v = find(obj, key);
  if (!v) detail::fail(join(path, key), "missing required field");
  return *v;
}

/// A JSON number (integer or floating point; booleans are not numbers) as a double.
inline double number(const nlohmann::json& v, const std::string& path) {
  if (!v.is_number()) wrong_type(path, "a number", v);
  return v.get<double>();
}

/// A JSON string, printable() (a control character in it cannot break a message).
inline std::string text(const nlohmann::json& v, const std::string& path) {
  if (!v.is_string()) wrong_type(path, "a string", v);
  return printable(v.get_ref<const nlohmann::json::string_t&>());
}

/// A JSON boolean (true or false; 0 and 1 are not booleans).
inline bool boolean(const nlohmann::json& v, const std::string& path) {
  if (!v.is_boolean()) wrong_type(path, "a boolean (true or false)", v);
  return v.get<bool>();
}

}  // namespace json_fields

namespace detail::json_io {

using json_fields::boolean;
using json_fields::find;
using json_fields::join;
using json_fields::number;
using json_fields::object;
using json_fields::only;
using json_fields::printable;
using json_fields::required;
using json_fields::text;
using json_fields::type_of;
using json_fields::wrong_type;
using nlohmann::json;

/// Sets out from obj[key] if present.
inline void read_number(const json& obj, const std::string& path, const char* key, double& out) {
  if (const json* v = find(obj, key)) out = number(*v, join(path, key));
}
inline void read_number(const json& obj, const std::string& path, const char* key,
                        std::optional<double>& out) {
  if (const json* v = find(obj, key)) out = number(*v, join(path, key));
}

template <typename Enum, typename Parse>
void read_enum(const json& obj, const std::string& path, const char* key, Enum& out, Parse parse) {
  if (const json* v = find(obj, key)) {
    const std::string at = join(path, key);
    out = parse(text(*v, at), at);
  }
}

inline WeightSpec weight(const json& j, const std::string& path) {
  object(j, path);
  WeightSpec w;
  const std::string shape_at = join(path, "shape");
  w.shape = parse_shape(text(required(j, path, "shape"), shape_at), shape_at);
  // Which fields each shape uses; `position` and `mass` belong to every real weight.
  std::vector<const char*> used = {"shape"};
  std::vector<const char*> needed;
  switch (w.shape) {
    case Shape::none:
      break;
    case Shape::point:
      used = {"shape", "mass", "position"};
      break;
    case Shape::sphere:
      used = {"shape", "mass", "position", "radius"};
      needed = {"radius"};
      break;
    case Shape::cylinder:
      used = {"shape", "mass", "position", "radius", "height", "axis"};
      needed = {"radius"};
      break;
    case Shape::ring:
      used = {"shape", "mass", "position", "inner_radius", "outer_radius"};
      needed = {"inner_radius", "outer_radius"};
      break;
    case Shape::custom:
      used = {"shape", "mass", "position", "inertia"};
      needed = {"inertia"};
      break;
  }
  static const char* const all[] = {"shape", "mass",         "position",     "radius", "height",
                                    "axis",  "inner_radius", "outer_radius", "inertia"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const auto is = [&](const char* a) { return k == a; };
    if (std::any_of(used.begin(), used.end(), is)) continue;
    if (std::any_of(std::begin(all), std::end(all), is))
      fail(join(path, k), std::string("not used by shape '") + to_string(w.shape) + "'");
    fail(join(path, k), "unknown field");
  }
  if (w.shape == Shape::none) return w;
  w.mass = number(required(j, path, "mass"), join(path, "mass"));
  read_number(j, path, "position", w.position);
  read_enum(j, path, "axis", w.axis,
            [](const std::string& t, const std::string& at) { return parse_axis(t, at); });
  if (w.shape == Shape::cylinder && w.axis == Axis::along) needed.push_back("height");
  for (const char* k : needed) required(j, path, k);
  read_number(j, path, "radius", w.radius);
  read_number(j, path, "height", w.height);
  read_number(j, path, "inner_radius", w.inner_radius);
  read_number(j, path, "outer_radius", w.outer_radius);
  read_number(j, path, "inertia", w.inertia);
  return w;
}

inline LinkSpec link(const json& j, const std::string& path) {
  object(j, path);
  only(j, path, {"mass", "length", "com", "inertia", "damping", "coulomb", "weight"});
  LinkSpec l;
  l.mass = number(required(j, path, "mass"), join(path, "mass"));
  l.length = number(required(j, path, "length"), join(path, "length"));
  read_number(j, path, "com", l.com);
  read_number(j, path, "inertia", l.inertia);
  read_number(j, path, "damping", l.damping);
  read_number(j, path, "coulomb", l.coulomb);
  if (const json* w = find(j, "weight")) l.weight = weight(*w, join(path, "weight"));
  return l;
}

/// Line and column (1-based, columns in bytes) of the character read last when a parser that
/// had read `position` bytes of `text` stopped.
inline std::pair<std::size_t, std::size_t> line_column(const std::string& text,
                                                       std::size_t position) {
  const std::size_t at = std::min(position == 0 ? 0 : position - 1, text.size());
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i < at; ++i)
    if (text[i] == '\n') {
      ++line;
      start = i + 1;
    }
  return {line, at - start + 1};
}

/// nlohmann's message without its "[json.exception.…] " tag and its own position.
inline std::string reason(const std::string& what) {
  std::string r = what;
  if (!r.empty() && r[0] == '[') {
    const std::size_t close = r.find("] ");
    if (close != std::string::npos) r = r.substr(close + 2);
  }
  if (r.rfind("parse error", 0) == 0) {
    const std::size_t colon = r.find(": ");
    if (colon != std::string::npos) r = r.substr(colon + 2);
  }
  return printable(r);
}

/// SAX handler building the DOM like nlohmann's own, but rejecting duplicate keys (which
/// nlohmann would silently resolve to the last value) and reporting errors as line/column.
class Builder {
 public:
  Builder(json& root, const std::string& text) : root_(root), text_(text) {}

  bool null() { return place(nullptr); }
  bool boolean(bool b) { return place(b); }
  bool number_integer(json::number_integer_t x) { return place(x); }
  bool number_unsigned(json::number_unsigned_t x) { return place(x); }
  bool number_float(json::number_float_t x, const json::string_t&) { return place(x); }
  bool string(json::string_t& s) { return place(std::move(s)); }
  bool binary(json::binary_t& b) { return place(json::binary(std::move(b))); }
  bool start_object(std::size_t) { return open(json::object()); }
  bool start_array(std::size_t) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(json::string_t& k) {
    json& obj = *stack_.back();
    if (obj.contains(k)) fail(join(path(), k), "duplicate field");
    keys_.back() = k;
    return true;
  }
  /// Position of the last character read; for a number overflowing double, of its first digit.
  template <typename Exception>
  bool parse_error(std::size_t position, const std::string& token, const Exception& ex) {
    if (ex.id == 406 && token.size() <= position) position -= token.size() - 1;
    const auto [line, column] = line_column(text_, position);
    throw InvalidArgument("invalid JSON at line " + std::to_string(line) + ", column " +
                          std::to_string(column) + ": " + reason(ex.what()));
  }

 private:
  /// Path of the value being filled: "links[1].weight".
  std::string path() const {
    std::string p;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      if (stack_[i]->is_array())
        p += "[" + std::to_string(stack_[i]->size() - 1) + "]";
      else if (i + 1 < stack_.size())
        p = join(p, keys_[i]);
    }
    return p;
  }
  json* slot(json v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    json& top = *stack_.back();
    if (top.is_array()) {
      top.push_back(std::move(v));
      return &top.back();
    }
    json& s = top[keys_.back()];
    s = std::move(v);
    return &s;
  }
  template <typename T>
  bool place(T&& v) {
    slot(json(std::forward<T>(v)));
    return true;
  }
  bool open(json v) {
    stack_.push_back(slot(std::move(v)));
    keys_.emplace_back();
    return true;
  }
  bool close() {
    stack_.pop_back();
    keys_.pop_back();
    return true;
  }

  json& root_;
  const std::string& text_;
  std::vector<json*> stack_;
  std::vector<std::string> keys_;
};

}  // namespace detail::json_io

/// Parses JSON text strictly (one value, nothing after it, no comments, no duplicate keys).
/// Errors: "invalid JSON at line L, column C: <reason>" (numbers beyond ±1.8e308 included),
/// "links[0].mass: duplicate field".
inline nlohmann::json parse_json(const std::string& text) {
  nlohmann::json root;
  detail::json_io::Builder builder(root, text);
  nlohmann::json::sax_parse(text, &builder);
  return root;
}

/// The Description a model file's JSON says (docs/MODEL.md §7), validated (ipend::validate).
/// Throws InvalidArgument "<field path>: <what>", e.g. "links[1].mass: must be > 0, got -0.2".
inline Description parse_model(const nlohmann::json& j) {
  using namespace detail::json_io;
  if (!j.is_object()) detail::fail("model", "expected an object, got " + type_of(j));
  only(j, "", {"gravity", "frame", "angles", "friction", "simplified", "input", "coulomb_velocity",
               "cart", "links"});
  Description d;
  read_number(j, "", "gravity", d.gravity);
  if (const json* f = find(j, "frame")) {
    object(*f, "frame");
    only(*f, "frame", {"reference", "direction"});
    read_enum(*f, "frame", "reference", d.frame.reference,
              [](const std::string& t, const std::string& at) { return parse_reference(t, at); });
    read_enum(*f, "frame", "direction", d.frame.direction,
              [](const std::string& t, const std::string& at) { return parse_direction(t, at); });
  }
  read_enum(j, "", "angles", d.angles,
            [](const std::string& t, const std::string& at) { return parse_angles(t, at); });
  read_enum(j, "", "friction", d.friction,
            [](const std::string& t, const std::string& at) { return parse_friction(t, at); });
  if (const json* s = find(j, "simplified")) d.simplified = boolean(*s, "simplified");
  read_enum(j, "", "input", d.input,
            [](const std::string& t, const std::string& at) { return parse_input(t, at); });
  read_number(j, "", "coulomb_velocity", d.coulomb_velocity);
  const json& cart = object(required(j, "", "cart"), "cart");
  only(cart, "cart", {"mass", "damping", "coulomb"});
  d.cart.mass = number(required(cart, "cart", "mass"), "cart.mass");
  read_number(cart, "cart", "damping", d.cart.damping);
  read_number(cart, "cart", "coulomb", d.cart.coulomb);
  const json& links = required(j, "", "links");
  if (!links.is_array()) wrong_type("links", "an array", links);
  for (std::size_t i = 0; i < links.size(); ++i)
    d.links.push_back(link(links[i], "links[" + std::to_string(i) + "]"));
  validate(d);
  return d;
}

/// Reads and parses a model file. Every error names the file: "<path>: cannot open",
/// "<path>: invalid JSON at line L, column C: …", "<path>: links[1].mass: must be > 0, got -0.2".
inline Description load_model(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InvalidArgument(path + ": cannot open (is a directory)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(path + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad() || buffer.bad()) throw InvalidArgument(path + ": cannot read");
  try {
    return parse_model(parse_json(buffer.str()));
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(path + ": " + e.what());
  }
}

/// Every field of d as a model file: defaults written out, optional fields (com, inertia,
/// weight position) only when set, weight fields only those its shape uses, and the Coulomb
/// fields (coulomb_velocity, cart.coulomb, links[i].coulomb) only for a model with Coulomb
/// friction or a v_c other than the default (a viscous model's file is what it was before them).
/// parse_model(to_json(d)) reproduces d.
inline nlohmann::json to_json(const Description& d) {
  using nlohmann::json;
  json j;
  j["gravity"] = d.gravity;
  j["frame"] = {{"reference", to_string(d.frame.reference)},
                {"direction", to_string(d.frame.direction)}};
  j["angles"] = to_string(d.angles);
  j["friction"] = to_string(d.friction);
  j["simplified"] = d.simplified;
  j["input"] = to_string(d.input);
  const bool coulomb =
      has_coulomb_friction(d) || d.coulomb_velocity != Description{}.coulomb_velocity;
  if (coulomb) j["coulomb_velocity"] = d.coulomb_velocity;
  j["cart"] = {{"mass", d.cart.mass}, {"damping", d.cart.damping}};
  if (coulomb) j["cart"]["coulomb"] = d.cart.coulomb;
  j["links"] = json::array();
  for (const LinkSpec& l : d.links) {
    json jl = {{"mass", l.mass}, {"length", l.length}, {"damping", l.damping}};
    if (coulomb) jl["coulomb"] = l.coulomb;
    if (l.com) jl["com"] = *l.com;
    if (l.inertia) jl["inertia"] = *l.inertia;
    const WeightSpec& w = l.weight;
    json jw = {{"shape", to_string(w.shape)}};
    if (w.shape != Shape::none) {
      jw["mass"] = w.mass;
      if (w.position) jw["position"] = *w.position;
    }
    switch (w.shape) {
      case Shape::sphere:
        jw["radius"] = w.radius;
        break;
      case Shape::cylinder:
        jw["radius"] = w.radius;
        jw["height"] = w.height;
        jw["axis"] = to_string(w.axis);
        break;
      case Shape::ring:
        jw["inner_radius"] = w.inner_radius;
        jw["outer_radius"] = w.outer_radius;
        break;
      case Shape::custom:
        jw["inertia"] = w.inertia;
        break;
      default:
        break;
    }
    jl["weight"] = jw;
    j["links"].push_back(jl);
  }
  return j;
}

}  // namespace ipend
