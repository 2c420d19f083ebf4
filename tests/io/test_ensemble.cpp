// Tests io/ensemble: [ensemble] expands into member scenes whose values are the ones asked for
// (seeds, zipped and crossed lists, a Latin hypercube that puts one sample in every stratum of
// every range), each a valid scene; keys that would change the model, and bad lists, are refused
// with the key and why; a scene with [ensemble] is not taken for one scene.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/ensemble.hpp"
#include "io/scene_reader.hpp"

namespace {

using tumbler::Error;
using tumbler::io::Ensemble;
using tumbler::io::expand_ensemble;
using tumbler::io::parse_scene;

const char* const kScene = R"(
[simulation]
dt = 1e-5
end_time = 0.1
seed = 40

[[material]]
name = "glass"
youngs_modulus = 1e7

[interaction_default]
friction = 0.3

[[species]]
name = "small"
radius = 0.002
count = 50

[[species]]
name = "grain"
shape = "superquadric"
semi_axes = [0.002, 0.004, 0.002]
count = 20

[wall.drum]
radius = 0.04
length = 0.03
rpm = 30

[insertion]
region = { type = "cylinder", center = [0, 0, 0], axis = [0, 1, 0], radius = 0.03, length = 0.025 }
)";

Ensemble expand(const std::string& ensemble) { return expand_ensemble(std::string(kScene) + ensemble, "sweep.toml"); }

// The message of the Error that `f` throws ("" when it throws none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Ensemble, ASceneWithoutOneHasNone) {
  const Ensemble e = expand_ensemble(kScene, "one.toml");
  EXPECT_FALSE(e.enabled);
  EXPECT_TRUE(e.members.empty());
}

TEST(Ensemble, ReplicasTakeConsecutiveSeedsOrTheGivenOnes) {
  const Ensemble a = expand("[ensemble]\nreplicas = 3\n");
  ASSERT_EQ(a.members.size(), 3u);
  EXPECT_EQ(a.mode, "seeds");
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.members[std::size_t(k)].seed, 40 + k);
    const auto s = parse_scene(a.members[std::size_t(k)].scene_text, "member");
    EXPECT_EQ(s.simulation.seed, std::uint64_t(40 + k));
    EXPECT_DOUBLE_EQ(s.interaction_default.friction, 0.3);  // nothing else changed
  }
  const Ensemble b = expand("[ensemble]\nseeds = [7, 100]\n");
  ASSERT_EQ(b.members.size(), 2u);
  EXPECT_EQ(b.members[1].seed, 100);
  EXPECT_NE(error_of([] { expand("[ensemble]\nseeds = [7, 100]\nreplicas = 3\n"); }).find("as many seeds as replicas"), std::string::npos);
}

TEST(Ensemble, ZippedListsGoTogetherAndReachTheScene) {
  const Ensemble e = expand(
      "[ensemble]\nreplicas = 2\n[ensemble.vary]\n\"interaction_default.friction\" = [0.2, 0.6]\n"
      "\"species.small.count\" = [30, 80]\n\"wall.drum.period\" = [1.0, 4.0]\n\"species.grain.semi_axes[1]\" = [0.003, 0.005]\n"
      "\"material.glass.youngs_modulus\" = [2e7, 3e7]\n");
  EXPECT_EQ(e.mode, "zip");
  ASSERT_EQ(e.members.size(), 4u);  // 2 sets x 2 seeds, seeds inner
  EXPECT_EQ(e.members[1].set, 0);
  EXPECT_EQ(e.members[1].replica, 1);
  EXPECT_EQ(e.members[2].set, 1);
  EXPECT_EQ(e.members[0].seed, e.members[2].seed);  // the same seeds in every set
  const auto s = parse_scene(e.members[3].scene_text, "member 3");
  EXPECT_DOUBLE_EQ(s.interaction_default.friction, 0.6);
  EXPECT_EQ(s.species[0].count, 80);
  EXPECT_DOUBLE_EQ(s.species[1].semi_axes[1], 0.005);
  EXPECT_DOUBLE_EQ(s.species[1].semi_axes[0], 0.002);
  EXPECT_DOUBLE_EQ(s.materials[0].youngs_modulus, 3e7);
  // The period replaces the base scene's rpm (one of the three turns the drum).
  EXPECT_NEAR(s.drum.angular_velocity, 2 * M_PI / 4.0, 1e-15);
  EXPECT_NE(error_of([] { expand("[ensemble]\n[ensemble.vary]\n\"interaction_default.friction\" = [0.2, 0.6]\n\"species.small.count\" = [30]\n"); })
                .find("zipped lists go together"),
            std::string::npos);
}

TEST(Ensemble, CrossedListsMakeEveryCombinationFirstKeySlowest) {
  const Ensemble e = expand(
      "[ensemble]\nmode = \"cross\"\n[ensemble.vary]\n\"interaction_default.friction\" = [0.2, 0.4, 0.6]\n"
      "\"interaction_default.rolling_friction\" = [0.0, 0.1]\n");
  ASSERT_EQ(e.members.size(), 6u);
  std::set<std::pair<double, double>> seen;
  for (const auto& m : e.members) {
    const auto s = parse_scene(m.scene_text, m.name());
    EXPECT_DOUBLE_EQ(s.interaction_default.friction, m.parameters[0].value);
    EXPECT_DOUBLE_EQ(s.interaction_default.rolling_friction, m.parameters[1].value);
    seen.insert({m.parameters[0].value, m.parameters[1].value});
  }
  EXPECT_EQ(seen.size(), 6u);
  EXPECT_DOUBLE_EQ(e.members[1].parameters[0].value, 0.2);
  EXPECT_DOUBLE_EQ(e.members[1].parameters[1].value, 0.1);
  EXPECT_DOUBLE_EQ(e.members[2].parameters[0].value, 0.4);
}

TEST(Ensemble, LatinHypercubePutsOneSampleInEveryStratumOfEveryRange) {
  const std::string text =
      "[ensemble]\nmode = \"latin_hypercube\"\nsamples = 16\n[ensemble.vary]\n\"interaction_default.friction\" = [0.1, 0.9]\n"
      "\"interaction_default.rolling_friction\" = [0.0, 0.2]\n";
  const Ensemble e = expand(text);
  ASSERT_EQ(e.members.size(), 16u);
  for (int d = 0; d < 2; ++d) {
    const double lo = d == 0 ? 0.1 : 0.0, hi = d == 0 ? 0.9 : 0.2;
    std::vector<int> strata;
    for (const auto& m : e.members) {
      const double x = m.parameters[std::size_t(d)].value;
      ASSERT_GE(x, lo);
      ASSERT_LT(x, hi);
      strata.push_back(int(std::floor((x - lo) / (hi - lo) * 16)));
    }
    std::sort(strata.begin(), strata.end());
    for (int k = 0; k < 16; ++k) EXPECT_EQ(strata[std::size_t(k)], k) << "key " << d;
  }
  // Reproducible from its seed, and another seed samples elsewhere.
  const Ensemble again = expand(text);
  EXPECT_EQ(again.members[5].parameters[0].value, e.members[5].parameters[0].value);
  const Ensemble reseeded = expand_ensemble(std::string(kScene) + "[ensemble]\nmode = \"latin_hypercube\"\nsamples = 16\nsample_seed = 9\n"
                                            "[ensemble.vary]\n\"interaction_default.friction\" = [0.1, 0.9]\n", "sweep.toml");
  EXPECT_NE(reseeded.members[5].parameters[0].value, e.members[5].parameters[0].value);
  EXPECT_NE(error_of([] { expand("[ensemble]\nmode = \"latin_hypercube\"\n[ensemble.vary]\n\"interaction_default.friction\" = [0.1, 0.9]\n"); })
                .find("needs samples"),
            std::string::npos);
  EXPECT_NE(error_of([] { expand("[ensemble]\nmode = \"latin_hypercube\"\nsamples = 4\n[ensemble.vary]\n\"interaction_default.friction\" = [0.9, 0.1]\n"); })
                .find("range [lo, hi]"),
            std::string::npos);
}

TEST(Ensemble, KeysThatChangeTheModelAreRefusedWithTheReason) {
  struct Case {
    const char* key;
    const char* values;
    const char* says;
  };
  const Case cases[] = {
      {"simulation.dt", "[1e-5, 2e-5]", "one clock"},
      {"simulation.seed", "[1, 2]", "replicas, seeds"},
      {"species.grain.blockiness[0]", "[2, 4]", "the shape"},
      {"numerics.skin", "[1e-4, 2e-4]", "integrated"},
      {"wall.drum.radius", "[0.04, 0.05]", "what the scene models"},
      {"species.nosuch.count", "[1, 2]", "no [[species]] is named 'nosuch'"},
      {"insertion.region.nosuch", "[1, 2]", "cannot be varied"},
      {"nosuch.friction", "[1, 2]", "the scene has no [nosuch]"},
      {"species[5].count", "[1, 2]", "past the scene's 2 [[species]]"},
      {"species.small.count", "[10.5, 20]", "not a whole number"},
      {"interaction_default.friction", "\"high\"", "a non-empty list of numbers"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of([&] { expand(std::string("[ensemble]\n[ensemble.vary]\n\"") + c.key + "\" = " + c.values + "\n"); });
    EXPECT_NE(msg.find(c.says), std::string::npos) << c.key << ": " << msg;
    EXPECT_NE(msg.find(c.key), std::string::npos) << "the message names the key: " << msg;
  }
  // A member whose value the scene would refuse is reported as that member, before any run.
  const std::string bad = error_of([] { expand("[ensemble]\n[ensemble.vary]\n\"interaction_default.friction\" = [0.3, -1]\n"); });
  EXPECT_NE(bad.find("member_001"), std::string::npos) << bad;
  EXPECT_NE(bad.find("friction"), std::string::npos) << bad;
  EXPECT_NE(error_of([] { expand("[ensemble]\nmode = \"sideways\"\n"); }).find("not a mode"), std::string::npos);
  EXPECT_NE(error_of([] { expand("[ensemble]\nmembers = 4\n"); }).find("members"), std::string::npos);
}

TEST(Ensemble, AnEnsembleFileIsNotTakenForOneScene) {
  const std::string msg = error_of([] { parse_scene(std::string(kScene) + "[ensemble]\nreplicas = 2\n", "sweep.toml"); });
  EXPECT_NE(msg.find("an ensemble of scenes"), std::string::npos) << msg;
}

TEST(Ensemble, MembersCsvListsEveryMemberAndItsValues) {
  const Ensemble e = expand("[ensemble]\nreplicas = 2\n[ensemble.vary]\n\"interaction_default.friction\" = [0.25, 0.5]\n");
  EXPECT_EQ(tumbler::io::ensemble_members_csv(e),
            "member,set,replica,seed,interaction_default.friction\n0,0,0,40,0.25\n1,0,1,41,0.25\n2,1,0,40,0.5\n3,1,1,41,0.5\n");
}

}  // namespace
