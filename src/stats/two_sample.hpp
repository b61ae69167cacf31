#pragma once
// Two-sample statistics for comparing the fast physics model with the reference (bench/validate_fast.cpp and
// tests/physics/fast_model_test.cpp): Welch's t test with its 95 % interval, Hedges' g, the Mann-Whitney U
// test (normal approximation, mid-ranks, tie-corrected variance, continuity correction) and Holm's
// correction. Header-only, no dependencies.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace modloco::stats {

inline double mean(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

/// sample variance (n - 1)
inline double var(const std::vector<double>& x) {
  const double m = mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return s / static_cast<double>(x.size() - 1);
}

/// continued fraction of the regularised incomplete beta function (modified Lentz)
inline double betacf(double a, double b, double x) {
  const double tiny = 1e-300;
  double c = 1, d = 1 - (a + b) * x / (a + 1);
  if (std::abs(d) < tiny) d = tiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= 300; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a - 1 + m2) * (a + m2));
    d = 1 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + 1 + m2));
    d = 1 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1) < 1e-14) break;
  }
  return h;
}

/// regularised incomplete beta I_x(a, b)
inline double betai(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  const double lbt =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log(1 - x);
  const double bt = std::exp(lbt);
  if (x < (a + 1) / (a + b + 2)) return bt * betacf(a, b, x) / a;
  return 1 - bt * betacf(b, a, 1 - x) / b;
}

/// two-sided p of Student's t with nu degrees of freedom
inline double t_p(double t, double nu) {
  return betai(nu / 2, 0.5, nu / (nu + t * t));
}

/// the t with two-sided p (0.05: the 95 % quantile), by bisection
inline double t_crit(double nu, double p = 0.05) {
  double lo = 0, hi = 1000;
  for (int i = 0; i < 200; ++i) {
    const double mid = (lo + hi) / 2;
    (t_p(mid, nu) > p ? lo : hi) = mid;
  }
  return (lo + hi) / 2;
}

/// two-sided p of a standard normal deviate
inline double normal_p(double z) {
  return std::erfc(std::abs(z) / std::sqrt(2.0));
}

/// one comparison of a metric between the reference (r) and the fast model (f)
struct Comparison {
  std::size_t n_ref = 0, n_fast = 0;
  double m_ref = 0, sd_ref = 0, m_fast = 0, sd_fast = 0;
  double diff = 0, ci_lo = 0, ci_hi = 0;  ///< fast - reference, Welch 95 % interval
  double g = 0;                  ///< Hedges' g (difference over the pooled sd, small-sample corrected)
  double p_welch = 1, p_mw = 1;  ///< two-sided p of Welch's t and of Mann-Whitney's U
  double p_welch_holm = 1, p_mw_holm = 1;  ///< after Holm's correction over a family (holm())
};

/// both samples need two values at least
inline Comparison compare(const std::vector<double>& r, const std::vector<double>& f) {
  Comparison t;
  t.n_ref = r.size();
  t.n_fast = f.size();
  t.m_ref = mean(r);
  t.m_fast = mean(f);
  const double vr = var(r), vf = var(f);
  t.sd_ref = std::sqrt(vr);
  t.sd_fast = std::sqrt(vf);
  const double nr = static_cast<double>(r.size()), nf = static_cast<double>(f.size());
  t.diff = t.m_fast - t.m_ref;
  const double se2 = vr / nr + vf / nf;
  if (se2 > 0) {
    const double se = std::sqrt(se2);
    const double nu = se2 * se2 / ((vr / nr) * (vr / nr) / (nr - 1) + (vf / nf) * (vf / nf) / (nf - 1));
    t.p_welch = t_p(t.diff / se, nu);
    const double q = t_crit(nu);
    t.ci_lo = t.diff - q * se;
    t.ci_hi = t.diff + q * se;
  } else {
    t.p_welch = t.diff == 0 ? 1 : 0;
    t.ci_lo = t.ci_hi = t.diff;
  }
  const double pooled = std::sqrt(((nr - 1) * vr + (nf - 1) * vf) / (nr + nf - 2));
  const double j = 1 - 3 / (4 * (nr + nf) - 9);
  t.g = pooled > 0 ? j * t.diff / pooled : 0;
  std::vector<std::pair<double, int>> all;
  for (double v : r) all.emplace_back(v, 0);
  for (double v : f) all.emplace_back(v, 1);
  std::sort(all.begin(), all.end());
  const double n = nr + nf;
  double rank_fast = 0, ties = 0;
  for (std::size_t i = 0; i < all.size();) {
    std::size_t k = i;
    while (k < all.size() && all[k].first == all[i].first) ++k;
    const double mid = (static_cast<double>(i + 1) + static_cast<double>(k)) / 2;
    const double count = static_cast<double>(k - i);
    ties += count * count * count - count;
    for (std::size_t m = i; m < k; ++m)
      if (all[m].second == 1) rank_fast += mid;
    i = k;
  }
  const double u = rank_fast - nf * (nf + 1) / 2;
  const double mu = nr * nf / 2;
  const double sigma2 = nr * nf / 12 * ((n + 1) - ties / (n * (n - 1)));
  if (sigma2 > 0) {
    const double z = (std::abs(u - mu) - 0.5) / std::sqrt(sigma2);
    t.p_mw = z <= 0 ? 1 : normal_p(z);
  }
  return t;
}

/// Holm's step-down correction of the p values `p` of a family, written to `out`
inline void holm(std::vector<Comparison>& family, double Comparison::*p, double Comparison::*out) {
  std::vector<std::size_t> idx(family.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(),
            [&](std::size_t a, std::size_t b) { return family[a].*p < family[b].*p; });
  double running = 0;
  const double m = static_cast<double>(family.size());
  for (std::size_t k = 0; k < idx.size(); ++k) {
    running = std::max(running, std::min(1.0, (m - static_cast<double>(k)) * (family[idx[k]].*p)));
    family[idx[k]].*out = running;
  }
}

}  // namespace modloco::stats
