#include "demcal/doe/coding.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <set>

#include "demcal/core/error.hpp"

namespace demcal::doe {

using core::InputError;

bool operator==(const Factor& a, const Factor& b) {
  return a.name == b.name && a.low == b.low && a.high == b.high && a.unit == b.unit;
}

void validate_factor(const Factor& factor, std::string_view field) {
  const std::string f(field);
  if (factor.name.empty()) throw InputError(f + ".name", "must be a non-empty string");
  if (!std::isfinite(factor.low))
    throw InputError(f + ".low", fmt::format("must be a finite number, got {}", factor.low));
  if (!std::isfinite(factor.high))
    throw InputError(f + ".high", fmt::format("must be a finite number, got {}", factor.high));
  if (!(factor.low < factor.high))
    throw InputError(f + ".high",
                     fmt::format("must be greater than low = {}, got {}", factor.low, factor.high));
}

void validate_factors(const std::vector<Factor>& factors, std::string_view field) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < factors.size(); ++i) {
    const std::string f = fmt::format("{}[{}]", field, i);
    validate_factor(factors[i], f);
    if (!seen.insert(factors[i].name).second)
      throw InputError(f + ".name", fmt::format("duplicate factor name '{}'; names must be unique",
                                                factors[i].name));
  }
}

Coding::Coding(std::vector<Factor> factors) : factors_(std::move(factors)) {
  validate_factors(factors_);
}

std::vector<std::string> Coding::names() const {
  std::vector<std::string> out;
  out.reserve(factors_.size());
  for (const auto& f : factors_) out.push_back(f.name);
  return out;
}

std::size_t Coding::index_of(std::string_view name) const {
  for (std::size_t i = 0; i < factors_.size(); ++i)
    if (factors_[i].name == name) return i;
  throw InputError(std::string(name), fmt::format("unknown factor; known factors are {}", names()));
}

double Coding::centre(std::size_t i) const {
  const Factor& f = factor(i);
  return 0.5 * (f.low + f.high);
}

double Coding::half_range(std::size_t i) const {
  const Factor& f = factor(i);
  return 0.5 * (f.high - f.low);
}

double Coding::to_coded(std::size_t i, double natural) const {
  return (natural - centre(i)) / half_range(i);
}

double Coding::to_natural(std::size_t i, double coded) const {
  // A coded ±1 or 0 reached by sums of steps carries round-off (−1 + 2.8e−17): it means the bound or
  // the centre itself, which a report should print and a run should use exactly (a surface energy
  // of 0, not 2.8e−17 J/m²).
  constexpr double snap = 1e-12;
  if (std::abs(coded + 1) < snap) return factor(i).low;
  if (std::abs(coded - 1) < snap) return factor(i).high;
  if (std::abs(coded) < snap) return centre(i);
  return centre(i) + half_range(i) * coded;
}

namespace {

void require_columns(std::string_view what, Eigen::Index cols, std::size_t k) {
  if (cols != static_cast<Eigen::Index>(k))
    throw InputError(std::string(what),
                     fmt::format("needs one column (entry) per factor: {}, got {}", k, cols));
}

template <typename Convert>
Eigen::MatrixXd map_entries(const Eigen::MatrixXd& m, Convert convert) {
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      out(r, c) = convert(static_cast<std::size_t>(c), m(r, c));
  return out;
}

}  // namespace

Eigen::MatrixXd Coding::to_coded(const Eigen::MatrixXd& natural) const {
  require_columns("natural matrix", natural.cols(), size());
  return map_entries(natural, [this](std::size_t i, double v) { return to_coded(i, v); });
}

Eigen::MatrixXd Coding::to_natural(const Eigen::MatrixXd& coded) const {
  require_columns("coded matrix", coded.cols(), size());
  return map_entries(coded, [this](std::size_t i, double v) { return to_natural(i, v); });
}

Eigen::VectorXd Coding::point_to_coded(const Eigen::VectorXd& natural) const {
  require_columns("natural point", natural.size(), size());
  return to_coded(Eigen::MatrixXd(natural.transpose())).row(0).transpose();
}

Eigen::VectorXd Coding::point_to_natural(const Eigen::VectorXd& coded) const {
  require_columns("coded point", coded.size(), size());
  return to_natural(Eigen::MatrixXd(coded.transpose())).row(0).transpose();
}

}  // namespace demcal::doe
