#include <gtest/gtest.h>

#include "modloco/module.hpp"
#include "modloco/wander.hpp"

using namespace modloco;

TEST(Module, MassIsTwentyFourGrams) {
  EXPECT_NEAR(body_mass(ModuleParams{}), 0.024, 1e-12);
}

TEST(Module, EightNamedFacesFiveShortThreeLong) {
  const ModuleParams m;
  int on_short = 0, on_long = 0;
  for (int i = 0; i < kFaces; ++i) {
    const Face f = static_cast<Face>(i);
    EXPECT_EQ(face_from_name(face_name(f)), i);
    const FaceGeometry g = face_geometry(m, f);
    (g.part == Part::short_part ? on_short : on_long)++;
    EXPECT_DOUBLE_EQ(norm(g.normal), 1.0);
    // the centre sits on the box surface along the normal
    const Vec3 h = half_extents(m, g.part);
    EXPECT_DOUBLE_EQ(std::abs(dot(g.centre, g.normal)), std::abs(dot(h, g.normal)));
    // a point just inside the face maps back to it
    EXPECT_EQ(face_at(m, g.part, 0.99 * g.centre), i);
  }
  EXPECT_EQ(on_short, 5);
  EXPECT_EQ(on_long, 3);
  EXPECT_EQ(face_from_name("long_left"), -1);
}

TEST(Module, NoDockOnJointOrWheelSides) {
  const ModuleParams m;
  EXPECT_EQ(face_at(m, Part::long_part, {0.0199, 0, 0}), -1);   // long part's joint side
  EXPECT_EQ(face_at(m, Part::long_part, {0, 0.0099, 0}), -1);   // wheel side
  EXPECT_EQ(face_at(m, Part::long_part, {0, -0.0099, 0}), -1);  // wheel side
  EXPECT_EQ(face_at(m, Part::short_part, {-0.0099, 0, 0}), -1);  // short part's joint side
  EXPECT_EQ(face_at(m, Part::wheel_left, {0, 0, 0}), -1);
}

TEST(Wander, IncrementsOneWheelAndDecrementsTheOther) {
  WanderParams p;
  p.reverse_probability = 0;
  WanderState s = wander_start(p, 3);
  EXPECT_DOUBLE_EQ(s.left, p.avg_speed);
  EXPECT_DOUBLE_EQ(s.right, p.avg_speed);
  for (int k = 0; k < 20; ++k) {
    const double before_l = s.left, before_r = s.right;
    wander_advance(p, s, p.period);
    // the mean is kept; the difference moved by one increment unless it hit the bound
    EXPECT_NEAR(s.left + s.right, before_l + before_r, 1e-12);
    const double change = std::abs((s.left - s.right) - (before_l - before_r));
    EXPECT_TRUE(std::abs(change - 2 * p.increment) < 1e-12 || std::abs(s.left - s.right) >= p.max_difference - 1e-12 ||
                change < 1e-12)
        << change;
    EXPECT_LE(std::abs(s.left - s.right), p.max_difference + 1e-12);
  }
}

TEST(Wander, ReversesEveryThreePeriodsHalfTheTime) {
  WanderParams p;
  p.increment = 0;
  WanderState s = wander_start(p, 11);
  int reversals = 0, draws = 0;
  double sign = 1;
  for (int k = 1; k <= 3000; ++k) {
    wander_advance(p, s, p.period);
    const double now = s.left > 0 ? 1 : -1;
    if (k % 3 != 0) EXPECT_EQ(now, sign) << "reversed off the three-period beat at period " << k;
    else {
      ++draws;
      reversals += now != sign;
    }
    sign = now;
  }
  EXPECT_EQ(draws, 1000);
  EXPECT_NEAR(reversals / 1000.0, 0.5, 0.05);
}

TEST(Wander, SameSeedSameWalk) {
  const WanderParams p;
  WanderState a = wander_start(p, 5), b = wander_start(p, 5), c = wander_start(p, 6);
  bool differs = false;
  for (int k = 0; k < 1000; ++k) {
    wander_advance(p, a, 0.001);
    wander_advance(p, b, 0.001);
    wander_advance(p, c, 0.001);
    differs = differs || a.left != c.left;
  }
  EXPECT_EQ(a.left, b.left);
  EXPECT_EQ(a.rng, b.rng);
  EXPECT_TRUE(differs);
}
