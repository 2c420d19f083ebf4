// Ensembles: one scene file, many members (docs/scenes.md, `[ensemble]`). A member is the scene
// with some of its values changed: its insertion seed (replicas) and any of the keys a parameter
// study varies (materials, interaction coefficients, the drum's rotation, counts and fractions,
// semi-axes), as lists zipped or crossed, or a Latin hypercube over ranges. Keys that would change
// what the scene models, or how it is integrated, are refused with the reason.
//
// Each member's scene is the file's TOML with its values set and `[ensemble]` removed, parsed
// and validated like any scene; so a member can also be run alone from its own text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tumbler::io {

struct EnsembleParameter {
  std::string key;  // as written in [ensemble.vary], e.g. "interaction_default.friction"
  double value = 0;
};

struct EnsembleMember {
  int index = 0;                             // 0 .. members - 1
  int set = 0;                               // parameter set (members of one set differ in seed only)
  int replica = 0;                           // 0 .. replicas - 1 within its set
  std::int64_t seed = 0;                     // the member's simulation.seed
  std::vector<EnsembleParameter> parameters; // the varied keys, in [ensemble.vary]'s order
  std::string scene_text;                    // the member's complete scene, without [ensemble]
  std::string name() const;                  // "member_007"
  std::string describe() const;              // "friction = 0.4, seed = 7"
};

struct Ensemble {
  bool enabled = false;          // the scene has an [ensemble] table
  std::string mode;              // "seeds", "zip", "cross" or "latin_hypercube"
  int replicas = 1;              // seeds per parameter set
  int sets = 1;                  // parameter sets
  std::vector<std::string> keys; // varied keys
  std::vector<EnsembleMember> members;
};

// The ensemble of the scene text (an Ensemble with enabled = false when it has no [ensemble]
// table). Every member is parsed as a scene here, so a bad value is reported before any run,
// naming the member. Throws tumbler::Error (file, key path, value, reason, what is valid).
Ensemble expand_ensemble(const std::string& text, const std::string& source_name);

// Members as CSV (index, set, replica, seed, one column per key), for calibration scripts.
std::string ensemble_members_csv(const Ensemble& e);

}  // namespace tumbler::io
