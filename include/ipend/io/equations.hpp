// SPDX-License-Identifier: MIT
#pragma once

/// The equations of motion as text: plain text, LaTeX, MATLAB/Octave, C99 and Python, for any n,
/// frame, angle convention, friction, weight, the simplified model and the acceleration input,
/// without a computer algebra system (docs/EQUATIONS.md). The Lagrangian of lagrangian_form.hpp in
/// absolute angles φ, with m the total mass and β_j, α_j of Model::beta/alpha,
///   M_φ,00 = m, M_φ,0j = β_j cos φ_j, M_φ,jj = α_j, M_φ,jk = L_min(j,k) β_max(j,k) cos(φ_j − φ_k),
///   h_φ,0 = −Σ_j β_j sin φ_j φ̇_j² + δ_0 ẋ,
///   h_φ,j = Σ_{k≠j} L_min β_max sin(φ_j − φ_k) φ̇_k² − g β_j sin φ_j + ∂D/∂φ̇_j,
/// is mapped term by term to the user's coordinates q (φ_j = φ_ref + s a_j, a_j = θ_j or
/// Σ_{k≤j} θ_k; cos φ_j, sin φ_j become ±cos a_j or ±sin a_j), M_q = Eᵀ M_φ E, h_q = Eᵀ h_φ, and
/// equal terms are collected. Each row reads Σ_k M_ik q̈_k + h_i = Q_i, Q = (F, 0, …, 0).
///
/// The pieces are in ipend/io/equations/: terms.hpp (the term algebra), model_terms.hpp (the
/// model's parameters, M_φ and h_φ with the friction terms, the map to q), writer.hpp (terms as
/// text in a format's notation), and one printer per format: document.hpp (text and LaTeX),
/// octave.hpp, c.hpp and python.hpp, with code_notation.hpp for what the three code formats share.

#include <algorithm>
#include <cctype>
#include <string>

#include "ipend/core/check.hpp"
#include "ipend/io/equations/c.hpp"
#include "ipend/io/equations/document.hpp"
#include "ipend/io/equations/model_terms.hpp"
#include "ipend/io/equations/octave.hpp"
#include "ipend/io/equations/python.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

enum class EquationFormat { text, latex, octave, c, python };

inline const char* to_string(EquationFormat f) {
  switch (f) {
    case EquationFormat::text:
      return "text";
    case EquationFormat::latex:
      return "latex";
    case EquationFormat::octave:
      return "octave";
    case EquationFormat::c:
      return "c";
    case EquationFormat::python:
      return "python";
  }
  return "?";
}

inline EquationFormat parse_equation_format(const std::string& text,
                                            const std::string& field = "format") {
  static constexpr EquationFormat all[] = {EquationFormat::text, EquationFormat::latex,
                                           EquationFormat::octave, EquationFormat::c,
                                           EquationFormat::python};
  return detail::parse_enum(field, text, all);
}

struct EquationOptions {
  EquationFormat format = EquationFormat::text;
  /// Parameters as symbols (m₀, δ₀, m_i, L_i, l_i, J_i, δ_i, weights, g) instead of numbers.
  bool symbolic = false;
  /// Function name of the code formats (a C/Octave/Python identifier).
  std::string name = "ipend_dynamics";
  /// LaTeX only: a complete document instead of a fragment.
  bool standalone = false;
};

/// Links up to which text and LaTeX print the Euler–Lagrange equations written out next to the
/// matrix form; above, only the matrix form's entries (the same terms, printed once).
inline constexpr int equations_written_out_max_links = 6;
/// Relative angles: up to this n the entries are written out in θ (M_q = Eᵀ M_φ E expanded has
/// O(n⁴) terms: 3.4 MB at n = 20); above, the output gives the O(n²) entries P = M_φ and
/// G = h_φ in the absolute link angles and the map M = Eᵀ P E, h = Eᵀ G (code applies it).
inline constexpr int equations_relative_expanded_max_links = 4;

namespace detail::eq {

/// True for a C/Octave/Python identifier.
inline bool identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
  });
}

}  // namespace detail::eq

/// The equations of motion of `model` as text in `options.format` (docs/EQUATIONS.md): one
/// Euler–Lagrange equation per coordinate, Σ_k M_ik q̈_k + h_i = Q_i, and the matrix form's entries
/// (text, latex), or code computing (M, h, q̈) at (q, q̇, u) (octave, c, python). Throws
/// InvalidArgument("name: ...") for a name that is not an identifier and
/// InvalidArgument("standalone: ...") for `standalone` with another format than latex (an option
/// that does not apply is an error, not ignored).
inline std::string equations(const Model<double>& model, const EquationOptions& options = {}) {
  if (!detail::eq::identifier(options.name))
    detail::fail("name", "must be an identifier (letters, digits, _), got '" +
                             detail::shown(options.name) + "'");
  if (options.standalone && options.format != EquationFormat::latex)
    detail::fail("standalone", std::string("applies to the latex format only (a complete "
                                           "document), got format ") +
                                   to_string(options.format));
  const bool factored =
      !model.uses_absolute_angles() && model.links() > equations_relative_expanded_max_links;
  const bool written_out = model.links() <= equations_written_out_max_links;
  const detail::eq::ModelTerms terms(model, options.symbolic, factored);
  switch (options.format) {
    case EquationFormat::text:
      return detail::eq::text_document(terms, written_out);
    case EquationFormat::latex:
      return detail::eq::latex_document(terms, options.standalone, written_out);
    case EquationFormat::octave:
      return detail::eq::octave_function(terms, options.name);
    case EquationFormat::c:
      return detail::eq::c_header(terms, options.name);
    case EquationFormat::python:
      return detail::eq::python_module(terms);
  }
  return {};
}

}  // namespace ipend
