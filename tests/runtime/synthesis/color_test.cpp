#include <gtest/gtest.h>

#include "realbrush/runtime/color.hpp"

using namespace realbrush::runtime;

TEST(Colour, HexParsesLongAndShortForms) {
  EXPECT_EQ(parseHexColor("#aa3322"), Rgb8(0xaa, 0x33, 0x22));
  EXPECT_EQ(parseHexColor("#F4EFE4"), Rgb8(0xf4, 0xef, 0xe4));
  EXPECT_EQ(parseHexColor("#f0a"), Rgb8(0xff, 0x00, 0xaa));
  EXPECT_EQ(toHex(Rgb8(1, 2, 255)), "#0102ff");
}

TEST(Colour, BadHexIsRefusedNamingTheText) {
  for (const char* bad : {"", "aa3322", "#aa332", "#gg0000", "#aa33221"}) {
    try {
      parseHexColor(bad);
      FAIL() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(Colour, WhiteAndBlackMapToLabEnds) {
  const Lab w = srgbToLab(Rgb8(255, 255, 255));
  EXPECT_NEAR(w[0], 100.f, 0.1f);
  EXPECT_NEAR(w[1], 0.f, 0.1f);
  EXPECT_NEAR(w[2], 0.f, 0.1f);
  EXPECT_NEAR(srgbToLab(Rgb8(0, 0, 0))[0], 0.f, 0.1f);
  const Rgb8 back = labToSrgb(srgbToLab(Rgb8(170, 51, 34)));
  EXPECT_NEAR(back[0], 170, 1);
  EXPECT_NEAR(back[1], 51, 1);
  EXPECT_NEAR(back[2], 34, 1);
}

TEST(Colour, ForegroundColourFollowsThePapersFormula) {
  // L_f = L, a_f = alpha a_t, b_f = alpha b_t, alpha = (100 - L) / 100.
  const Lab f = foregroundColor(40.f, Lab(55.f, 60.f, -20.f));
  EXPECT_FLOAT_EQ(f[0], 40.f);
  EXPECT_FLOAT_EQ(f[1], 36.f);
  EXPECT_FLOAT_EQ(f[2], -12.f);
  const Lab paper = foregroundColor(100.f, Lab(50.f, 60.f, 30.f));
  EXPECT_FLOAT_EQ(paper[1], 0.f);
  EXPECT_FLOAT_EQ(paper[2], 0.f);
  const Lab ink = foregroundColor(0.f, Lab(50.f, 60.f, 30.f));
  EXPECT_FLOAT_EQ(ink[1], 60.f);
}
