#include <gtest/gtest.h>

#include "planetary_perception/common/config.h"

using namespace planetary_perception;

namespace {

struct Example {
  double ratio = 0.6;
  int iterations = 200;
  unsigned min_matches = 6;
  bool refine = true;
  std::string detector = "sift";
  std::vector<double> offset{0, 0, 0};
  double inner_scale = 1.0;

  static Example fromConfig(ConfigReader& r) {
    Example e;
    r.read("ratio", e.ratio, inRange(0.0, 1.0));
    r.read("iterations", e.iterations, positive<int>());
    r.read("min_matches", e.min_matches);
    r.read("refine", e.refine);
    r.read("detector", e.detector, oneOf({"sift", "akaze", "orb"}));
    r.read("offset", e.offset, finiteVector(3));
    ConfigReader inner = r.child("inner");
    inner.read("scale", e.inner_scale, positive<double>());
    return e;
  }
};

Example load(const std::string& yaml) {
  ConfigReader r(YAML::Load(yaml), "node");
  Example e = Example::fromConfig(r);
  r.finish();
  return e;
}

std::string errorOf(const std::string& yaml) {
  try {
    load(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Config, DefaultsStayWhenKeysAreAbsent) {
  const Example e = load("{}");
  EXPECT_EQ(e.ratio, 0.6);
  EXPECT_EQ(e.iterations, 200);
  EXPECT_EQ(e.detector, "sift");
}

TEST(Config, ReadsValues) {
  const Example e = load(
      "ratio: 0.8\niterations: 20000\nrefine: false\ndetector: akaze\noffset: [1, 2.5, -3]\n"
      "inner: {scale: 2}\n");
  EXPECT_EQ(e.ratio, 0.8);
  EXPECT_EQ(e.iterations, 20000);
  EXPECT_FALSE(e.refine);
  EXPECT_EQ(e.detector, "akaze");
  EXPECT_EQ(e.offset, (std::vector<double>{1, 2.5, -3}));
  EXPECT_EQ(e.inner_scale, 2.0);
}

TEST(Config, BadValuesNameTheKey) {
  EXPECT_NE(errorOf("ratio: 1.5").find("'node.ratio': must be in [0, 1]"), std::string::npos);
  EXPECT_NE(errorOf("iterations: 0").find("'node.iterations': must be positive"), std::string::npos);
  EXPECT_NE(errorOf("iterations: 2.5").find("'node.iterations': expected an integer, got '2.5'"), std::string::npos);
  EXPECT_NE(errorOf("min_matches: -1").find("'node.min_matches'"), std::string::npos);
  EXPECT_NE(errorOf("ratio: abc").find("expected a number, got 'abc'"), std::string::npos);
  EXPECT_NE(errorOf("ratio: .nan").find("'node.ratio'"), std::string::npos);
  EXPECT_NE(errorOf("refine: maybe").find("'node.refine': expected true or false"), std::string::npos);
  EXPECT_NE(errorOf("detector: surf").find("'node.detector': must be one of 'sift' 'akaze' 'orb'"), std::string::npos);
  EXPECT_NE(errorOf("offset: [1, 2]").find("'node.offset': must have 3 elements, got 2"), std::string::npos);
  EXPECT_NE(errorOf("offset: 3").find("'node.offset': expected a list"), std::string::npos);
  EXPECT_NE(errorOf("inner: {scale: -1}").find("'node.inner.scale': must be positive"), std::string::npos);
  EXPECT_NE(errorOf("inner: 5").find("'node.inner': expected a map"), std::string::npos);
}

TEST(Config, UnknownKeysAreRejectedAllAtOnce) {
  const std::string e = errorOf("ratoi: 0.5\ninner: {scael: 2}\n");
  EXPECT_NE(e.find("unknown config keys 'node.inner.scael', 'node.ratoi'"), std::string::npos) << e;
}

TEST(Config, RequiredKeys) {
  ConfigReader r(YAML::Load("{a: 1}"), "");
  int a = 0, b = 0;
  r.require("a", a);
  EXPECT_EQ(a, 1);
  try {
    r.require("b", b);
    FAIL() << "missing key accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'b': missing (required)"), std::string::npos);
  }
}

TEST(Config, ListsOfMapsAndSeparators) {
  ConfigReader r(YAML::Load("items: [{x: 1}, {x: 2, y: 3}]"), "/node", '/');
  std::vector<ConfigReader> items = r.list("items");
  ASSERT_EQ(items.size(), 2u);
  int x = 0;
  items[0].read("x", x);
  items[1].read("x", x);
  EXPECT_EQ(x, 2);
  try {
    r.finish();
    FAIL() << "unread key accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'/node/items[1]/y'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ConfigReader(YAML::Load("items: [1, 2]")).list("items"), ConfigError);
}

TEST(Config, FileErrorsNameTheFile) {
  try {
    ConfigReader::fromFile("/nonexistent/x.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml"), std::string::npos);
  }
  EXPECT_THROW(ConfigReader(YAML::Load("[1, 2]")), ConfigError);
}

TEST(Config, FrameIdCheck) {
  EXPECT_FALSE(frameId()("base_link").has_value());
  EXPECT_TRUE(frameId()("/base_link").has_value());
  EXPECT_TRUE(frameId()("").has_value());
  EXPECT_TRUE(frameId()("base link").has_value());
}
