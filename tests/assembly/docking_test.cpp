// The three docking tests at each boundary (seed §2.2.2): d <= d_max, l <= l_max, |delta - pi| < delta_max.
#include <gtest/gtest.h>

#include "modloco/docking.hpp"

using namespace modloco;

namespace {
DockParams seed_params() { return DockParams{}; }  // 0.24 cm, 0.4 cm, 7 deg
const Vec3 kN1{1, 0, 0};
Vec3 facing(double angle_from_antiparallel) {
  // normal of face 2 rotated by `angle` away from -n1, in the x-y plane
  return {-std::cos(angle_from_antiparallel), std::sin(angle_from_antiparallel), 0};
}
}  // namespace

TEST(Docking, PerfectlyFacingIsAccepted) {
  const DockMeasure m = measure_docking({0, 0, 0}, kN1, {0, 0, 0}, {-1, 0, 0}, seed_params());
  EXPECT_NEAR(m.d, 0, 1e-15);
  EXPECT_NEAR(m.l, 0, 1e-15);
  EXPECT_NEAR(m.delta, kPi, 1e-12);
  EXPECT_TRUE(m.accepted());
}

TEST(Docking, NormalOffsetBoundary) {
  const double dmax = 0.0024;
  EXPECT_TRUE(measure_docking({0, 0, 0}, kN1, {dmax * (1 - 1e-9), 0, 0}, {-1, 0, 0}, seed_params()).d_ok);
  EXPECT_TRUE(measure_docking({0, 0, 0}, kN1, {dmax, 0, 0}, {-1, 0, 0}, seed_params()).d_ok);  // d <= d_max
  const DockMeasure out = measure_docking({0, 0, 0}, kN1, {dmax * (1 + 1e-9), 0, 0}, {-1, 0, 0}, seed_params());
  EXPECT_FALSE(out.d_ok);
  EXPECT_TRUE(out.l_ok);
  EXPECT_TRUE(out.delta_ok);
  EXPECT_FALSE(out.accepted());
  // penetration (negative d) passes the first test
  EXPECT_TRUE(measure_docking({0, 0, 0}, kN1, {-0.001, 0, 0}, {-1, 0, 0}, seed_params()).d_ok);
}

TEST(Docking, LateralOffsetBoundary) {
  const double lmax = 0.004;
  for (const Vec3 dir : {Vec3{0, 1, 0}, Vec3{0, 0, -1}, Vec3{0, 0.6, 0.8}}) {
    const DockMeasure in = measure_docking({0, 0, 0}, kN1, (lmax * (1 - 1e-9)) * dir + Vec3{0.001, 0, 0},
                                           {-1, 0, 0}, seed_params());
    EXPECT_TRUE(in.accepted()) << in.l;
    EXPECT_NEAR(in.l, lmax, 1e-9);
    const DockMeasure out = measure_docking({0, 0, 0}, kN1, (lmax * (1 + 1e-9)) * dir, {-1, 0, 0}, seed_params());
    EXPECT_FALSE(out.l_ok);
    EXPECT_TRUE(out.d_ok);
    EXPECT_FALSE(out.accepted());
  }
}

TEST(Docking, AngleBoundary) {
  const double dmax = 7 * kPi / 180;
  EXPECT_TRUE(measure_docking({0, 0, 0}, kN1, {0, 0, 0}, facing(dmax - 1e-6), seed_params()).delta_ok);
  // |delta - pi| < delta_max is strict
  const DockMeasure out = measure_docking({0, 0, 0}, kN1, {0, 0, 0}, facing(dmax + 1e-6), seed_params());
  EXPECT_FALSE(out.delta_ok);
  EXPECT_TRUE(out.d_ok && out.l_ok);
  // faces pointing the same way (delta = 0) never dock
  EXPECT_FALSE(measure_docking({0, 0, 0}, kN1, {0, 0, 0}, kN1, seed_params()).delta_ok);
}

TEST(Docking, ParametersAreHonoured) {
  DockParams loose;
  loose.d_max_cm = 0.5;
  loose.l_max_cm = 1.0;
  loose.delta_max_deg = 20;
  const DockMeasure m = measure_docking({0, 0, 0}, kN1, {0.004, 0.009, 0}, facing(19 * kPi / 180), loose);
  EXPECT_TRUE(m.accepted());
  EXPECT_FALSE(measure_docking({0, 0, 0}, kN1, {0.004, 0.009, 0}, facing(19 * kPi / 180), seed_params()).accepted());
}
