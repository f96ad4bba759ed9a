// The window's navigation without a window: key steps round to a sample and stop at the ends or
// go round a full turn, drags move by the fraction of the window's range, Tab cycles, auto-play
// runs the diagonal back and forth, and a bad --start is refused.

#include <gtest/gtest.h>

#include <vector>

#include "player/navigation.h"
#include "tests/support/expect_error.h"

namespace rayfold::player {
namespace {

Dimension animation(int samples) {
  Dimension d;
  d.name = "time";
  d.kind = DimensionKind::Animation;
  d.samples = samples;
  d.start = 0.0;
  d.end = 1.0;
  return d;
}

// A camera orbit over the full turn: its samples are cyclic.
Dimension full_turn(int samples) {
  Dimension d;
  d.name = "view";
  d.kind = DimensionKind::CameraOrbit;
  d.samples = samples;
  d.start = 0.0;
  d.end = 360.0;
  return d;
}

// 8 × 5 samples: dimension 0 spans 0..7, dimension 1 spans 0..4.
const std::vector<Dimension> kSpace = {animation(8), animation(5)};

TEST(Navigation, StartsAtTheFirstSampleOrTheGivenPoint) {
  EXPECT_EQ(Navigation(kSpace, {}).point(), (ParameterPoint{0, 0}));
  EXPECT_EQ(Navigation(kSpace, {2.5, 4}).point(), (ParameterPoint{2.5, 4}));
  const Navigation nav(kSpace, {});
  EXPECT_EQ(nav.dimensions(), 2u);
  EXPECT_EQ(nav.selected(), 0u);
  EXPECT_FALSE(nav.autoplaying());
}

TEST(Navigation, RefusesAStartOfTheWrongLengthOrOutsideTheSpace) {
  const Error count = test::expect_error([] { (void)Navigation(kSpace, {1}); });
  EXPECT_EQ(count.kind(), ErrorKind::Usage);
  EXPECT_EQ(count.what_failed(), "--start has 1 value, the space has 2 dimensions");
  const Error range = test::expect_error([] { (void)Navigation(kSpace, {1, 4.5}); });
  EXPECT_EQ(range.kind(), ErrorKind::Usage);
  EXPECT_EQ(range.what_failed(), "--start value 4.5 of dimension 1 is outside [0, 4]");
  EXPECT_EQ(test::expect_error([] { (void)Navigation(kSpace, {-0.5, 0}); }).kind(), ErrorKind::Usage);
}

TEST(Navigation, KeyStepsGoFromTheNearestSampleAndStopAtTheEnds) {
  Navigation nav(kSpace, {2.4, 3.6});
  nav.step(0, +1);
  nav.step(1, -1);
  EXPECT_EQ(nav.point(), (ParameterPoint{3, 3}));
  nav.step(0, +10);
  nav.step(1, -10);
  EXPECT_EQ(nav.point(), (ParameterPoint{7, 0}));
  nav.step(0, +1);
  nav.step(1, -1);
  EXPECT_EQ(nav.point(), (ParameterPoint{7, 0}));
  nav.step(2, +1);  // the space has no dimension 2 (PageUp)
  EXPECT_EQ(nav.point(), (ParameterPoint{7, 0}));
}

TEST(Navigation, KeyStepsGoRoundAFullTurn) {
  Navigation nav(std::vector<Dimension>{full_turn(12), animation(3)}, {});
  nav.step(0, -1);
  EXPECT_EQ(nav.point()[0], 11.0);
  nav.step(0, +1);
  EXPECT_EQ(nav.point()[0], 0.0);
  nav.step(0, +25);
  EXPECT_EQ(nav.point()[0], 1.0);
  nav.step(1, -1);  // not a turn: stops
  EXPECT_EQ(nav.point()[1], 0.0);
}

TEST(Navigation, TabSelectsDimensionsRoundTheList) {
  Navigation nav(std::vector<Dimension>{animation(2), animation(2), animation(2)}, {});
  nav.select(+1);
  EXPECT_EQ(nav.selected(), 1u);
  nav.select(+1);
  nav.select(+1);
  EXPECT_EQ(nav.selected(), 0u);
  nav.select(-1);
  EXPECT_EQ(nav.selected(), 2u);
  Navigation none(std::vector<Dimension>{}, {});
  none.select(+1);
  EXPECT_EQ(none.selected(), 0u);
}

TEST(Navigation, ADragAcrossTheWindowSpansTheWholeRange) {
  Navigation nav(kSpace, {1, 1});
  // 100 pixels right in a 700-pixel-wide window: a seventh of 0..7, one sample. 60 pixels up
  // in a 240-pixel-high one: a quarter of 0..4, one sample up.
  nav.drag(100.0 / 700.0, -60.0 / 240.0);
  EXPECT_DOUBLE_EQ(nav.point()[0], 2.0);
  EXPECT_DOUBLE_EQ(nav.point()[1], 2.0);
  // Half the width: 3.5 samples, continuously (no rounding to a sample).
  nav.drag(0.5, 0.0);
  EXPECT_DOUBLE_EQ(nav.point()[0], 5.5);
  // Past the ends it stops there.
  nav.drag(1.0, 2.0);
  EXPECT_EQ(nav.point(), (ParameterPoint{7, 0}));
}

TEST(Navigation, ADragStopsAtTheEndsOfAFullTurnToo) {
  Navigation nav(std::vector<Dimension>{full_turn(12)}, {10});
  nav.drag(0.5, 0.0);
  EXPECT_EQ(nav.point()[0], 11.0);
}

TEST(Navigation, AutoPlayJoinsTheDiagonalAndTurnsAtItsEnds) {
  // The diagonal takes (8 − 1) · 0.25 = 1.75 s from end to end.
  Navigation nav(kSpace, {3.5, 2});
  nav.toggle_autoplay();
  EXPECT_TRUE(nav.autoplaying());
  nav.advance(0.0);
  EXPECT_EQ(nav.point(), (ParameterPoint{3.5, 2}));  // halfway along it already
  EXPECT_EQ(nav.ahead(0.875), (ParameterPoint{7, 4}));
  EXPECT_EQ(nav.point(), (ParameterPoint{3.5, 2}));  // looking ahead moves nothing
  nav.advance(0.875);
  EXPECT_EQ(nav.point(), (ParameterPoint{7, 4}));
  nav.advance(0.4375);  // a quarter of the diagonal past its end: back a quarter
  EXPECT_EQ(nav.point(), (ParameterPoint{5.25, 3}));
  nav.advance(0.4375);
  EXPECT_EQ(nav.point(), (ParameterPoint{3.5, 2}));
  nav.toggle_autoplay();
  EXPECT_FALSE(nav.autoplaying());
  nav.advance(1.0);
  EXPECT_EQ(nav.point(), (ParameterPoint{3.5, 2}));
}

TEST(Navigation, AutoPlayStartsFromTheMeanPositionOverMovingDimensions) {
  // A one-sample dimension does not move and does not count.
  Navigation nav(std::vector<Dimension>{animation(5), animation(1), animation(3)}, {1, 0, 1.5});
  nav.toggle_autoplay();  // (1/4 + 1.5/2) / 2 = 0.5
  nav.advance(0.0);
  EXPECT_EQ(nav.point(), (ParameterPoint{2, 0, 1}));
}

TEST(Navigation, KeysAndDragsStopAutoPlay) {
  Navigation nav(kSpace, {});
  nav.toggle_autoplay();
  nav.step(0, +1);
  EXPECT_FALSE(nav.autoplaying());
  nav.toggle_autoplay();
  nav.drag(0.0, 0.0);
  EXPECT_FALSE(nav.autoplaying());
}

}  // namespace
}  // namespace rayfold::player
