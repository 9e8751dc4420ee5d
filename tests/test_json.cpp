// SPDX-License-Identifier: MIT
// Model files (docs/MODEL.md §7): every field read, every error names its field, round trip, and the
// example models in examples/models all load.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <limits>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;
using nlohmann::json;

namespace {

/// The message parse_model gives for the model text, or "" if it loads.
std::string error_of_text(const std::string& text) {
  try {
    parse_model(parse_json(text));
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

std::string error_of(const json& j) {
  try {
    parse_model(j);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

/// A valid two-link model to break one field at a time.
json base() {
  return json::parse(R"({
    "cart": {"mass": 1.5, "damping": 0.5},
    "links": [{"mass": 0.5, "length": 0.5}, {"mass": 0.75, "length": 0.75}]
  })");
}

bool same(const std::optional<double>& a, const std::optional<double>& b) {
  return a.has_value() == b.has_value() && (!a || *a == *b);
}

/// Field-by-field equality of everything a model file can say.
bool same(const Description& a, const Description& b) {
  if (a.gravity != b.gravity || a.frame.reference != b.frame.reference ||
      a.frame.direction != b.frame.direction || a.angles != b.angles || a.friction != b.friction ||
      a.simplified != b.simplified || a.input != b.input || a.cart.mass != b.cart.mass ||
      a.cart.damping != b.cart.damping || a.links.size() != b.links.size())
    return false;
  for (std::size_t i = 0; i < a.links.size(); ++i) {
    const LinkSpec &l = a.links[i], &m = b.links[i];
    const WeightSpec &w = l.weight, &v = m.weight;
    if (l.mass != m.mass || l.length != m.length || !same(l.com, m.com) ||
        !same(l.inertia, m.inertia) || l.damping != m.damping || w.shape != v.shape ||
        w.mass != v.mass || !same(w.position, v.position) || w.radius != v.radius ||
        w.height != v.height || w.axis != v.axis || w.inner_radius != v.inner_radius ||
        w.outer_radius != v.outer_radius || w.inertia != v.inertia)
      return false;
  }
  return true;
}

WeightSpec weight(Shape shape, double mass) {
  WeightSpec w;
  w.shape = shape;
  w.mass = mass;
  return w;
}

}  // namespace

TEST_CASE("json: the docs/MODEL.md §7 example reads field by field") {
  const Description d = parse_model(parse_json(R"({
    "gravity": 9.81,
    "frame": {"reference": "top", "direction": "cw"},
    "angles": "absolute",
    "friction": "relative",
    "simplified": false,
    "input": "force",
    "cart": {"mass": 1.5, "damping": 0.5},
    "links": [
      {"mass": 0.5, "length": 0.5, "damping": 0.01},
      {"mass": 0.75, "length": 0.75, "com": 0.375, "inertia": 0.03515625,
       "damping": 0.01,
       "weight": {"shape": "sphere", "mass": 0.25, "radius": 0.05}}
    ]
  })"));
  CHECK(d.gravity == 9.81);
  CHECK(d.frame.reference == Reference::top);
  CHECK(d.frame.direction == Direction::cw);
  CHECK(d.angles == Angles::absolute);
  CHECK(d.friction == Friction::relative);
  CHECK(!d.simplified);
  CHECK(d.input == Input::force);
  CHECK(d.cart.mass == 1.5);
  CHECK(d.cart.damping == 0.5);
  REQUIRE(d.links.size() == 2);
  CHECK(d.links[0].mass == 0.5);
  CHECK(d.links[0].length == 0.5);
  CHECK(!d.links[0].com);
  CHECK(!d.links[0].inertia);
  CHECK(d.links[0].damping == 0.01);
  CHECK(d.links[0].weight.shape == Shape::none);
  CHECK(*d.links[1].com == 0.375);
  CHECK(*d.links[1].inertia == 0.03515625);
  CHECK(d.links[1].weight.shape == Shape::sphere);
  CHECK(d.links[1].weight.mass == 0.25);
  CHECK(d.links[1].weight.radius == 0.05);
  CHECK(!d.links[1].weight.position);
}

TEST_CASE("json: defaults of every optional field") {
  const Description d = parse_model(base());
  const Description def;
  CHECK(d.gravity == 9.81);
  CHECK(d.frame.reference == def.frame.reference);
  CHECK(d.frame.direction == def.frame.direction);
  CHECK(d.angles == Angles::absolute);
  CHECK(d.friction == Friction::relative);
  CHECK(d.simplified == false);
  CHECK(d.input == Input::force);
  CHECK(d.links[1].damping == 0.0);
  json j = base();
  j.erase("cart");
  j["cart"] = {{"mass", 2}};  // an integer is a number
  CHECK(parse_model(j).cart.mass == 2.0);
  CHECK(parse_model(j).cart.damping == 0.0);
}

TEST_CASE("json: every option name of every enum") {
  for (const Frame& f : all_frames()) {
    json j = base();
    j["frame"] = {{"reference", to_string(f.reference)}, {"direction", to_string(f.direction)}};
    const Description d = parse_model(j);
    CHECK(d.frame.reference == f.reference);
    CHECK(d.frame.direction == f.direction);
  }
  json j = base();
  j["angles"] = "relative";
  j["friction"] = "absolute";
  j["input"] = "acceleration";
  j["simplified"] = true;
  const Description d = parse_model(j);
  CHECK(d.angles == Angles::relative);
  CHECK(d.friction == Friction::absolute);
  CHECK(d.input == Input::acceleration);
  CHECK(d.simplified);
}

TEST_CASE("json: the error message names the field") {
  const auto with = [](const char* pointer, json value) {
    json j = base();
    j[json::json_pointer(pointer)] = std::move(value);
    return error_of(j);
  };
  CHECK(with("/links/1/mass", -0.2) == "links[1].mass: must be > 0, got -0.2");
  CHECK(with("/links/0/mass", 0) == "links[0].mass: must be > 0, got 0");
  CHECK(with("/links/0/length", 0.0) == "links[0].length: must be > 0, got 0");
  CHECK(with("/links/1/com", -0.1) == "links[1].com: must be >= 0, got -0.1");
  CHECK(with("/links/0/inertia", -1e-3) == "links[0].inertia: must be >= 0, got -0.001");
  CHECK(with("/links/0/damping", -1) == "links[0].damping: must be >= 0, got -1");
  CHECK(with("/cart/mass", -1.5) == "cart.mass: must be > 0, got -1.5");
  CHECK(with("/cart/damping", -0.5) == "cart.damping: must be >= 0, got -0.5");
  CHECK(with("/gravity", -9.81) == "gravity: must be >= 0, got -9.81");
  CHECK(with("/links/0/colour", "red") == "links[0].colour: unknown field");
  CHECK(with("/colour", "red") == "colour: unknown field");
  CHECK(with("/cart/wheels", 4) == "cart.wheels: unknown field");
  CHECK(with("/frame/origin", 0) == "frame.origin: unknown field");
  CHECK(with("/gravity", "9.81") == "gravity: expected a number, got string");
  CHECK(with("/gravity", true) == "gravity: expected a number, got boolean");
  CHECK(with("/gravity", nullptr) == "gravity: expected a number, got null");
  CHECK(with("/links/0/mass", json::array({1})) == "links[0].mass: expected a number, got array");
  CHECK(with("/simplified", 1) == "simplified: expected a boolean (true or false), got number");
  CHECK(with("/simplified", "true") ==
        "simplified: expected a boolean (true or false), got string");
  CHECK(with("/frame", "top") == "frame: expected an object, got string");
  CHECK(with("/frame/reference", "up") ==
        "frame.reference: unknown value 'up' (expected one of top, right, bottom, left)");
  CHECK(with("/frame/direction", "clockwise") ==
        "frame.direction: unknown value 'clockwise' (expected one of cw, ccw)");
  CHECK(with("/frame/direction", 1) == "frame.direction: expected a string, got number");
  CHECK(with("/angles", "joint") ==
        "angles: unknown value 'joint' (expected one of absolute, relative)");
  CHECK(with("/friction", "coulomb") ==
        "friction: unknown value 'coulomb' (expected one of relative, absolute)");
  CHECK(with("/input", "voltage") ==
        "input: unknown value 'voltage' (expected one of force, acceleration)");
  CHECK(with("/links", json::object()) == "links: expected an array, got object");
  CHECK(with("/links", json::array()) == "links: must hold at least 1 link, got 0");
  CHECK(with("/links/1", 3) == "links[1]: expected an object, got number");
  CHECK(with("/cart", json::array()) == "cart: expected an object, got array");
  json j = base();
  j.erase("cart");
  CHECK(error_of(j) == "cart: missing required field");
  j = base();
  j.erase("links");
  CHECK(error_of(j) == "links: missing required field");
  j = base();
  j["cart"].erase("mass");
  CHECK(error_of(j) == "cart.mass: missing required field");
  j = base();
  j["links"][1].erase("length");
  CHECK(error_of(j) == "links[1].length: missing required field");
  j = base();
  j["links"][0].erase("mass");
  CHECK(error_of(j) == "links[0].mass: missing required field");
  CHECK(error_of(json::array()) == "model: expected an object, got array");
}

TEST_CASE("json: weights of every shape and the fields each shape uses") {
  const auto weight = [](json w) {
    json j = base();
    j["links"][1]["weight"] = std::move(w);
    return j;
  };
  const auto read = [&](json w) { return parse_model(weight(std::move(w))).links[1].weight; };
  const auto error = [&](json w) { return error_of(weight(std::move(w))); };

  CHECK(read({{"shape", "none"}}).shape == Shape::none);
  WeightSpec w = read({{"shape", "point"}, {"mass", 0.25}, {"position", 0.7}});
  CHECK(w.shape == Shape::point);
  CHECK(w.mass == 0.25);
  CHECK(*w.position == 0.7);
  w = read({{"shape", "sphere"}, {"mass", 0.25}, {"radius", 0.05}});
  CHECK(w.shape == Shape::sphere);
  CHECK(w.radius == 0.05);
  CHECK(!w.position);
  w = read({{"shape", "cylinder"}, {"mass", 0.25}, {"radius", 0.05}, {"height", 0.1}});
  CHECK(w.shape == Shape::cylinder);
  CHECK(w.axis == Axis::normal);
  CHECK(w.height == 0.1);
  w = read({{"shape", "cylinder"}, {"mass", 0.25}, {"radius", 0.05}});
  CHECK(w.height == 0.0);  // height does not enter J_w with the axis normal to the plane
  w = read({{"shape", "cylinder"},
            {"mass", 0.25},
            {"radius", 0.05},
            {"height", 0.1},
            {"axis", "along"}});
  CHECK(w.axis == Axis::along);
  w = read({{"shape", "ring"}, {"mass", 0.25}, {"inner_radius", 0.04}, {"outer_radius", 0.06}});
  CHECK(w.shape == Shape::ring);
  CHECK(w.inner_radius == 0.04);
  CHECK(w.outer_radius == 0.06);
  w = read({{"shape", "custom"}, {"mass", 0.25}, {"inertia", 1e-4}});
  CHECK(w.shape == Shape::custom);
  CHECK(w.inertia == 1e-4);
  CHECK(read({{"shape", "point"}, {"mass", 0}}).mass == 0.0);

  CHECK(error({{"shape", "cube"}}) ==
        "links[1].weight.shape: unknown value 'cube' (expected one of none, point, sphere, "
        "cylinder, ring, custom)");
  CHECK(error({{"mass", 0.25}}) == "links[1].weight.shape: missing required field");
  CHECK(error({{"shape", "point"}}) == "links[1].weight.mass: missing required field");
  CHECK(error({{"shape", "sphere"}, {"mass", 0.25}}) ==
        "links[1].weight.radius: missing required field");
  CHECK(error({{"shape", "cylinder"}, {"mass", 0.25}}) ==
        "links[1].weight.radius: missing required field");
  CHECK(error({{"shape", "cylinder"}, {"mass", 0.25}, {"radius", 0.05}, {"axis", "along"}}) ==
        "links[1].weight.height: missing required field");
  CHECK(error({{"shape", "cylinder"}, {"mass", 0.25}, {"radius", 0.05}, {"axis", "side"}}) ==
        "links[1].weight.axis: unknown value 'side' (expected one of normal, along)");
  CHECK(error({{"shape", "ring"}, {"mass", 0.25}, {"outer_radius", 0.06}}) ==
        "links[1].weight.inner_radius: missing required field");
  CHECK(error({{"shape", "ring"}, {"mass", 0.25}, {"inner_radius", 0.04}}) ==
        "links[1].weight.outer_radius: missing required field");
  CHECK(error({{"shape", "custom"}, {"mass", 0.25}}) ==
        "links[1].weight.inertia: missing required field");
  CHECK(error({{"shape", "point"}, {"mass", 0.25}, {"radius", 0.05}}) ==
        "links[1].weight.radius: not used by shape 'point'");
  CHECK(error({{"shape", "none"}, {"mass", 0.25}}) ==
        "links[1].weight.mass: not used by shape 'none'");
  CHECK(error({{"shape", "sphere"}, {"mass", 0.25}, {"radius", 0.05}, {"height", 0.1}}) ==
        "links[1].weight.height: not used by shape 'sphere'");
  CHECK(error({{"shape", "sphere"}, {"mass", 0.25}, {"radius", 0.05}, {"axis", "normal"}}) ==
        "links[1].weight.axis: not used by shape 'sphere'");
  CHECK(error({{"shape", "ring"},
               {"mass", 0.25},
               {"inner_radius", 0.04},
               {"outer_radius", 0.06},
               {"radius", 0.05}}) == "links[1].weight.radius: not used by shape 'ring'");
  CHECK(error({{"shape", "custom"}, {"mass", 0.25}, {"inertia", 1e-4}, {"radius", 0.05}}) ==
        "links[1].weight.radius: not used by shape 'custom'");
  CHECK(error({{"shape", "cylinder"}, {"mass", 0.25}, {"radius", 0.05}, {"inertia", 1e-4}}) ==
        "links[1].weight.inertia: not used by shape 'cylinder'");
  CHECK(error({{"shape", "sphere"}, {"mass", 0.25}, {"radius", 0.05}, {"colour", "red"}}) ==
        "links[1].weight.colour: unknown field");
  CHECK(error({{"shape", "sphere"}, {"mass", 0.25}, {"radius", "5 cm"}}) ==
        "links[1].weight.radius: expected a number, got string");
  CHECK(error({{"shape", 3}}) == "links[1].weight.shape: expected a string, got number");
  CHECK(error(json::array()) == "links[1].weight: expected an object, got array");
  CHECK(error({{"shape", "point"}, {"mass", -0.25}}) ==
        "links[1].weight.mass: must be >= 0, got -0.25");
  CHECK(error({{"shape", "point"}, {"mass", 0.25}, {"position", -0.1}}) ==
        "links[1].weight.position: must be >= 0, got -0.1");
  CHECK(error({{"shape", "sphere"}, {"mass", 0.25}, {"radius", -0.05}}) ==
        "links[1].weight.radius: must be >= 0, got -0.05");
  CHECK(error({{"shape", "cylinder"}, {"mass", 0.25}, {"radius", 0.05}, {"height", -0.1}}) ==
        "links[1].weight.height: must be >= 0, got -0.1");
  CHECK(
      error({{"shape", "ring"}, {"mass", 0.25}, {"inner_radius", 0.06}, {"outer_radius", 0.04}}) ==
      "links[1].weight.inner_radius: must be <= outer_radius (0.04), got 0.06");
  CHECK(error({{"shape", "custom"}, {"mass", 0.25}, {"inertia", -1e-4}}) ==
        "links[1].weight.inertia: must be >= 0, got -1e-04");
}

TEST_CASE("json: NaN and infinity from code are rejected by validate") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  json j = base();
  j["links"][0]["mass"] = nan;
  CHECK(error_of(j) == "links[0].mass: must be > 0, got nan");
  j = base();
  j["links"][1]["com"] = inf;
  CHECK(error_of(j) == "links[1].com: must be >= 0, got inf");
  j = base();
  j["gravity"] = -inf;
  CHECK(error_of(j) == "gravity: must be >= 0, got -inf");
  j = base();
  j["links"][1]["weight"] = {{"shape", "sphere"}, {"mass", 0.25}, {"radius", nan}};
  CHECK(error_of(j) == "links[1].weight.radius: must be >= 0, got nan");
}

TEST_CASE("json: invalid JSON text gives line and column") {
  CHECK(error_of_text("{\n  \"cart\": x}") ==
        "invalid JSON at line 2, column 11: syntax error while parsing value - invalid literal; "
        "last read: '\"cart\": x'");
  CHECK(error_of_text("").rfind("invalid JSON at line 1, column 1: ", 0) == 0);
  CHECK(error_of_text("{\"cart\": {}} {}").rfind("invalid JSON at line 1, column 14: ", 0) == 0);
  CHECK(error_of_text("{\"cart\": {}, // comment\n}")
            .rfind("invalid JSON at line 1, column 14: ", 0) == 0);
  // A number beyond the double range: the position of its first character.
  CHECK(error_of_text("{\"cart\": {\n\"mass\": 1e400}}") ==
        "invalid JSON at line 2, column 9: number overflow parsing '1e400'");
  CHECK(error_of_text("{\"cart\": {\"mass\": -" + std::string(400, '9') + "}}")
            .rfind("invalid JSON at line 1, column 19: number overflow parsing '-999", 0) == 0);
  // Underflow is not an error: it reads as 0 (or a subnormal), and 0 is then a bad mass.
  CHECK(error_of_text(R"({"cart": {"mass": 1e-400}, "links": [{"mass": 1, "length": 1}]})") ==
        "cart.mass: must be > 0, got 0");
  // Duplicate keys would silently keep the last value: an error naming the field.
  CHECK(error_of_text(R"({"cart": {"mass": 1, "mass": 2}, "links": []})") ==
        "cart.mass: duplicate field");
  CHECK(error_of_text(R"({"cart": {"mass": 1}, "links": [{"mass": 1, "length": 1},
                     {"mass": 1, "length": 1, "weight": {"shape": "point", "mass": 1, "mass": 2}}]})") ==
        "links[1].weight.mass: duplicate field");
  // Control characters in names are escaped: every message stays on one line.
  CHECK(error_of_text(R"({"a\u0001b\nc": 1})") == "a\\u0001b\\u000ac: unknown field");
  CHECK(error_of_text(R"({"cart": {"mass": 1}, "links": [{"mass": 1, "length": 1}],
                          "angles": "x\ny"})") ==
        "angles: unknown value 'x\\u000ay' (expected one of absolute, relative)");
  // Huge integers are numbers too.
  CHECK(parse_model(parse_json(R"({"cart": {"mass": 18446744073709551615},
                                   "links": [{"mass": 1, "length": 1}]})"))
            .cart.mass == 18446744073709551615.0);
}

TEST_CASE("json: line and column agree with nlohmann's own position for syntax errors") {
  // nlohmann 3.11 counts lines and columns itself in json::parse's message; ours comes from the
  // byte offset. They must agree (columns in bytes), including after blank lines and at the end.
  for (const std::string& text :
       {std::string("{\n  \"cart\": x}"), std::string("\n\n\n   ]"), std::string("{\"a\": 1,\n\n}"),
        std::string("{\"a\": [1, 2,\n  3 4]}"), std::string("{\"a\": \"\u00e9\u00e9\" x}"),
        std::string("{\n\"a\": 1\n"), std::string("[1,\r\n2,,3]")}) {
    INFO(text);
    std::string theirs;
    try {
      const json parsed = json::parse(text);
      FAIL("parsed: " << parsed.dump());
    } catch (const json::parse_error& e) {
      const std::string w = e.what();
      const std::size_t at = w.find(" at line ");
      REQUIRE(at != std::string::npos);
      theirs = w.substr(at + 4, w.find(':', at) - at - 4);  // "line L, column C"
    }
    const std::string ours = error_of_text(text);
    REQUIRE(ours.rfind("invalid JSON at ", 0) == 0);
    CHECK(ours.substr(16, theirs.size()) == theirs);
  }
}

TEST_CASE("json: round trip parse_model(to_json(d)) == d") {
  std::vector<Description> all = {bogdanov(), chain(7, 3)};
  Description d = bogdanov();
  d.gravity = 9.80665;
  d.frame = {Reference::left, Direction::ccw};
  d.angles = Angles::relative;
  d.friction = Friction::absolute;
  d.simplified = true;
  d.input = Input::acceleration;
  d.cart.damping = 0.1 + 0.2;  // not a short decimal: the text must round-trip every bit
  d.links[0].com = 1.0 / 3.0;
  d.links[0].inertia = 2e-310;  // subnormal
  d.links[0].weight = weight(Shape::point, 0.25);
  d.links[0].weight.position = 0.4;
  WeightSpec s = weight(Shape::sphere, 0.25);
  s.radius = 0.05;
  d.links[1].weight = s;
  all.push_back(d);
  WeightSpec c = weight(Shape::cylinder, 0.25);
  c.position = 0.7;
  c.radius = 0.05;
  c.height = 0.1;
  c.axis = Axis::along;
  d.links[1].weight = c;
  all.push_back(d);
  WeightSpec r = weight(Shape::ring, 0.25);
  r.inner_radius = 0.04;
  r.outer_radius = 0.06;
  d.links[1].weight = r;
  all.push_back(d);
  WeightSpec k = weight(Shape::custom, 0.25);
  k.inertia = 3e-5;
  d.links[1].weight = k;
  all.push_back(d);
  for (const Description& x : all) {
    const json j = to_json(x);
    CHECK(same(parse_model(j), x));
    CHECK(same(parse_model(parse_json(j.dump())), x));  // through the text, every bit
    CHECK(same(parse_model(parse_json(j.dump(2))), x));
  }
}

TEST_CASE("json: load_model names the file") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string path = ipend::test::temp_path("model.json");
  const auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  const auto error = [&](const std::string& p) {
    try {
      load_model(p);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  write(R"({"cart": {"mass": 1.5},
  "links": [{"mass": 0.5, "length": 0.5}, {"mass": -0.2, "length": 0.75}]})");
  CHECK(error(path) == path + ": links[1].mass: must be > 0, got -0.2");
  write("{\"cart\": {\"mass\": 1.5},\n  \"links\": [}");
  CHECK(error(path).rfind(path + ": invalid JSON at line 2, column 13: ", 0) == 0);
  write(R"({"cart": {"mass": 1.5}, "links": [{"mass": 0.5, "length": 0.5}]})");
  CHECK(load_model(path).links.size() == 1);
  std::remove(path.c_str());
  CHECK(error(path) == path + ": cannot open");
  CHECK(error(dir.string()) == dir.string() + ": cannot open (is a directory)");
}

namespace {

Description example(const char* name) {
  return load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name);
}

/// The numbers of a uniform-rod link, compared with docs/MODEL.md / the published source.
void check_rod(const LinkSpec& l, double mass, double length, double damping) {
  CHECK(l.mass == mass);
  CHECK(l.length == length);
  CHECK(l.damping == damping);
  CHECK(!l.com);
  CHECK(!l.inertia);
}

}  // namespace

TEST_CASE("json: every example model loads") {
  int count = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(IPEND_SOURCE_DIR) + "/examples/models")) {
    if (entry.path().extension() != ".json") continue;
    INFO(entry.path().string());
    CHECK_NOTHROW(Model<double>(load_model(entry.path().string())));
    ++count;
  }
  CHECK(count >= 9);
}

TEST_CASE("json: the example models hold the numbers of their sources") {
  // docs/MODEL.md §9 single.
  Description d = example("single.json");
  CHECK(d.gravity == 9.81);
  CHECK(d.frame.reference == Reference::top);
  CHECK(d.frame.direction == Direction::cw);
  CHECK(d.angles == Angles::absolute);
  CHECK(d.friction == Friction::relative);
  CHECK(!d.simplified);
  CHECK(d.input == Input::force);
  CHECK(d.cart.mass == 0.5);
  CHECK(d.cart.damping == 0.5);
  REQUIRE(d.links.size() == 1);
  check_rod(d.links[0], 0.2, 0.5, 0.005);
  CHECK(d.links[0].weight.shape == Shape::none);

  // docs/MODEL.md §9 double and its three weights on link 2.
  for (const char* name :
       {"double.json", "double_sphere.json", "double_cylinder.json", "double_ring.json"}) {
    INFO(name);
    d = example(name);
    CHECK(d.gravity == 9.81);
    CHECK(d.cart.mass == 1.5);
    CHECK(d.cart.damping == 0.5);
    REQUIRE(d.links.size() == 2);
    check_rod(d.links[0], 0.5, 0.5, 0.05);
    check_rod(d.links[1], 0.75, 0.75, 0.05);
    CHECK(d.links[0].weight.shape == Shape::none);
    const WeightSpec& w = d.links[1].weight;
    CHECK(!w.position);
    if (std::string(name) == "double.json") {
      CHECK(w.shape == Shape::none);
      continue;
    }
    CHECK(w.mass == 0.25);
    if (std::string(name) == "double_sphere.json") {
      CHECK(w.shape == Shape::sphere);
      CHECK(w.radius == 0.05);
      CHECK(weight_inertia(w) == doctest::Approx(0.4 * 0.25 * 0.05 * 0.05).epsilon(1e-15));
    } else if (std::string(name) == "double_cylinder.json") {
      CHECK(w.shape == Shape::cylinder);
      CHECK(w.radius == 0.05);
      CHECK(w.height == 0.1);
      CHECK(w.axis == Axis::normal);
      CHECK(weight_inertia(w) == doctest::Approx(0.5 * 0.25 * 0.05 * 0.05).epsilon(1e-15));
    } else {
      CHECK(w.shape == Shape::ring);
      CHECK(w.inner_radius == 0.04);
      CHECK(w.outer_radius == 0.06);
      CHECK(weight_inertia(w) ==
            doctest::Approx(0.5 * 0.25 * (0.04 * 0.04 + 0.06 * 0.06)).epsilon(1e-15));
    }
  }

  // docs/MODEL.md §8: Bogdanov's set, no friction; the same description as tests/support.hpp's.
  d = example("bogdanov.json");
  CHECK(d.cart.mass == 1.5);
  CHECK(d.cart.damping == 0.0);
  REQUIRE(d.links.size() == 2);
  check_rod(d.links[0], 0.5, 0.5, 0.0);
  check_rod(d.links[1], 0.75, 0.75, 0.0);
  CHECK(same(d, bogdanov()));

  // Gymnasium CartPole: masscart 1.0, masspole 0.1, length 0.5 (half the pole), gravity 9.8.
  d = example("cartpole_gymnasium.json");
  CHECK(d.gravity == 9.8);
  CHECK(d.cart.mass == 1.0);
  CHECK(d.cart.damping == 0.0);
  REQUIRE(d.links.size() == 1);
  check_rod(d.links[0], 0.1, 2 * 0.5, 0.0);

  // Quanser IP02 (config_ip02.m, load WEIGHT) with the long pendulum (SIP manual, Table 6).
  d = example("quanser_ip02.json");
  CHECK(d.frame.reference == Reference::top);
  CHECK(d.frame.direction == Direction::ccw);
  CHECK(d.cart.mass == doctest::Approx(0.57 + 0.37).epsilon(1e-15));
  CHECK(d.cart.damping == 5.4);
  REQUIRE(d.links.size() == 1);
  CHECK(d.links[0].mass == 0.230);
  CHECK(d.links[0].length == 0.6413);
  CHECK(*d.links[0].com == 0.3302);
  CHECK(*d.links[0].inertia == 7.88e-3);
  CHECK(d.links[0].damping == 0.0024);
  // The published inertia is that of a uniform rod of the full length, to 3 digits.
  CHECK(*d.links[0].inertia == doctest::Approx(0.230 * 0.6413 * 0.6413 / 12).epsilon(1e-3));

  d = example("chain10.json");
  CHECK(d.cart.mass == 1.0);
  REQUIRE(d.links.size() == 10);
  for (const LinkSpec& l : d.links) check_rod(l, 0.1, 0.1, 0.001);
}
