#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "realbrush/runtime/exemplar_data.hpp"

using namespace realbrush::runtime;
using namespace realbrush::runtime::derived;

TEST(ExemplarData, UVRoundTripsWithinQuantizationAndKeepsInvalid) {
  cv::Mat uv(3, 4, CV_32FC2, cv::Scalar(NAN, NAN));
  uv.at<cv::Vec2f>(1, 2) = {0.25f, -0.5f};
  uv.at<cv::Vec2f>(0, 0) = {1.0f, 1.0f};
  cv::Mat e = encodeUV(uv);
  ASSERT_EQ(e.type(), CV_16UC3);
  EXPECT_EQ(e.at<cv::Vec3w>(0, 1)[2], 0);
  cv::Mat d = decodeUV(e);
  EXPECT_NEAR(d.at<cv::Vec2f>(1, 2)[0], 0.25f, 2e-5);
  EXPECT_NEAR(d.at<cv::Vec2f>(1, 2)[1], -0.5f, 4e-5);
  EXPECT_NEAR(d.at<cv::Vec2f>(0, 0)[1], 1.0f, 1e-6);
  EXPECT_TRUE(std::isnan(d.at<cv::Vec2f>(2, 3)[0]));
  EXPECT_THROW(encodeUV(cv::Mat(2, 2, CV_32FC1)), GeometryError);
}

TEST(ExemplarData, LightnessAndUnitRoundTrip) {
  cv::Mat L = (cv::Mat_<float>(1, 3) << 0.0f, 53.2f, 100.0f);
  cv::Mat back = decodeLightness(encodeLightness(L));
  EXPECT_NEAR(back.at<float>(0, 1), 53.2f, 0.002);
  cv::Mat u = (cv::Mat_<float>(1, 3) << -1.0f, 0.5f, 2.0f);
  cv::Mat ub = decodeUnit(encodeUnit(u));
  EXPECT_FLOAT_EQ(ub.at<float>(0, 0), 0.0f);
  EXPECT_NEAR(ub.at<float>(0, 1), 0.5f, 1e-5);
  EXPECT_FLOAT_EQ(ub.at<float>(0, 2), 1.0f);
}

TEST(ExemplarData, VectorizationJsonRoundTrips) {
  Vectorization v;
  v.samples = {{{1, 2}, {1, 0}, {1, 4}}, {{5, 2}, {5, 0}, {5, 4}}};
  v.u = {0.0f, 1.0f};
  Vectorization back = vectorizationFromJson(nlohmann::json::parse(toJson(v).dump()));
  ASSERT_EQ(back.samples.size(), 2u);
  EXPECT_EQ(back.samples[1].r, cv::Point2f(5, 4));
  EXPECT_EQ(back.u, v.u);
}

TEST(ExemplarData, BadVectorizationJsonNamesTheProblem) {
  auto bad = [](const char* text, const char* needle) {
    try {
      vectorizationFromJson(nlohmann::json::parse(text));
      ADD_FAILURE() << "accepted " << text;
    } catch (const GeometryError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  bad(R"({"samples":[],"u":[]})", "version");
  bad(R"({"version":1,"samples":[[0,0,0,0,0,0]],"u":[0]})", "samples");
  bad(R"({"version":1,"samples":[[0,0,0,0,0,0],[1,1,1,1,1]],"u":[0,1]})", "sample 1");
  bad(R"({"version":1,"samples":[[0,0,0,0,0,0],[1,1,1,1,1,1]],"u":[0.5,0.2]})", "monotone");
  bad(R"({"version":1,"samples":[[0,0,0,0,0,0],[1,1,1,1,1,"x"]],"u":[0,1]})", "not a number");
  bad(R"({"version":2,"samples":[],"u":[]})", "version 2");
}

TEST(ExemplarData, InteractionJsonRoundTripsAndRejectsMissingPolylines) {
  InteractionGeometry g;
  for (int i = 1; i <= 7; ++i) g.p[i] = {float(i), float(2 * i)};
  for (int k = 0; k < 8; ++k) g.polylines.push_back(k < 6 ? Polyline{{0, 0}, {float(k), 1}} : Polyline{});
  g.overlap_length = 0.2;
  auto j = toJson(g);
  InteractionGeometry b = interactionFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(b.p[7], cv::Point2f(7, 14));
  ASSERT_EQ(b.polylines.size(), 8u);
  EXPECT_EQ(b.polylines[5][1], cv::Point2f(5, 1));
  EXPECT_DOUBLE_EQ(b.overlap_length, 0.2);
  j["polylines"].erase(7);
  EXPECT_THROW(interactionFromJson(j), GeometryError);
}
