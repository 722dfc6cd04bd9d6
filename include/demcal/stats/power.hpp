// Power of the t test of one effect, and the replicates a two-level screening design needs for it.
// Noncentral t: T' = (Z + λ)/√(V/ν), Z standard normal, V ~ χ²(ν), so
//   P(T' ≤ t) = ∫₀^∞ Φ(t·√(v/ν) − λ) f_χ²(v; ν) dv,   power = P(T' > t_c) + P(T' < −t_c), t_c = t_{1−α/2, ν}.
// A two-level design of N runs at ±1 in every factor, each run replicated r times, with c centre runs
// per replicate and k factors in a first-order model: effect = ȳ₊ − ȳ₋ with se = 2σ/√(N·r),
// ν = (N + c)·r − k − 1, λ = δ/se for a true effect δ [response units].
#pragma once

namespace demcal::stats {

double noncentral_t_cdf(double t, double df, double ncp);
// P(|T'| > t_{1−α/2, df}) for noncentrality ncp: the power of a two-sided level-α t test.
double t_test_power(double ncp, double df, double alpha);

struct ScreeningDesignSize {
  int factorial_runs = 12;  // N: runs with every factor at ±1 (a Plackett–Burman design's runs)
  int centre_runs = 1;      // c: centre runs per replicate
  int factors = 7;          // k
};

struct ScreeningPower {
  int replicates = 1;             // r
  double df = 0;                  // ν of the effects' t tests
  double se_effect = 0;           // 2σ/√(N·r), response units
  double power = 0;               // of detecting an effect δ at level α
  double detectable_effect = 0;   // the δ detected with the asked power (same units)
};

// The design's power with r replicates; InputError naming the argument for sd ≤ 0, r < 1 or ν < 1.
ScreeningPower screening_power(const ScreeningDesignSize& d, int replicates, double effect, double sd, double alpha,
                               double target_power);
// The fewest replicates in [1, max_replicates] whose power reaches target_power; max_replicates when
// none does (its ScreeningPower then says how far short it falls).
ScreeningPower replicates_for_power(const ScreeningDesignSize& d, double effect, double sd, double alpha, double target_power,
                                    int max_replicates);

}  // namespace demcal::stats
