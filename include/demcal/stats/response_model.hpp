// Polynomial response models built from terms, fitted by least squares with a rank-revealing QR.
// y = b0 + Σ b_i x_i + Σ_{i<j} b_ij x_i x_j + Σ b_ii x_i² (+ b_c·[x is a centre point]),
// solved as min ‖X b − y‖² with Eigen's ColPivHouseholderQR; x in coded units.
#pragma once
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace demcal::stats {

enum class ModelOrder { linear, interaction, quadratic };
// "linear" | "interaction" | "quadratic"; throws InputError naming `field` otherwise.
ModelOrder parse_model_order(const std::string& text, const std::string& field);

// One model term: the product of the listed factors (empty = intercept; {i,i} = x_i²), or the
// centre-point indicator that separates curvature from error in a two-level design with centres.
struct Term {
  std::vector<int> factors;
  bool curvature = false;

  bool is_intercept() const { return factors.empty() && !curvature; }
  double evaluate(const Eigen::VectorXd& x, double centre_tolerance = 1e-9) const;
  bool operator==(const Term&) const = default;
};

class ResponseModel {
public:
  ResponseModel(std::vector<std::string> factor_names, std::vector<Term> terms);
  // Intercept plus the terms of the order, in the usual order: linear, interactions, squares.
  static ResponseModel of_order(std::vector<std::string> factor_names, ModelOrder order);

  const std::vector<std::string>& factor_names() const { return factor_names_; }
  const std::vector<Term>& terms() const { return terms_; }
  int factor_count() const { return static_cast<int>(factor_names_.size()); }
  int term_count() const { return static_cast<int>(terms_.size()); }
  // Term names as RSM users read them: "B", "BC", "B^2" (":" joins multi-letter names).
  std::string term_name(int term) const;
  int find_term(const Term& t) const;  // -1 if absent

  Eigen::MatrixXd model_matrix(const Eigen::MatrixXd& x) const;
  Eigen::RowVectorXd model_row(const Eigen::VectorXd& x) const;
  // A model with one term removed (for partial sums of squares).
  ResponseModel without_term(int term) const;

private:
  std::vector<std::string> factor_names_;
  std::vector<Term> terms_;
};

struct FitOptions {
  // A rank-deficient model matrix is an error by default; when allowed, the aliased terms are
  // listed in FittedModel::aliased_terms, get NaN coefficients and the rest is fitted.
  bool allow_aliased = false;
};

struct FittedModel {
  ResponseModel model;
  Eigen::MatrixXd x;               // runs × factors, coded
  Eigen::VectorXd y;
  Eigen::VectorXd coefficients;    // one per term, NaN for aliased terms
  Eigen::VectorXd standard_errors; // NaN where undefined (aliased, or no residual df)
  std::vector<int> aliased_terms;
  Eigen::VectorXd fitted, residuals, leverage;  // leverage = diagonal of the hat matrix
  int rank = 0;
  double sse = 0;                  // residual sum of squares
  int df_residual = 0;
  Eigen::MatrixXd covariance;      // Cov(b) = MS_E·(XᵀX)⁻¹ over the estimable terms (0 for aliased ones)

  int runs() const { return static_cast<int>(y.size()); }
  double predict(const Eigen::VectorXd& x) const;
  // Standard error of the fitted mean at x, √(x_rowᵀ Cov(b) x_row); NaN without residual df.
  double prediction_se(const Eigen::VectorXd& x) const;
  // ∂ŷ/∂x_i at x (coded units), from the terms' exact derivatives.
  Eigen::VectorXd gradient(const Eigen::VectorXd& x) const;
  // Coefficient of a term, 0 if the model lacks it.
  double coefficient(const Term& t) const;
};

// Validates shapes, finiteness and run count; throws InputError naming the problem.
FittedModel fit(const ResponseModel& model, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                const FitOptions& options = {});

// ---- second-order structure: y = b0 + xᵀb + xᵀBx ----
struct QuadraticForm {
  double b0 = 0;
  Eigen::VectorXd b;
  Eigen::MatrixXd B;  // symmetric, B_ii = b_ii, B_ij = b_ij / 2
};
QuadraticForm quadratic_form(const FittedModel& fm);

enum class StationaryNature { maximum, minimum, saddle, ridge };
struct CanonicalAnalysis {
  Eigen::VectorXd stationary_point;   // coded, xs = −½ B⁻¹ b
  double stationary_response = 0;
  Eigen::VectorXd eigenvalues;        // ascending
  Eigen::MatrixXd eigenvectors;       // columns
  StationaryNature nature = StationaryNature::saddle;
  bool inside_design_region = false;  // all |xs_i| ≤ 1
};
const char* to_string(StationaryNature n);
// ridge_tolerance: |λ| below this fraction of max|λ| counts as zero (a ridge).
CanonicalAnalysis canonical_analysis(const FittedModel& fm, double ridge_tolerance = 1e-6);

// Coefficients in natural units, from x_i = (ξ_i − centre_i) / half_range_i expanded exactly.
struct NaturalTerm {
  std::vector<int> factors;  // as Term::factors
  double coefficient = 0;
};
std::vector<NaturalTerm> natural_coefficients(const FittedModel& fm,
                                              const Eigen::VectorXd& centre,
                                              const Eigen::VectorXd& half_range);

}  // namespace demcal::stats
