// Pattern: loading pictures of every kind the user may give, finding their
// shape, and placing them on the page. Every test draws its own pictures.

#include "popup/pattern.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include "popup/error.h"
#include "support.h"

namespace popup {
namespace {

namespace fs = std::filesystem;

using testing::error_message;

class PatternTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() /
           ("popup_pattern_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  std::string write(const std::string& name, const cv::Mat& picture) {
    const std::string path = (dir_ / name).string();
    EXPECT_TRUE(cv::imwrite(path, picture)) << path;
    return path;
  }

  // A transparent picture with an opaque disk of the given colour.
  static cv::Mat disk(int width, int height, cv::Point centre, int radius,
                      cv::Scalar bgr = {40, 120, 200}) {
    cv::Mat picture(height, width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    cv::circle(picture, centre, radius, cv::Scalar(bgr[0], bgr[1], bgr[2], 255), cv::FILLED,
               cv::LINE_AA);
    return picture;
  }

  fs::path dir_;
};

// Area in pixels that OpenCV covers when it draws an antialiased disk (a
// little more than pi r^2: its edge reaches about r + 0.6).
double drawn_disk_area(int radius) {
  cv::Mat coverage(2 * radius + 8, 2 * radius + 8, CV_8UC1, cv::Scalar(0));
  cv::circle(coverage, {radius + 4, radius + 4}, radius, cv::Scalar(255), cv::FILLED, cv::LINE_AA);
  return cv::sum(coverage)[0] / 255.0;
}

// Page position of the centre of pixel (x, y), where OpenCV draws.
Vec2 pixel_centre(const Pattern& pattern, double x, double y) {
  return pattern.to_page(Vec2(x + 0.5, y + 0.5));
}

TEST_F(PatternTest, DiskWithAlpha) {
  const int radius = 100;
  const std::string path = write("disk.png", disk(400, 300, {200, 150}, radius));
  Pattern a = load_pattern(path);
  Pattern b = load_pattern(path);
  place_on_page(a, b);

  EXPECT_EQ(a.shape_source, ShapeSource::Alpha);
  EXPECT_EQ(a.image.type(), CV_8UC4);
  EXPECT_EQ(a.width_px(), 400);
  EXPECT_EQ(a.height_px(), 300);
  EXPECT_DOUBLE_EQ(a.analysis_scale, 1.0);
  EXPECT_EQ(a.dropped_components, 0);
  EXPECT_TRUE(a.holes_px.empty());

  const double mpp = a.placement.mm_per_px;
  const double expected = kPi * radius * radius * mpp * mpp;
  EXPECT_NEAR(a.shape_area_mm2(), expected, 0.02 * expected);

  // Roughly circular: every vertex near the circle, and enough of them.
  const Vec2 centre = pixel_centre(a, 200, 150);
  const Polygon2 outline = a.outline_mm();
  EXPECT_GE(outline.size(), 20u);
  for (const Vec2& p : outline) {
    const double r_px = (p - centre).norm() / mpp;
    EXPECT_GT(r_px, radius - 2.0);
    EXPECT_LT(r_px, radius + 1.0);
  }
  // Counter-clockwise on the page; the polygon area follows the mask.
  EXPECT_GT(signed_area(outline), 0.0);
  EXPECT_NEAR(signed_area(outline), expected, 0.03 * expected);

  EXPECT_TRUE(a.inside(centre));
  EXPECT_FALSE(a.inside(pixel_centre(a, 5, 5)));
  EXPECT_FALSE(a.inside(Vec2(1000.0, 0.0)));
}

TEST_F(PatternTest, UniformWhiteBackgroundWithoutAlpha) {
  cv::Mat picture(200, 400, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(picture, cv::Point(100, 50), cv::Point(299, 149), cv::Scalar(200, 30, 10),
                cv::FILLED);  // 200 x 100 pixels
  const Pattern pattern = load_pattern(write("box.png", picture));

  EXPECT_EQ(pattern.shape_source, ShapeSource::BackgroundColour);
  EXPECT_EQ(pattern.background_bgr, cv::Vec3b(255, 255, 255));
  EXPECT_DOUBLE_EQ(pattern.shape_area_mm2(), 200.0 * 100.0);  // unplaced: 1 mm per pixel
  EXPECT_EQ(pattern.outline_px.size(), 4u);                    // a rectangle stays 4 vertices
  EXPECT_GT(signed_area(pattern.outline_mm()), 0.0);
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 200, 100)));
  EXPECT_FALSE(pattern.inside(pixel_centre(pattern, 50, 100)));
}

TEST_F(PatternTest, LossyJpegOnColouredBackground) {
  cv::Mat picture(300, 300, CV_8UC3, cv::Scalar(90, 200, 120));
  cv::circle(picture, {150, 150}, 80, cv::Scalar(20, 20, 160), cv::FILLED, cv::LINE_AA);
  const Pattern pattern = load_pattern(write("disk.jpg", picture));

  EXPECT_EQ(pattern.shape_source, ShapeSource::BackgroundColour);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(pattern.background_bgr[c], cv::Vec3b(90, 200, 120)[c], 6) << c;
  // Edge pixels count as shape as soon as they differ from the background by
  // more than the tolerance, so the mask takes in most of the blurred edge.
  const double expected = drawn_disk_area(80);
  EXPECT_NEAR(pattern.shape_area_mm2(), expected, 0.02 * expected);
  EXPECT_EQ(pattern.dropped_components, 0);  // no compression speckle left over
}

TEST_F(PatternTest, OpaqueAlphaFallsBackToBackgroundColour) {
  cv::Mat picture(200, 200, CV_8UC4, cv::Scalar(0, 0, 0, 255));
  cv::rectangle(picture, cv::Point(50, 50), cv::Point(149, 149), cv::Scalar(255, 255, 255, 255),
                cv::FILLED);
  const Pattern pattern = load_pattern(write("opaque.png", picture));
  EXPECT_EQ(pattern.shape_source, ShapeSource::BackgroundColour);
  EXPECT_EQ(pattern.background_bgr, cv::Vec3b(0, 0, 0));
  EXPECT_DOUBLE_EQ(pattern.shape_area_mm2(), 100.0 * 100.0);
}

TEST_F(PatternTest, NoiseWithoutAlphaIsRefused) {
  cv::Mat picture(120, 160, CV_8UC3);
  cv::theRNG().state = 7;
  cv::randu(picture, cv::Scalar::all(0), cv::Scalar::all(256));
  const std::string path = write("noise.png", picture);
  EXPECT_THROW(load_pattern(path), Error);
  const std::string message = error_message([&] { load_pattern(path); });
  EXPECT_NE(message.find("transparency"), std::string::npos) << message;
  EXPECT_NE(message.find(path), std::string::npos) << message;
}

TEST_F(PatternTest, MissingFile) {
  const std::string path = (dir_ / "nowhere.png").string();
  EXPECT_THROW(load_pattern(path), Error);
  EXPECT_EQ(error_message([&] { load_pattern(path); }),
            "cannot read picture '" + path + "': no such file");
}

TEST_F(PatternTest, TextFileNamedPng) {
  const std::string path = (dir_ / "notes.png").string();
  std::ofstream(path) << "this is not a picture\n";
  EXPECT_THROW(load_pattern(path), Error);
  const std::string message = error_message([&] { load_pattern(path); });
  EXPECT_NE(message.find("is not a picture OpenCV can read"), std::string::npos) << message;
}

TEST_F(PatternTest, FolderIsNotAPicture) {
  const std::string message = error_message([&] { load_pattern(dir_.string()); });
  EXPECT_NE(message.find("is a folder"), std::string::npos) << message;
}

TEST_F(PatternTest, FullyTransparent) {
  const std::string path =
      write("empty.png", cv::Mat(64, 64, CV_8UC4, cv::Scalar(10, 20, 30, 0)));
  EXPECT_THROW(load_pattern(path), Error);
  const std::string message = error_message([&] { load_pattern(path); });
  EXPECT_NE(message.find("has no shape"), std::string::npos) << message;
}

TEST_F(PatternTest, TinyShape) {
  cv::Mat picture(64, 64, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  picture(cv::Rect(30, 30, 5, 5)).setTo(cv::Scalar(0, 0, 255, 255));
  const std::string path = write("tiny.png", picture);
  EXPECT_THROW(load_pattern(path), Error);
  EXPECT_EQ(error_message([&] { load_pattern(path); }),
            "'" + path + "': the shape is too small (25 pixels; at least 64 needed)");
}

TEST_F(PatternTest, OnePixelLineHasNoOutline) {
  cv::Mat picture(64, 200, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  picture(cv::Rect(10, 30, 150, 1)).setTo(cv::Scalar(0, 0, 0, 255));
  const std::string message = error_message([&] { load_pattern(write("line.png", picture)); });
  EXPECT_NE(message.find("too thin"), std::string::npos) << message;
}

TEST_F(PatternTest, TooLargeIsRefused) {
  PatternOptions options;
  options.max_side_px = 150;
  const std::string path = write("wide.png", disk(200, 100, {100, 50}, 40));
  const std::string message = error_message([&] { load_pattern(path, options); });
  EXPECT_NE(message.find("200 x 100"), std::string::npos) << message;
  EXPECT_NE(message.find("150"), std::string::npos) << message;
}

TEST_F(PatternTest, ShapeTouchingThePictureBorder) {
  cv::Mat picture(100, 200, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  picture(cv::Rect(0, 0, 120, 100)).setTo(cv::Scalar(255, 0, 0, 255));
  const Pattern pattern = load_pattern(write("edge.png", picture));

  EXPECT_DOUBLE_EQ(pattern.shape_area_mm2(), 120.0 * 100.0);
  ASSERT_EQ(pattern.outline_px.size(), 4u);
  for (const Vec2& p : pattern.outline_px) {  // centres of the corner pixels
    EXPECT_TRUE(p.x() == 0.5 || p.x() == 119.5) << p.transpose();
    EXPECT_TRUE(p.y() == 0.5 || p.y() == 99.5) << p.transpose();
  }
  EXPECT_GT(signed_area(pattern.outline_mm()), 0.0);
}

TEST_F(PatternTest, AnnulusHasOneHole) {
  cv::Mat picture = disk(300, 300, {150, 150}, 120);
  cv::circle(picture, {150, 150}, 60, cv::Scalar(0, 0, 0, 0), cv::FILLED, cv::LINE_AA);
  // A speck of transparency smaller than min_shape_pixels is filled, not a hole.
  picture(cv::Rect(240, 145, 3, 3)).setTo(cv::Scalar(0, 0, 0, 0));
  const Pattern pattern = load_pattern(write("ring.png", picture));

  ASSERT_EQ(pattern.holes_px.size(), 1u);
  const double expected = kPi * (120.0 * 120.0 - 60.0 * 60.0);
  EXPECT_NEAR(pattern.shape_area_mm2(), expected, 0.03 * expected);
  // Holes turn clockwise on the page; outline less hole matches the mask.
  const double hole_area = signed_area(pattern.holes_mm()[0]);
  EXPECT_LT(hole_area, 0.0);
  EXPECT_NEAR(signed_area(pattern.outline_mm()) + hole_area, expected, 0.04 * expected);

  EXPECT_FALSE(pattern.inside(pixel_centre(pattern, 150, 150)));
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 240, 150)));
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 241, 146)));  // the filled speck
}

TEST_F(PatternTest, SeparatePartsAreKeptAndSpecksLeftOut) {
  // A big disk, a smaller one apart from it (a rose's leaf), and a speck of
  // 3x3 pixels, a 0.03% of the big disk's area: stray noise.
  cv::Mat picture = disk(400, 300, {120, 150}, 90);
  cv::circle(picture, {330, 150}, 40, cv::Scalar(0, 0, 255, 255), cv::FILLED, cv::LINE_AA);
  cv::rectangle(picture, {330, 20}, {332, 22}, cv::Scalar(0, 0, 255, 255), cv::FILLED);
  const Pattern pattern = load_pattern(write("two.png", picture));

  EXPECT_EQ(pattern.dropped_components, 1);
  const double big = kPi * 90 * 90, small = kPi * 40 * 40;
  EXPECT_NEAR(pattern.shape_area_mm2(), big + small, 0.02 * (big + small));
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 120, 150)));
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 330, 150)));
  EXPECT_FALSE(pattern.inside(pixel_centre(pattern, 331, 21)));  // the speck
  // The largest part is the outline; the other is a part of its own.
  for (const Vec2& p : pattern.outline_px) EXPECT_LT(p.x(), 220.0);
  ASSERT_EQ(pattern.other_parts_px.size(), 1u);
  for (const Vec2& p : pattern.other_parts_px[0].outline) EXPECT_GT(p.x(), 280.0);
  const std::vector<ShapePart> parts = pattern.parts_mm();
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_GT(signed_area(parts[0].outline), signed_area(parts[1].outline));
  EXPECT_GT(signed_area(parts[1].outline), 0.0);  // counter-clockwise on the page
}

TEST_F(PatternTest, IslandInAHoleIsAPart) {
  // A ring with a dot in its middle (a rocket's window): the dot is shape.
  cv::Mat picture = disk(300, 300, {150, 150}, 120);
  cv::circle(picture, {150, 150}, 60, cv::Scalar(0, 0, 0, 0), cv::FILLED);
  cv::circle(picture, {150, 150}, 25, cv::Scalar(0, 0, 255, 255), cv::FILLED);
  const Pattern pattern = load_pattern(write("window.png", picture));

  EXPECT_EQ(pattern.holes_px.size(), 1u);
  ASSERT_EQ(pattern.other_parts_px.size(), 1u);
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 150, 150)));
  EXPECT_FALSE(pattern.inside(pixel_centre(pattern, 150, 110)));
}

TEST_F(PatternTest, SixteenBitPicture) {
  cv::Mat picture(200, 200, CV_16UC4, cv::Scalar(0, 0, 0, 0));
  cv::circle(picture, {100, 100}, 70, cv::Scalar(65535, 32768, 0, 65535), cv::FILLED);
  const Pattern pattern = load_pattern(write("deep.png", picture));

  EXPECT_EQ(pattern.image.type(), CV_8UC4);
  EXPECT_EQ(pattern.shape_source, ShapeSource::Alpha);
  const double expected = kPi * 70 * 70;
  EXPECT_NEAR(pattern.shape_area_mm2(), expected, 0.02 * expected);
  const Eigen::Vector4d colour = pattern.colour_at(pixel_centre(pattern, 100, 100));
  EXPECT_NEAR(colour[0], 0.0, 1e-9);          // R
  EXPECT_NEAR(colour[1], 0.5, 0.01);          // G
  EXPECT_NEAR(colour[2], 1.0, 1e-9);          // B
  EXPECT_NEAR(colour[3], 1.0, 1e-9);          // A
}

TEST_F(PatternTest, GreyscalePicture) {
  cv::Mat picture(200, 250, CV_8UC1, cv::Scalar(255));
  cv::circle(picture, {125, 100}, 60, cv::Scalar(0), cv::FILLED, cv::LINE_AA);
  const std::string path = write("grey.png", picture);
  ASSERT_EQ(cv::imread(path, cv::IMREAD_UNCHANGED).channels(), 1);
  const Pattern pattern = load_pattern(path);

  EXPECT_EQ(pattern.image.type(), CV_8UC4);
  EXPECT_EQ(pattern.shape_source, ShapeSource::BackgroundColour);
  EXPECT_EQ(pattern.background_bgr, cv::Vec3b(255, 255, 255));
  const double expected = drawn_disk_area(60);
  EXPECT_NEAR(pattern.shape_area_mm2(), expected, 0.02 * expected);
}

TEST_F(PatternTest, LargePictureIsAnalysedAtReducedSize) {
  const cv::Mat picture = disk(5000, 3000, {2500, 1500}, 1000);
  const std::string path = (dir_ / "large.png").string();
  ASSERT_TRUE(cv::imwrite(path, picture, {cv::IMWRITE_PNG_COMPRESSION, 1}));
  const Pattern pattern = load_pattern(path);

  EXPECT_EQ(pattern.width_px(), 5000);  // the texture keeps every pixel
  EXPECT_EQ(pattern.height_px(), 3000);
  EXPECT_NEAR(pattern.analysis_scale, 2048.0 / 5000.0, 1e-12);
  EXPECT_EQ(pattern.mask.cols, 2048);
  EXPECT_EQ(pattern.mask.rows, 1229);

  // The outline is in full picture pixels.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const Vec2& p : pattern.outline_px) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const double tolerance = 4.0 / pattern.analysis_scale;  // a few analysed pixels
  EXPECT_NEAR(xmin, 1500.5, tolerance);
  EXPECT_NEAR(xmax, 3500.5, tolerance);
  EXPECT_NEAR(ymin, 500.5, tolerance);
  EXPECT_NEAR(ymax, 2500.5, tolerance);

  const double expected = kPi * 1000.0 * 1000.0;  // unplaced: 1 mm per picture pixel
  EXPECT_NEAR(pattern.shape_area_mm2(), expected, 0.02 * expected);
  EXPECT_TRUE(pattern.inside(pixel_centre(pattern, 2500, 1500)));
  EXPECT_FALSE(pattern.inside(pixel_centre(pattern, 100, 100)));
}

TEST_F(PatternTest, PlacementFitsEachPictureAndCentresBoth) {
  Pattern wide = load_pattern(write("wide.png", disk(400, 200, {200, 100}, 90)));
  Pattern tall = load_pattern(write("tall.png", disk(100, 300, {50, 150}, 45)));
  PageOptions page;  // 210 x 210 mm, 10 mm margin: 190 mm of room
  place_on_page(wide, tall, page);

  // Each as large as the margins allow: the wide one by its width, the tall
  // one by its height (a pixel of one is no unit of the other).
  EXPECT_DOUBLE_EQ(wide.placement.mm_per_px, 190.0 / 400.0);
  EXPECT_DOUBLE_EQ(tall.placement.mm_per_px, 190.0 / 300.0);

  const Eigen::Vector4d w = wide.bounds_mm();
  EXPECT_NEAR(w[0], -95.0, 1e-9);
  EXPECT_NEAR(w[2], 95.0, 1e-9);
  EXPECT_NEAR(w[1], -47.5, 1e-9);
  EXPECT_NEAR(w[3], 47.5, 1e-9);
  const Eigen::Vector4d t = tall.bounds_mm();
  EXPECT_NEAR(t[0], -t[2], 1e-9);  // centred
  EXPECT_NEAR(t[1], -95.0, 1e-9);
  EXPECT_NEAR(t[3], 95.0, 1e-9);
  EXPECT_NEAR(t[2] - t[0], 100 * 190.0 / 300.0, 1e-9);
  // The top-left corner of the picture is the placement origin.
  EXPECT_TRUE(tall.to_page(Vec2(0, 0)).isApprox(Vec2(t[0], t[3])));
}

TEST_F(PatternTest, PicturesOfOneSizeShareOneScale) {
  // A disk and a smaller one on canvases of one size: their sizes on the
  // page keep their ratio.
  Pattern big = load_pattern(write("big.png", disk(300, 200, {150, 100}, 90)));
  Pattern small = load_pattern(write("small.png", disk(300, 200, {150, 100}, 30)));
  place_on_page(big, small);
  EXPECT_DOUBLE_EQ(big.placement.mm_per_px, small.placement.mm_per_px);
  EXPECT_NEAR(small.shape_area_mm2() / big.shape_area_mm2(), 1.0 / 9.0, 0.01);
}

TEST_F(PatternTest, PlacementOnATallPageUsesTheHeight) {
  Pattern a = load_pattern(write("a.png", disk(200, 200, {100, 100}, 80)));
  Pattern b = load_pattern(write("b.png", disk(100, 300, {50, 150}, 45)));
  PageOptions page;
  page.width_mm = 300.0;
  page.height_mm = 100.0;
  page.margin_mm = 5.0;
  place_on_page(a, b, page);
  EXPECT_DOUBLE_EQ(a.placement.mm_per_px, 90.0 / 200.0);  // the page's height decides
  EXPECT_DOUBLE_EQ(b.placement.mm_per_px, 90.0 / 300.0);
  EXPECT_NEAR(a.bounds_mm()[3], 45.0, 1e-9);
  EXPECT_NEAR(b.bounds_mm()[3], 45.0, 1e-9);
}

TEST_F(PatternTest, PlacementRefusesBadPages) {
  Pattern a = load_pattern(write("a.png", disk(200, 200, {100, 100}, 80)));
  Pattern b = a;
  PageOptions page;
  page.width_mm = 0.0;
  EXPECT_THROW(place_on_page(a, b, page), Error);
  EXPECT_EQ(error_message([&] { place_on_page(a, b, page); }),
            "the page must be 50 to 1000 mm on each side, not 0 x 210 mm");
  // A page past a book's size would make every raster before the search grow without bound.
  page.width_mm = 100000.0;
  EXPECT_EQ(error_message([&] { place_on_page(a, b, page); }),
            "the page must be 50 to 1000 mm on each side, not 100000 x 210 mm");
  page.width_mm = std::nan("");
  EXPECT_THROW(place_on_page(a, b, page), Error);
  page.width_mm = 50.0;
  page.height_mm = 1000.0;
  page.margin_mm = 5.0;
  EXPECT_NO_THROW(place_on_page(a, b, page));

  page = PageOptions{};
  page.margin_mm = -1.0;
  EXPECT_NE(error_message([&] { place_on_page(a, b, page); }).find("must not be negative"),
            std::string::npos);

  page = PageOptions{};
  page.height_mm = 100.0;
  page.margin_mm = 50.0;
  const std::string message = error_message([&] { place_on_page(a, b, page); });
  EXPECT_EQ(message, "a margin of 50 mm leaves no room on a 210 x 100 mm page");

  EXPECT_THROW(place_on_page(a, b, page), Error);
  Pattern empty;
  EXPECT_THROW(place_on_page(empty, b, PageOptions{}), Error);
}

TEST_F(PatternTest, ColourAtPaintedSquare) {
  cv::Mat picture(100, 100, CV_8UC4, cv::Scalar(0, 255, 0, 0));  // transparent green
  picture(cv::Rect(25, 25, 50, 50)).setTo(cv::Scalar(0, 0, 255, 255));  // opaque red
  Pattern a = load_pattern(write("red.png", picture));
  Pattern b = a;
  place_on_page(a, b);

  const Eigen::Vector4d middle = a.colour_at(Vec2(0.0, 0.0));
  EXPECT_TRUE(middle.isApprox(Eigen::Vector4d(1, 0, 0, 1))) << middle.transpose();
  // At the square's edge alpha falls off, but the transparent green does not bleed in.
  const Eigen::Vector4d edge = a.colour_at(a.to_page(Vec2(25.0, 50.0)));
  EXPECT_NEAR(edge[3], 0.5, 1e-9);
  EXPECT_NEAR(edge[0], 1.0, 1e-9);
  EXPECT_NEAR(edge[1], 0.0, 1e-9);
  // Transparent inside the picture, and outside it.
  EXPECT_DOUBLE_EQ(a.colour_at(pixel_centre(a, 5, 5))[3], 0.0);
  EXPECT_TRUE(a.colour_at(Vec2(500.0, 0.0)).isZero());
  EXPECT_TRUE(a.colour_at(a.to_page(Vec2(-0.1, 50.0))).isZero());
}

TEST_F(PatternTest, PageAndPixelRoundTrip) {
  Pattern a = load_pattern(write("a.png", disk(320, 240, {160, 120}, 100)));
  Pattern b = load_pattern(write("b.png", disk(100, 100, {50, 50}, 40)));
  place_on_page(a, b);

  for (const Vec2& px : {Vec2(0, 0), Vec2(320, 240), Vec2(17.25, 203.5), Vec2(-3, 500)}) {
    EXPECT_TRUE(a.to_pixel(a.to_page(px)).isApprox(px, 1e-12)) << px.transpose();
    EXPECT_TRUE(b.to_pixel(b.to_page(px)).isApprox(px, 1e-12)) << px.transpose();
  }
  // Pixel y grows down, page y up; the picture centre is the page centre.
  EXPECT_TRUE(a.to_page(Vec2(160, 120)).isZero(1e-12));
  EXPECT_GT(a.to_page(Vec2(160, 0)).y(), 0.0);
  EXPECT_GT(a.to_page(Vec2(320, 120)).x(), 0.0);
  const Vec2 page(12.0, -30.0);
  EXPECT_TRUE(a.to_page(a.to_pixel(page)).isApprox(page, 1e-12));
}

}  // namespace
}  // namespace popup
