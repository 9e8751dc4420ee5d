// SPDX-License-Identifier: MIT
#pragma once

/// Animations of a recorded run: the run read from CSV, resampled at a fixed frame rate, the
/// cart and links drawn to scale in every frame, as a gnuplot script for its `gif animate`
/// terminal (`ipend animate`, docs/SIMULATION.md). Eigen only; not included by ipend.hpp.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <istream>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>

#include "ipend/core/check.hpp"
#include "ipend/io/csv.hpp"
#include "ipend/io/gnuplot_script.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/kinematics.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// A sampled run: strictly increasing times t_k [s] and the coordinates q(t_k) = (x, θ_1 … θ_n)
/// in the model's frame, one column per sample ((n + 1) × samples).
struct Motion {
  std::vector<double> t;
  Eigen::MatrixXd q;
};

/// How an animation plays and looks.
struct AnimationOptions {
  double fps = 25.0;   ///< frames per second of playback, in [0.01, 50]
  double speed = 1.0;  ///< run seconds per second of playback (> 0): 2 plays twice as fast
  int width = 640;     ///< GIF size [pixels], each in [64, 4096]
  int height = 360;
};

/// The columns a run CSV starts with for an n-link model: t, x, theta1 … thetaN.
inline std::vector<std::string> motion_columns(int links) {
  const std::vector<std::string> state = state_names(links);
  std::vector<std::string> c{"t"};
  c.insert(c.end(), state.begin(), state.begin() + links + 1);
  return c;
}

namespace detail {

inline void require_animation_options(const AnimationOptions& o) {
  if (!(o.fps >= 0.01 && o.fps <= 50.0))
    fail("fps",
         "must be in [0.01, 50] (GIF delays are whole hundredths of a second and viewers "
         "play delays under 2 as 10), got " +
             format_number(o.fps));
  if (!(o.speed > 0.0 && std::isfinite(o.speed)))
    fail("speed", "must be > 0, got " + format_number(o.speed));
  // The run time between frames, speed · delay / 100 (frame_times), must stay a number.
  if (!std::isfinite(o.speed * static_cast<double>(std::lround(100.0 / o.fps))))
    fail("speed",
         "is too large: the run time between frames overflows, got " + format_number(o.speed));
  if (o.width < 64 || o.width > 4096)
    fail("width", "must be in [64, 4096] pixels, got " + std::to_string(o.width));
  if (o.height < 64 || o.height > 4096)
    fail("height", "must be in [64, 4096] pixels, got " + std::to_string(o.height));
}

}  // namespace detail

/// Reads a run of an n-link model from CSV text (csv.hpp's dialect): a header whose first columns
/// are t,x,theta1…thetaN (as `ipend simulate` writes, or a plan with more columns after them; only
/// these are read), then one row per sample. Throws InvalidArgument naming `source`, the line and
/// the column: a header that does not start so ("run.csv: expected the header to start with
/// t,x,theta1 …"), a row with another field count, a field that is not a finite number
/// ("run.csv:4: theta1: 'nan' is not a finite number"), times that do not increase, no rows.
inline Motion read_motion(std::istream& in, int links, const std::string& source) {
  const std::vector<std::string> expected = motion_columns(links);
  const std::string what_expected = "expected the header to start with " +
                                    csv::join(expected, expected.size()) + " (a run of the " +
                                    std::to_string(links) + "-link model)";
  std::string line;
  long number = 0;
  if (!csv::next_line(in, line, number)) detail::fail(source, "empty file: " + what_expected);
  const std::vector<std::string> header = csv::split(line);
  bool ok = header.size() >= expected.size() &&
            std::equal(expected.begin(), expected.end(), header.begin());
  // A run of a model with more links starts the same way: its next column is theta{n+1}.
  if (ok && header.size() > expected.size() &&
      header[expected.size()] == "theta" + std::to_string(links + 1))
    ok = false;
  if (!ok)
    detail::fail(source, what_expected + ", got " +
                             csv::shown(csv::join(header, expected.size() + 1)) +
                             (header.size() > expected.size() + 1 ? ",..." : ""));
  const std::size_t read = expected.size();
  std::vector<double> t, q;
  while (csv::next_line(in, line, number)) {
    if (csv::blank(line)) continue;
    const std::vector<std::string> fields = csv::split(line);
    csv::require_fields(source, number, fields, header.size());
    for (std::size_t c = 0; c < read; ++c) {
      const double value = csv::number(source, number, expected[c], fields[c]);
      if (c == 0) {
        if (!t.empty() && !(value > t.back()))
          detail::fail(csv::where(source, number) + ": t",
                       "must be greater than the previous time " + format_number(t.back()) +
                           ", got " + format_number(value));
        t.push_back(value);
      } else {
        q.push_back(value);
      }
    }
  }
  if (in.bad()) detail::fail(source, "read error");
  if (t.empty()) detail::fail(source, "no samples after the header");
  Motion m;
  m.t = t;
  m.q = Eigen::Map<const Eigen::MatrixXd>(q.data(), links + 1, static_cast<Eigen::Index>(t.size()));
  return m;
}

/// q at time t, linear between the two samples around t; t must lie in [t_first, t_last].
inline Eigen::VectorXd interpolate(const Motion& m, double t) {
  detail::require_finite("t", t);
  if (m.t.empty() || m.q.cols() != static_cast<Eigen::Index>(m.t.size()))
    detail::fail("motion", "expected one column of q per time, got " + std::to_string(m.q.cols()) +
                               " for " + std::to_string(m.t.size()) + " times");
  if (t < m.t.front() || t > m.t.back())
    detail::fail("t", "must be within the run [" + format_number(m.t.front()) + ", " +
                          format_number(m.t.back()) + "], got " + format_number(t));
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(m.t.begin(), m.t.end(), t) -
                                                 m.t.begin());  // first time > t
  if (k == m.t.size()) return m.q.col(m.q.cols() - 1);
  const std::size_t a = k - 1;
  const double w = (t - m.t[a]) / (m.t[k] - m.t[a]);
  const Eigen::VectorXd r =
      (1.0 - w) * m.q.col(static_cast<Eigen::Index>(a)) + w * m.q.col(static_cast<Eigen::Index>(k));
  return r;
}

/// The GIF frame delay in hundredths of a second: 100 / fps, rounded to a whole number.
inline int frame_delay(const AnimationOptions& o) {
  detail::require_animation_options(o);
  return static_cast<int>(std::lround(100.0 / o.fps));
}

/// The run times of the frames: t_first, t_first + d·speed, … up to t_last, with d = delay / 100
/// the frame's display time. d = 1/fps when fps divides 100 (25, 50, 20, 10 …); otherwise the
/// frames follow the rounded delay, so that the GIF still plays at `speed` × real time.
inline std::vector<double> frame_times(const Motion& m, const AnimationOptions& o) {
  const int delay = frame_delay(o);
  if (m.t.empty()) detail::fail("motion", "no samples");
  const double step = o.speed * delay / 100.0, span = m.t.back() - m.t.front();
  const double intervals = std::floor(span / step * (1 + 1e-12) + 1e-9);
  if (intervals >= 100000.0)
    detail::fail("frames", "a run of " + format_number(span) + " s at fps " + format_number(o.fps) +
                               " and speed " + format_number(o.speed) + " needs " +
                               format_number(intervals + 1) +
                               " frames, at most 100000 (raise speed or lower fps)");
  const std::size_t count = static_cast<std::size_t>(intervals) + 1;
  std::vector<double> times(count);
  for (std::size_t k = 0; k < count; ++k)
    times[k] = std::min(m.t.front() + static_cast<double>(k) * step, m.t.back());
  return times;
}

/// What is drawn besides the links, in metres: the cart (a rectangle centred on the first pivot
/// (x, 0), width 0.3 and height 0.15 of the chain's length Σ L_i) and, per link with a weight
/// (1-based numbers in weighted_links), the weight's circle radius: the sphere's or cylinder's
/// radius, the ring's outer radius, 0.04 Σ L_i for a point or custom weight.
struct Scene {
  double cart_width = 0.0, cart_height = 0.0;
  std::vector<int> weighted_links;
  std::vector<double> weight_radii;
};

template <typename Scalar, int N>
Scene scene(const Model<Scalar, N>& model) {
  const Description& d = model.description();
  double reach = 0.0;
  for (const LinkSpec& l : d.links) reach += l.length;
  Scene s;
  s.cart_width = 0.3 * reach;
  s.cart_height = 0.15 * reach;
  for (int i = 1; i <= model.links(); ++i) {
    if (!model.has_weight(i)) continue;
    const WeightSpec& w = d.links[static_cast<std::size_t>(i - 1)].weight;
    double r = w.shape == Shape::ring ? w.outer_radius : w.radius;
    if (!(r > 0.0)) r = 0.04 * reach;
    s.weighted_links.push_back(i);
    s.weight_radii.push_back(r);
  }
  return s;
}

/// One frame in metres (y up, the first pivot at height 0): the run time, the chain's points
/// p_1 (on the cart) … p_{n+1} (the tip), 2 × (n + 1), and the centres of the weights of the
/// Scene's weighted links, 2 × their count; all from positions() (kinematics.hpp).
struct FrameGeometry {
  double t = 0.0;
  Eigen::Matrix2Xd chain;
  Eigen::Matrix2Xd weights;
};

template <typename Scalar, int N>
FrameGeometry frame_geometry(const Model<Scalar, N>& model, Data<Scalar, N>& data, double t,
                             const Eigen::VectorXd& q) {
  detail::require_vector("q", q, model.nv());
  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> qs = q.cast<Scalar>();
  positions(model, data, qs);
  FrameGeometry f;
  f.t = t;
  f.chain.resize(2, model.nv());
  for (int i = 0; i <= model.links(); ++i)
    f.chain.col(i) << value_of(data.pivots(0, i)), value_of(data.pivots(1, i));
  std::vector<int> weighted;
  for (int i = 1; i <= model.links(); ++i)
    if (model.has_weight(i)) weighted.push_back(i);
  f.weights.resize(2, static_cast<Eigen::Index>(weighted.size()));
  for (std::size_t k = 0; k < weighted.size(); ++k)
    f.weights.col(static_cast<Eigen::Index>(k)) << value_of(data.weights(0, weighted[k] - 1)),
        value_of(data.weights(1, weighted[k] - 1));
  return f;
}

/// Every frame of the animation of run m: frame_times, q by interpolate, then frame_geometry.
template <typename Scalar, int N>
std::vector<FrameGeometry> animation_frames(const Model<Scalar, N>& model, const Motion& m,
                                            const AnimationOptions& o) {
  if (m.q.rows() != model.nv())
    detail::fail("motion", "expected " + std::to_string(model.nv()) +
                               " coordinates per sample (x and one angle per link), got " +
                               std::to_string(m.q.rows()));
  Data<Scalar, N> data(model);
  std::vector<FrameGeometry> frames;
  for (double t : frame_times(m, o))
    frames.push_back(frame_geometry(model, data, t, interpolate(m, t)));
  return frames;
}

/// The fixed axes of an animation [m]: x from xmin to xmax, y from ymin to ymax.
struct Viewport {
  double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;
};

/// Axes that hold every chain point, weight circle and the cart of every frame with a margin of
/// 5 % of the larger extent, widened about their centre to width : height, so that one metre is
/// as many pixels across as up (links drawn to scale).
inline Viewport viewport(const Scene& s, const std::vector<FrameGeometry>& frames,
                         const AnimationOptions& o) {
  detail::require_animation_options(o);
  if (frames.empty()) detail::fail("frames", "expected at least one frame, got none");
  double x0 = frames[0].chain(0, 0), x1 = x0, y0 = -s.cart_height / 2, y1 = s.cart_height / 2;
  const auto take = [&](double x, double y, double r) {
    x0 = std::min(x0, x - r);
    x1 = std::max(x1, x + r);
    y0 = std::min(y0, y - r);
    y1 = std::max(y1, y + r);
  };
  for (const FrameGeometry& f : frames) {
    for (Eigen::Index i = 0; i < f.chain.cols(); ++i) take(f.chain(0, i), f.chain(1, i), 0.0);
    take(f.chain(0, 0) - s.cart_width / 2, 0.0, 0.0);
    take(f.chain(0, 0) + s.cart_width / 2, 0.0, 0.0);
    for (Eigen::Index k = 0; k < f.weights.cols(); ++k)
      take(f.weights(0, k), f.weights(1, k), s.weight_radii[static_cast<std::size_t>(k)]);
  }
  const double margin = std::max(0.05 * std::max(x1 - x0, y1 - y0), 1e-3);
  x0 -= margin;
  x1 += margin;
  y0 -= margin;
  y1 += margin;
  const double aspect = static_cast<double>(o.width) / o.height;
  if ((x1 - x0) / (y1 - y0) < aspect) {
    const double half = 0.5 * (y1 - y0) * aspect, c = 0.5 * (x0 + x1);
    x0 = c - half;
    x1 = c + half;
  } else {
    const double half = 0.5 * (x1 - x0) / aspect, c = 0.5 * (y0 + y1);
    y0 = c - half;
    y1 = c + half;
  }
  return {x0, x1, y0, y1};
}

/// A gnuplot script that writes the animation of run m to `gif_path` (empty: gnuplot's standard
/// output, as `ipend animate` uses it; a name with a control byte is refused) with the `gif
/// animate` terminal: one `plot` per frame (delay frame_delay(o), looping), fixed axes from
/// viewport(), the track (a horizontal line under the cart), the cart (a rectangle), the links
/// (thick lines, pivots as dots), the weights (filled circles to scale) and the time ("t = 1.23
/// s"). The data are inline (datablocks), so the script is the only file gnuplot reads.
template <typename Scalar, int N>
std::string gnuplot_animation(const Model<Scalar, N>& model, const Motion& m,
                              const AnimationOptions& o, const std::string& gif_path) {
  const std::vector<FrameGeometry> frames = animation_frames(model, m, o);
  const Scene s = scene(model);
  const Viewport v = viewport(s, frames, o);
  const auto num = [](double x) { return format_number(x); };
  std::string g;
  g += "# ipend animate: " + std::to_string(frames.size()) + " frames\n";
  g += "set terminal gif animate delay " + std::to_string(frame_delay(o)) + " loop 0 size " +
       std::to_string(o.width) + "," + std::to_string(o.height) + " font ',10'\n";
  g += detail::gnuplot_set_output(gif_path, "gif_path");
  g += "set lmargin at screen 0\nset rmargin at screen 1\nset bmargin at screen 0\n"
       "set tmargin at screen 1\nunset key\nunset tics\nunset border\n";
  g += "set xrange [" + num(v.xmin) + ":" + num(v.xmax) + "]\n";
  g += "set yrange [" + num(v.ymin) + ":" + num(v.ymax) + "]\n";
  const double track = -s.cart_height / 2;
  g += "set arrow 1 from " + num(v.xmin) + "," + num(track) + " to " + num(v.xmax) + "," +
       num(track) + " nohead lw 2 lc rgb '#808080' back\n";
  g += "$chain << EOD\n";
  for (const FrameGeometry& f : frames) {
    for (Eigen::Index i = 0; i < f.chain.cols(); ++i)
      g += num(f.chain(0, i)) + " " + num(f.chain(1, i)) + "\n";
    g += "\n\n";
  }
  g += "EOD\n";
  const bool weights = !s.weighted_links.empty();
  if (weights) {
    g += "$weights << EOD\n";
    for (const FrameGeometry& f : frames) {
      for (Eigen::Index k = 0; k < f.weights.cols(); ++k)
        g += num(f.weights(0, k)) + " " + num(f.weights(1, k)) + " " +
             num(s.weight_radii[static_cast<std::size_t>(k)]) + "\n";
      g += "\n\n";
    }
    g += "EOD\n";
  }
  char label[64];
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const FrameGeometry& f = frames[k];
    const double x = f.chain(0, 0);
    g += "set object 1 rect from " + num(x - s.cart_width / 2) + "," + num(-s.cart_height / 2) +
         " to " + num(x + s.cart_width / 2) + "," + num(s.cart_height / 2) +
         " fs solid 1 noborder fc rgb '#4682b4' back\n";
    std::snprintf(label, sizeof label, "t = %.2f s", f.t);
    g += "set label 1 '" + std::string(label) + "' at graph 0.02, graph 0.94 front\n";
    const std::string index = " index " + std::to_string(k);
    g += "plot $chain" + index + " using 1:2 with linespoints lw 5 pt 7 ps 1 lc rgb '#202020'";
    if (weights)
      g += ", $weights" + index + " using 1:2:3 with circles fs solid 1 noborder lc rgb '#c03030'";
    g += "\n";
  }
  g += "set output\n";
  return g;
}

}  // namespace ipend
