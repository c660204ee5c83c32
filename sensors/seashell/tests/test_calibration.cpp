#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pretouch/core/error.hpp"
#include "pretouch/seashell/calibration.hpp"

using pretouch::seashell::Calibration;

TEST(SeashellCalibration, ReproducesTheRigsPoints) {
  const Calibration c;
  // The points quoted for the calibration rig (1, 2, 4, 10 mm) and the detection threshold.
  EXPECT_NEAR(c.frequencyHz(1.0), 7100.0, 100.0);
  EXPECT_NEAR(c.frequencyHz(2.0), 8360.0, 50.0);
  EXPECT_NEAR(c.frequencyHz(4.0), 9300.0, 50.0);
  EXPECT_NEAR(c.frequencyHz(10.0), 10700.0, 60.0);
  EXPECT_NEAR(c.distanceMm(8650.0), 2.4, 0.1);
}

TEST(SeashellCalibration, InverseRoundTripsAndIsMonotonic) {
  const Calibration c;
  double prev = 0.0;
  for (double d = 0.05; d < c.openPipeDistanceMm(); d += 0.05) {
    const double f = c.frequencyHz(d);
    EXPECT_NEAR(c.distanceMm(f), d, 1e-6) << d;
    EXPECT_GT(f, prev);
    prev = f;
  }
}

TEST(SeashellCalibration, SaturatesAtTheOpenPipeFrequency) {
  const Calibration c(11.0);
  EXPECT_DOUBLE_EQ(c.frequencyHz(std::numeric_limits<double>::infinity()), c.openPipeFrequencyHz());
  EXPECT_DOUBLE_EQ(c.frequencyHz(30.0), c.openPipeFrequencyHz());
  EXPECT_NEAR(c.polynomialMm(c.openPipeFrequencyHz()), 11.0, 1e-6);
  EXPECT_DOUBLE_EQ(c.distanceMm(12500.0), 11.0);
  EXPECT_DOUBLE_EQ(c.distanceMm(5000.0), 0.0);
  EXPECT_DOUBLE_EQ(c.frequencyHz(-1.0), c.contactFrequencyHz());
  EXPECT_NEAR(c.polynomialMm(c.contactFrequencyHz()), 0.0, 1e-6);
}

TEST(SeashellCalibration, RefusesASaturationThePolynomialCannotReach) {
  EXPECT_THROW(Calibration(16.0), pretouch::Error);  // the polynomial peaks near 14.7 mm
  EXPECT_THROW(Calibration(0.0), pretouch::Error);
  EXPECT_THROW(Calibration(std::nan("")), pretouch::Error);
}
