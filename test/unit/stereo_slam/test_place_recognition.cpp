// The binary vocabulary and the keyframe database on synthetic descriptors: each "place" draws its
// descriptors around a few of a set of random centres, with some bits flipped.
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "planetary_perception/stereo_slam/place_recognition.h"

namespace ss = planetary_perception::stereo_slam;

namespace {

constexpr int kBytes = 32;
constexpr int kPlaces = 30;

struct Synthetic {
  std::vector<cv::Mat> centres;
  std::vector<std::vector<int>> place_centres;  // per place, the centres it shows

  explicit Synthetic(unsigned seed) : rng(seed) {
    std::uniform_int_distribution<int> byte(0, 255), pick(0, 63);
    for (int c = 0; c < 64; ++c) {
      cv::Mat m(1, kBytes, CV_8U);
      for (int b = 0; b < kBytes; ++b) m.at<std::uint8_t>(b) = static_cast<std::uint8_t>(byte(rng));
      centres.push_back(m);
    }
    for (int p = 0; p < kPlaces; ++p) {
      std::vector<int> chosen;
      while (chosen.size() < 8) {
        const int c = pick(rng);
        if (std::find(chosen.begin(), chosen.end(), c) == chosen.end()) chosen.push_back(c);
      }
      place_centres.push_back(chosen);
    }
  }

  // A view of a place: n descriptors, each a centre of the place with `flips` random bits flipped.
  cv::Mat view(int place, int n = 300, int flips = 10) {
    const std::vector<int>& mine = place_centres[static_cast<std::size_t>(place)];
    std::uniform_int_distribution<int> which(0, static_cast<int>(mine.size()) - 1), bit(0, kBytes * 8 - 1);
    cv::Mat out(n, kBytes, CV_8U);
    for (int r = 0; r < n; ++r) {
      centres[static_cast<std::size_t>(mine[static_cast<std::size_t>(which(rng))])].copyTo(out.row(r));
      for (int f = 0; f < flips; ++f) {
        const int b = bit(rng);
        out.at<std::uint8_t>(r, b / 8) ^= static_cast<std::uint8_t>(1u << (b % 8));
      }
    }
    return out;
  }

  std::mt19937 rng;
};

struct Trained {
  Synthetic data{5};
  std::vector<cv::Mat> images;
  ss::Vocabulary vocabulary;
  Trained() {
    for (int p = 0; p < kPlaces; ++p) images.push_back(data.view(p));
    auto v = ss::Vocabulary::train(images, 4, 3, 1);
    if (!v) throw std::runtime_error(v.error());
    vocabulary = v.value();
  }
};

const Trained& trained() {
  static const Trained t;
  return t;
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / ("pp_place_recognition_" + name)).string();
}

}  // namespace

TEST(Vocabulary, TrainsATreeOfBinaryWords) {
  const ss::Vocabulary& v = trained().vocabulary;
  EXPECT_FALSE(v.empty());
  EXPECT_EQ(v.descriptorBytes(), kBytes);
  EXPECT_GT(v.words(), 16);
  EXPECT_LE(v.words(), 64);
  const ss::BowVector bow = v.transform(trained().images[0]);
  double sum = 0;
  for (const auto& [w, x] : bow) {
    EXPECT_GE(w, 0);
    EXPECT_LT(w, v.words());
    EXPECT_GT(x, 0);
    sum += x;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12) << "L1-normalised";
  EXPECT_TRUE(v.transform(cv::Mat()).empty());
}

TEST(Vocabulary, SamePlaceScoresHigherThanOthers) {
  Synthetic data = trained().data;  // the same centres, new noise
  const ss::Vocabulary& v = trained().vocabulary;
  for (int p = 0; p < kPlaces; p += 5) {
    const ss::BowVector train_bow = v.transform(trained().images[static_cast<std::size_t>(p)]);
    EXPECT_NEAR(ss::Vocabulary::score(train_bow, train_bow), 1.0, 1e-12);
    const ss::BowVector again = v.transform(data.view(p));
    const double same = ss::Vocabulary::score(again, train_bow);
    EXPECT_GT(same, 0.6) << "place " << p;
    for (int q = 0; q < kPlaces; ++q) {
      if (q == p) continue;
      const double other = ss::Vocabulary::score(again, v.transform(trained().images[static_cast<std::size_t>(q)]));
      EXPECT_LT(other, same) << "place " << p << " vs " << q;
      EXPECT_GE(other, 0.0);
    }
  }
  EXPECT_DOUBLE_EQ(ss::Vocabulary::score({{1, 1.0}}, {{2, 1.0}}), 0.0);
  EXPECT_DOUBLE_EQ(ss::Vocabulary::score({{1, 0.5}, {2, 0.5}}, {{2, 1.0}}), 0.5);
}

TEST(Vocabulary, TrainingIsDeterministic) {
  const auto again = ss::Vocabulary::train(trained().images, 4, 3, 1);
  ASSERT_TRUE(again) << again.error();
  EXPECT_EQ(again->words(), trained().vocabulary.words());
  for (const cv::Mat& image : trained().images)
    EXPECT_EQ(again->transform(image), trained().vocabulary.transform(image));
}

TEST(Vocabulary, SaveLoadRoundTripGivesIdenticalVectors) {
  for (const std::string name : {"voc.yml.gz", "voc.yml"}) {
    const std::string path = tempPath(name);
    const ss::Vocabulary& v = trained().vocabulary;
    const auto saved = v.save(path);
    ASSERT_TRUE(saved) << saved.error();
    const auto loaded = ss::Vocabulary::load(path);
    ASSERT_TRUE(loaded) << loaded.error();
    EXPECT_EQ(loaded->words(), v.words());
    EXPECT_EQ(loaded->descriptorBytes(), v.descriptorBytes());
    Synthetic data = trained().data;
    for (int p = 0; p < kPlaces; p += 3) {
      const cv::Mat d = data.view(p);
      EXPECT_EQ(loaded->transform(d), v.transform(d)) << name << " place " << p;
    }
    std::filesystem::remove(path);
  }
}

TEST(Vocabulary, LoadFailsNamingAMissingOrCorruptFile) {
  const std::string missing = tempPath("does_not_exist.yml.gz");
  auto r = ss::Vocabulary::load(missing);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find(missing), std::string::npos) << r.error();

  const std::string garbage = tempPath("garbage.yml");
  std::ofstream(garbage) << "%YAML:1.0\n---\nbranching: [1, 2\n  ::: {{ not yaml\n";
  r = ss::Vocabulary::load(garbage);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find(garbage), std::string::npos) << r.error();

  // Well-formed, but not a vocabulary.
  const std::string other = tempPath("other.yml");
  {
    cv::FileStorage fs(other, cv::FileStorage::WRITE);
    fs << "format"
       << "planetary_perception_vocabulary_1"
       << "branching" << 4 << "levels" << 3 << "bytes" << 32;
  }
  r = ss::Vocabulary::load(other);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find(other), std::string::npos) << r.error();

  EXPECT_FALSE(ss::Vocabulary().save(tempPath("empty.yml")));
  std::filesystem::remove(garbage);
  std::filesystem::remove(other);
}

TEST(Vocabulary, TrainRejectsBadInput) {
  EXPECT_FALSE(ss::Vocabulary::train(trained().images, 1, 3));
  EXPECT_FALSE(ss::Vocabulary::train(trained().images, 4, 0));
  EXPECT_FALSE(ss::Vocabulary::train({}, 4, 3));
  std::vector<cv::Mat> mixed{trained().images[0], cv::Mat(10, 61, CV_8U, cv::Scalar(0))};
  const auto r = ss::Vocabulary::train(mixed, 4, 3);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("61"), std::string::npos) << r.error();
}

TEST(PlaceRecognition, DatabaseReturnsTheRightKeyframeFirst) {
  const ss::Vocabulary& v = trained().vocabulary;
  ss::KeyframeDatabase db;
  std::vector<ss::BowVector> bows;
  for (int p = 0; p < kPlaces; ++p) {
    bows.push_back(v.transform(trained().images[static_cast<std::size_t>(p)]));
    db.add(100 + p, bows.back());
  }
  EXPECT_EQ(db.size(), kPlaces);
  Synthetic data = trained().data;
  for (int p = 0; p < kPlaces; p += 4) {
    const ss::BowVector query = v.transform(data.view(p));
    const auto found = db.query(query, 0.0, {}, 5);
    ASSERT_FALSE(found.empty());
    EXPECT_LE(found.size(), 5u);
    EXPECT_EQ(found[0].keyframe, 100 + p);
    for (std::size_t i = 0; i < found.size(); ++i) {
      EXPECT_NEAR(found[i].score, ss::Vocabulary::score(query, bows[static_cast<std::size_t>(found[i].keyframe - 100)]),
                  1e-9);
      if (i > 0) {
        EXPECT_LE(found[i].score, found[i - 1].score);
      }
    }
    // Excluded keyframes (the query's neighbours) are skipped.
    const auto without = db.query(query, 0.0, {100 + p}, 5);
    for (const ss::PlaceCandidate& c : without) EXPECT_NE(c.keyframe, 100 + p);
    ASSERT_FALSE(without.empty());
    EXPECT_EQ(without[0].keyframe, found[1].keyframe);
    // A high minimum score keeps only the right place.
    const auto strict = db.query(query, 0.5 * (found[0].score + found[1].score));
    ASSERT_EQ(strict.size(), 1u);
    EXPECT_EQ(strict[0].keyframe, 100 + p);
  }
  db.clear();
  EXPECT_EQ(db.size(), 0);
  EXPECT_TRUE(db.query(bows[0], 0.0).empty());
}
