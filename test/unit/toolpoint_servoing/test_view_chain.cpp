// The view chain: each view registered onto the previous accepted one, the direct registration onto
// the context kept when it agrees and replaced when it fails or disagrees. The direct registrations
// here are given (a fake registrar onto the context); the chain's own are real SeqSLAM ones between
// crops of one texture.
#include <gtest/gtest.h>

#include "planetary_perception/toolpoint_servoing/view_chain.h"
#include "texture.h"

namespace tp = planetary_perception::toolpoint;

namespace {

using tp::test::texture;

struct Scene {
  cv::Mat context = texture(1200, 900, 7);
  const cv::Size view_size{480, 360};
  cv::Mat view(cv::Point at) const { return context(cv::Rect(at, view_size)).clone(); }
  static tp::Similarity truth(cv::Point at) { return {1.0, 0.0, double(at.x), double(at.y)}; }
};

tp::Registration succeeded(const tp::Similarity& s) {
  tp::Registration r;
  r.status = tp::RegistrationStatus::kSuccess;
  r.method = "given";
  r.query_to_reference = s;
  r.inliers = r.correspondences = 10;
  return r;
}

tp::Registration failed() {
  tp::Registration r;
  r.status = tp::RegistrationStatus::kCriteriaFailed;
  r.message = "given failure";
  return r;
}

tp::RegistrationPrior priorAt(const tp::Similarity& s) { return {s, true}; }

double offPx(const tp::Similarity& a, const tp::Similarity& b) {
  return tp::cornerError(a.matrix(), b.matrix(), 480, 360);
}

std::unique_ptr<tp::ViewChain> enabledChain() {
  tp::ViewChainOptions o;
  o.enabled = true;
  std::string error;
  auto chain = tp::ViewChain::make(o, &error);
  EXPECT_TRUE(chain) << error;
  return chain;
}

}  // namespace

TEST(ViewChain, FirstViewIsTheDirectRegistrationAlone) {
  const Scene scene;
  auto chain = enabledChain();
  const cv::Point at(300, 200);
  const tp::Registration r =
      chain->registerView(scene.view(at), priorAt(Scene::truth(at)), [&](const tp::RegistrationPrior& p) {
        EXPECT_EQ(p.query_to_reference.tx, Scene::truth(at).tx);  // the caller's prior, untouched
        return succeeded(Scene::truth(at));
      });
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.method, "given");
  EXPECT_EQ(chain->lastChained().status, tp::RegistrationStatus::kBadInput);  // none tried
}

TEST(ViewChain, ReplacesAFailedOrDisagreeingDirectRegistrationAndKeepsAnAgreeingOne) {
  const Scene scene;
  auto chain = enabledChain();
  const cv::Point first(300, 200), second(340, 230), third(370, 250), fourth(400, 280);
  ASSERT_TRUE(chain
                  ->registerView(scene.view(first), priorAt(Scene::truth(first)),
                                 [&](const tp::RegistrationPrior&) { return succeeded(Scene::truth(first)); })
                  .ok());

  // A prior 20 px off (the motion's estimate): the direct registration gets the chained one instead.
  const tp::Similarity rough{1.0, 0.0, second.x + 14.0, second.y - 14.0};
  tp::RegistrationPrior seen;
  tp::Registration r = chain->registerView(scene.view(second), priorAt(rough), [&](const tp::RegistrationPrior& p) {
    seen = p;
    return failed();
  });
  ASSERT_TRUE(chain->lastChained().ok()) << chain->lastChained().message;
  EXPECT_LT(offPx(seen.query_to_reference, Scene::truth(second)), 2.0);
  ASSERT_TRUE(r.ok()) << r.message;  // the direct one failed: the chained one
  EXPECT_NE(r.message.find("direct registration failed"), std::string::npos) << r.message;
  EXPECT_LT(offPx(r.query_to_reference, Scene::truth(second)), 2.0);
  // Its inliers are in context pixels, like a direct registration's.
  ASSERT_FALSE(r.inlier_matches.empty());
  const tp::Correspondence& m = r.inlier_matches.front();
  EXPECT_NEAR(m.reference.x, m.query.x + second.x, 2.0);
  EXPECT_NEAR(m.reference.y, m.query.y + second.y, 2.0);

  // A direct registration a scale step off (a look-alike place): replaced.
  tp::Similarity step = Scene::truth(third);
  step.scale = 1.2;
  r = chain->registerView(scene.view(third), priorAt(Scene::truth(third)),
                          [&](const tp::RegistrationPrior&) { return succeeded(step); });
  ASSERT_TRUE(r.ok());
  EXPECT_NE(r.message.find("disagreed by scale +20.0 %"), std::string::npos) << r.message;
  EXPECT_LT(offPx(r.query_to_reference, Scene::truth(third)), 2.0);

  // One 3 px off: it agrees and is kept as it is (the chain does not accumulate errors).
  const tp::Similarity near{1.0, 0.0, fourth.x + 3.0, double(fourth.y)};
  r = chain->registerView(scene.view(fourth), priorAt(Scene::truth(fourth)),
                          [&](const tp::RegistrationPrior&) { return succeeded(near); });
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.method, "given");
  EXPECT_TRUE(r.message.empty()) << r.message;
  EXPECT_EQ(r.query_to_reference.tx, near.tx);
}

TEST(ViewChain, DisabledOrResetItIsTheDirectRegistration) {
  const Scene scene;
  tp::ViewChainOptions o;  // enabled = false: the paper's servo
  auto off = tp::ViewChain::make(o);
  ASSERT_TRUE(off);
  const cv::Point first(300, 200), second(340, 230);
  ASSERT_TRUE(off->registerView(scene.view(first), priorAt(Scene::truth(first)),
                                [&](const tp::RegistrationPrior&) { return succeeded(Scene::truth(first)); })
                  .ok());
  EXPECT_FALSE(off->registerView(scene.view(second), priorAt(Scene::truth(second)),
                                 [&](const tp::RegistrationPrior&) { return failed(); })
                   .ok());

  auto chain = enabledChain();
  ASSERT_TRUE(chain
                  ->registerView(scene.view(first), priorAt(Scene::truth(first)),
                                 [&](const tp::RegistrationPrior&) { return succeeded(Scene::truth(first)); })
                  .ok());
  chain->reset();  // a new goal: no previous view
  EXPECT_FALSE(chain
                   ->registerView(scene.view(second), priorAt(Scene::truth(second)),
                                  [&](const tp::RegistrationPrior&) { return failed(); })
                   .ok());
}

TEST(ViewChain, RefusesUnusableOptionsNamingThem) {
  tp::ViewChainOptions o;
  o.max_translation_disagreement_px = 0;
  std::string error;
  EXPECT_FALSE(tp::ViewChain::make(o, &error));
  EXPECT_NE(error.find("max_translation_disagreement_px"), std::string::npos) << error;
  o = {};
  o.registration.method = "surf";
  EXPECT_FALSE(tp::ViewChain::make(o, &error));
  EXPECT_NE(error.find("registration: method"), std::string::npos) << error;
}

TEST(ViewChain, AViewToMeasureFromGivesTheLinkAndThePriorButReplacesNothing) {
  // ServoStep::probe: the first view is kept with an unverified registration (the first prior),
  // the next is measured against it.
  const Scene scene;
  auto chain = enabledChain();
  const cv::Point first(300, 200), second(340, 230);
  const tp::Similarity assumed{1.0, 0.0, first.x + 25.0, first.y - 20.0};  // the prior: 32 px off
  chain->measureFrom(scene.view(first), assumed);
  const tp::Similarity moved = assumed.compose(tp::Similarity{1.0, 0.0, 40.0, 30.0});  // the move's prediction
  tp::RegistrationPrior seen;
  tp::Registration r = chain->registerView(scene.view(second), priorAt(moved), [&](const tp::RegistrationPrior& p) {
    seen = p;
    return succeeded(Scene::truth(second));
  });
  ASSERT_TRUE(chain->lastLink());
  EXPECT_NEAR(chain->lastLink()->scale, 1.0, 0.01);
  EXPECT_NEAR(chain->lastLink()->tx, 40.0, 2.0);
  EXPECT_NEAR(chain->lastLink()->ty, 30.0, 2.0);
  EXPECT_LT(offPx(seen.query_to_reference, moved), 3.0);  // the prior: the assumed one and the link
  // The direct registration disagrees with the assumed registration by 32 px, and is kept.
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.method, "given");
  EXPECT_EQ(r.query_to_reference.tx, Scene::truth(second).tx);
  // Its failure is not covered by the unverified one either.
  chain->measureFrom(scene.view(first), assumed);
  r = chain->registerView(scene.view(second), priorAt(moved), [&](const tp::RegistrationPrior&) { return failed(); });
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(chain->lastLink());
  // An accepted view is verified again: the next failure is replaced by the chain.
  chain->reset();
  EXPECT_FALSE(chain->lastLink());
}
