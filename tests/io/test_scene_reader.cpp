// Tests io/scene_reader: every bad input is a tumbler::Error (never a crash) whose message names
// the key, hints at what is valid and, where the problem has a line, gives "file:line"; good
// inputs give the documented defaults and unit conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/scene_reader.hpp"

namespace {

using tumbler::Error;
using tumbler::Scene;
using tumbler::io::parse_scene;

const char* const kFile = "scene.toml";
const double kPi = 3.141592653589793238462643383279502884;

// A valid scene in named sections; a bad case replaces one section (or appends to "extra").
const std::vector<std::pair<std::string, std::string>> kBase = {
    {"simulation", "[simulation]\ndt = 1e-5\nend_time = 1.0\n"},
    {"materials",
     "[[material]]\nname = \"glass\"\ndensity = 2500\nyoungs_modulus = 1e8\npoisson_ratio = 0.25\n\n"
     "[[material]]\nname = \"steel\"\nyoungs_modulus = 2e11\n"},
    {"interactions", "[interaction_default]\nrestitution = 0.5\nfriction = 0.3\n"},
    {"species",
     "[[species]]\nname = \"small\"\nradius = 0.002\nmaterial = \"glass\"\nmass_fraction = 0.5\n\n"
     "[[species]]\nname = \"large\"\nshape = \"superquadric\"\nsemi_axes = [0.003, 0.006, 0.003]\n"
     "blockiness = [2, 2]\nmaterial = \"glass\"\nmass_fraction = 0.5\n"},
    {"walls", "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 2.0\n"},
    {"insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.04, -0.06, -0.04], hi = [0.04, 0.06, 0.04] }\n"
     "total_count = 1000\n"},
    {"extra", ""},
};

std::string make_scene(const std::map<std::string, std::string>& replace) {
  std::string text;
  for (const auto& [name, body] : kBase) {
    auto it = replace.find(name);
    text += (it != replace.end() ? it->second : body) + "\n";
  }
  return text;
}

struct BadCase {
  const char* label;
  const char* section;              // section of kBase replaced by `text`
  const char* text;                 // "#!" marks the line the message must name (if any)
  std::vector<const char*> expect;  // substrings of the message: the key, a hint of what is valid
};

const char* kTwoCountSpecies =
    "[[species]]\nname = \"small\"\nradius = 0.002\nmaterial = \"glass\"\ncount = 10\n\n"
    "[[species]]\nname = \"large\"\nradius = 0.004\nmaterial = \"glass\"\ncount = 5\n";

const std::vector<BadCase> kBadCases = {
    // --- malformed TOML and structure
    {"malformed_toml", "simulation", "[simulation]\ndt = = 1e-5 #!\nend_time = 1\n", {"malformed TOML", "TOML"}},
    {"unterminated_string", "materials", "[[material]]\nname = \"glass #!\nyoungs_modulus = 1e8\n", {"malformed TOML"}},
    {"unknown_top_level", "extra", "[numerik] #!\nskin = 0.001\n", {"numerik", "did you mean 'numerics'?"}},
    {"unknown_key_material",
     "materials",
     "[[material]]\nname = \"glass\"\nyoungs_modulos = 1e8 #!\n[[material]]\nname = \"steel\"\nyoungs_modulus = 1e9\n",
     {"material[0].youngs_modulos", "did you mean 'youngs_modulus'?", "youngs_modulus"}},
    {"unknown_key_drum",
     "walls",
     "[wall.drum]\nradius = 0.07\nlenght = 0.14 #!\nmantle_material = \"steel\"\nperiod = 2\n",
     {"wall.drum.lenght", "did you mean 'length'?"}},
    {"simulation_not_table", "simulation", "simulation = 5 #!\n", {"simulation", "expected a table"}},
    {"missing_simulation", "simulation", "", {"simulation", "dt and end_time"}},
    {"species_not_array",
     "species",
     "[species] #!\nname = \"small\"\nradius = 0.002\nmaterial = \"glass\"\ncount = 3\n",
     {"species", "array of tables", "[[species]]"}},
    // --- [simulation]
    {"dt_string",
     "simulation",
     "[simulation]\ndt = \"fast\" #!\nend_time = 1\n",
     {"simulation.dt", "\"fast\"", "expected a number", "> 0"}},
    {"dt_zero", "simulation", "[simulation]\ndt = 0 #!\nend_time = 1\n", {"simulation.dt", "value 0", "> 0", "(s)"}},
    {"dt_negative", "simulation", "[simulation]\ndt = -1e-5 #!\nend_time = 1\n", {"simulation.dt", "-1e-05", "> 0"}},
    {"dt_nan", "simulation", "[simulation]\ndt = nan #!\nend_time = 1\n", {"simulation.dt", "finite"}},
    {"dt_missing", "simulation", "[simulation] #!\nend_time = 1\n", {"simulation.dt", "required", "> 0"}},
    {"dt_above_end_time", "simulation", "[simulation]\ndt = 2 #!\nend_time = 1\n", {"simulation.dt", "end_time"}},
    {"end_time_negative", "simulation", "[simulation]\ndt = 1e-5\nend_time = -1 #!\n", {"simulation.end_time", "> 0"}},
    {"gravity_two_numbers",
     "simulation",
     "[simulation]\ndt = 1e-5\nend_time = 1\ngravity = [0, -9.81] #!\n",
     {"simulation.gravity", "has 2 elements", "3 numbers"}},
    {"gravity_string_element",
     "simulation",
     "[simulation]\ndt = 1e-5\nend_time = 1\ngravity = [0, \"a\", 1] #!\n",
     {"simulation.gravity", "element 1", "3 numbers"}},
    {"precision_unknown",
     "simulation",
     "[simulation]\ndt = 1e-5\nend_time = 1\nprecision = \"half\" #!\n",
     {"simulation.precision", "\"half\"", "\"double\", \"float\""}},
    {"precision_typo",
     "simulation",
     "[simulation]\ndt = 1e-5\nend_time = 1\nprecision = \"doubel\" #!\n",
     {"simulation.precision", "did you mean \"double\"?"}},
    {"seed_negative",
     "simulation",
     "[simulation]\ndt = 1e-5\nend_time = 1\nseed = -3 #!\n",
     {"simulation.seed", "integer >= 0"}},
    {"seed_float",
     "simulation",
     "[simulation]\ndt = 1e-5\nend_time = 1\nseed = 1.5 #!\n",
     {"simulation.seed", "expected an integer"}},
    // --- [[material]]
    {"no_material", "materials", "", {"material", "at least one [[material]]"}},
    {"density_zero",
     "materials",
     "[[material]]\nname = \"glass\"\ndensity = 0 #!\nyoungs_modulus = 1e8\n[[material]]\nname = \"steel\"\n"
     "youngs_modulus = 1e9\n",
     {"material[0].density", "> 0", "kg/m^3"}},
    {"youngs_negative",
     "materials",
     "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e8\n[[material]]\nname = \"steel\"\nyoungs_modulus = -2 #!\n",
     {"material[1].youngs_modulus", "> 0", "Pa"}},
    {"youngs_missing",
     "materials",
     "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e8\n[[material]] #!\nname = \"steel\"\n",
     {"material[1].youngs_modulus", "required"}},
    {"poisson_half",
     "materials",
     "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e8\npoisson_ratio = 0.5 #!\n[[material]]\nname = \"steel\"\n"
     "youngs_modulus = 1e9\n",
     {"material[0].poisson_ratio", "(-1, 0.5)"}},
    {"poisson_minus_one",
     "materials",
     "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e8\npoisson_ratio = -1 #!\n[[material]]\nname = \"steel\"\n"
     "youngs_modulus = 1e9\n",
     {"material[0].poisson_ratio", "(-1, 0.5)"}},
    {"material_duplicate",
     "materials",
     "[[material]]\nname = \"glass\"\nyoungs_modulus = 1e8\n[[material]]\nname = \"glass\" #!\nyoungs_modulus = 1e9\n",
     {"material[1].name", "duplicate", "unique"}},
    {"material_name_empty",
     "materials",
     "[[material]]\nname = \"\" #!\nyoungs_modulus = 1e8\n",
     {"material[0].name", "empty"}},
    // --- interactions
    {"restitution_zero",
     "interactions",
     "[interaction_default]\nrestitution = 0 #!\n",
     {"interaction_default.restitution", "(0, 1]"}},
    {"restitution_above_one",
     "interactions",
     "[[interaction]]\nmaterials = [\"glass\", \"steel\"]\nrestitution = 1.2 #!\n",
     {"interaction[0].restitution", "(0, 1]"}},
    {"friction_negative",
     "interactions",
     "[interaction_default]\nfriction = -0.1 #!\n",
     {"interaction_default.friction", ">= 0"}},
    {"rolling_friction_negative",
     "interactions",
     "[[interaction]]\nmaterials = [\"glass\", \"glass\"]\nrolling_friction = -1 #!\n",
     {"interaction[0].rolling_friction", ">= 0"}},
    {"interaction_unknown_material",
     "interactions",
     "[[interaction]]\nmaterials = [\"glass\", \"stel\"] #!\n",
     {"interaction[0].materials", "unknown material \"stel\"", "did you mean \"steel\"?", "\"glass\", \"steel\""}},
    {"interaction_one_material",
     "interactions",
     "[[interaction]]\nmaterials = [\"glass\"] #!\n",
     {"interaction[0].materials", "expected 2", "two material names"}},
    {"interaction_duplicate_pair",
     "interactions",
     "[[interaction]]\nmaterials = [\"glass\", \"steel\"]\n[[interaction]]\nmaterials = [\"steel\", \"glass\"] #!\n",
     {"interaction[1].materials", "already", "at most once"}},
    // --- [[species]]
    {"no_species", "species", "", {"species", "at least one [[species]]"}},
    {"radius_zero",
     "species",
     "[[species]]\nname = \"s\"\nradius = 0 #!\nmaterial = \"glass\"\nmass_fraction = 1\n",
     {"species[0].radius", "> 0", "(m)"}},
    {"radius_missing",
     "species",
     "[[species]] #!\nname = \"s\"\nmaterial = \"glass\"\nmass_fraction = 1\n",
     {"species[0].radius", "required"}},
    {"radius_wrong_type",
     "species",
     "[[species]]\nname = \"s\"\nradius = \"2 mm\" #!\nmaterial = \"glass\"\nmass_fraction = 1\n",
     {"species[0].radius", "expected a number", "> 0"}},
    {"blockiness_low",
     "species",
     "[[species]]\nname = \"s\"\nshape = \"superquadric\"\nsemi_axes = [1e-3, 2e-3, 1e-3]\nblockiness = [1.5, 2] #!\n"
     "material = \"glass\"\nmass_fraction = 1\n",
     {"species[0].blockiness", "[2, 10]"}},
    {"blockiness_high",
     "species",
     "[[species]]\nname = \"s\"\nshape = \"superquadric\"\nsemi_axes = [1e-3, 2e-3, 1e-3]\nblockiness = [2, 11] #!\n"
     "material = \"glass\"\nmass_fraction = 1\n",
     {"species[0].blockiness", "element 1", "[2, 10]"}},
    {"semi_axis_zero",
     "species",
     "[[species]]\nname = \"s\"\nshape = \"superquadric\"\nsemi_axes = [1e-3, 0, 1e-3] #!\n"
     "material = \"glass\"\nmass_fraction = 1\n",
     {"species[0].semi_axes", "> 0"}},
    {"semi_axes_missing",
     "species",
     "[[species]] #!\nname = \"s\"\nshape = \"superquadric\"\nmaterial = \"glass\"\nmass_fraction = 1\n",
     {"species[0].semi_axes", "required", "[a, b, c]"}},
    {"sphere_with_semi_axes",
     "species",
     "[[species]]\nname = \"s\"\nradius = 1e-3\nsemi_axes = [1e-3, 1e-3, 1e-3] #!\nmaterial = \"glass\"\n"
     "mass_fraction = 1\n",
     {"species[0].semi_axes", "superquadric", "radius only"}},
    {"superquadric_with_radius",
     "species",
     "[[species]]\nname = \"s\"\nshape = \"superquadric\"\nradius = 1e-3 #!\nsemi_axes = [1e-3, 1e-3, 1e-3]\n"
     "material = \"glass\"\nmass_fraction = 1\n",
     {"species[0].radius", "semi_axes = [a, b, c]"}},
    {"shape_unknown",
     "species",
     "[[species]]\nname = \"s\"\nshape = \"cube\" #!\nradius = 1e-3\nmaterial = \"glass\"\nmass_fraction = 1\n",
     {"species[0].shape", "\"sphere\", \"superquadric\""}},
    {"species_unknown_material",
     "species",
     "[[species]]\nname = \"s\"\nradius = 1e-3\nmaterial = \"glas\" #!\nmass_fraction = 1\n",
     {"species[0].material", "unknown material", "did you mean \"glass\"?", "\"glass\", \"steel\""}},
    {"species_material_missing_two_materials",
     "species",
     "[[species]] #!\nname = \"s\"\nradius = 1e-3\nmass_fraction = 1\n",
     {"species[0].material", "required", "exactly one material"}},
    {"count_negative",
     "species",
     "[[species]]\nname = \"s\"\nradius = 1e-3\nmaterial = \"glass\"\ncount = -5 #!\n",
     {"species[0].count", "integer >= 0"}},
    {"count_and_fraction",
     "species",
     "[[species]]\nname = \"s\"\nradius = 1e-3\nmaterial = \"glass\"\ncount = 5\nmass_fraction = 1 #!\n",
     {"species[0].mass_fraction", "both", "exactly one of count"}},
    {"neither_count_nor_fraction",
     "species",
     "[[species]] #!\nname = \"s\"\nradius = 1e-3\nmaterial = \"glass\"\n",
     {"species[0].count", "neither", "exactly one of count"}},
    {"fractions_do_not_sum",
     "species",
     "[[species]]\nname = \"a\"\nradius = 1e-3\nmaterial = \"glass\"\nmass_fraction = 0.5 #!\n"
     "[[species]]\nname = \"b\"\nradius = 2e-3\nmaterial = \"glass\"\nmass_fraction = 0.4\n",
     {"mass_fraction", "sum to 0.9", "sum to 1 within 1e-6"}},
    {"fraction_above_one",
     "species",
     "[[species]]\nname = \"a\"\nradius = 1e-3\nmaterial = \"glass\"\nmass_fraction = 1.5 #!\n",
     {"species[0].mass_fraction", "[0, 1]"}},
    {"count_fraction_mixed",
     "species",
     "[[species]]\nname = \"a\"\nradius = 1e-3\nmaterial = \"glass\"\nmass_fraction = 1\n"
     "[[species]]\nname = \"b\"\nradius = 2e-3\nmaterial = \"glass\"\ncount = 4 #!\n",
     {"species[1].count", "every species uses count"}},
    {"species_duplicate_name",
     "species",
     "[[species]]\nname = \"a\"\nradius = 1e-3\nmaterial = \"glass\"\nmass_fraction = 0.5\n"
     "[[species]]\nname = \"a\" #!\nradius = 2e-3\nmaterial = \"glass\"\nmass_fraction = 0.5\n",
     {"species[1].name", "duplicate", "unique"}},
    // --- [insertion] and its consistency with species
    {"fractions_without_totals",
     "insertion",
     "[insertion] #!\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\n",
     {"insertion.total_count", "neither total_count nor total_mass", "total_mass"}},
    {"fractions_without_insertion", "insertion", "", {"insertion", "no [insertion]", "total_count or total_mass"}},
    {"counts_without_insertion", "insertion", "", {"insertion", "15 particles", "[insertion]"}},
    {"total_count_and_total_mass",
     "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\n"
     "total_count = 100\ntotal_mass = 0.5 #!\n",
     {"insertion.total_mass", "both", "at most one"}},
    // growth in place: a start size in (0, 1] with its time, one batch, no given particles, the
    // drum still until the particles have grown
    {"grow_from_zero", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 0 #!\ngrow_time = 0.1\n",
     {"insertion.grow_from", "(0, 1]"}},
    {"grow_from_above_one", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 1.5 #!\ngrow_time = 0.1\n",
     {"insertion.grow_from", "(0, 1]"}},
    {"grow_from_without_time", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 0.5\n", {"insertion.grow_time", "both or neither"}},
    {"grow_time_without_from", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_time = 0.1 #!\n", {"insertion.grow_time", "without grow_from"}},
    {"grow_time_not_positive", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 0.5\ngrow_time = 0 #!\n", {"insertion.grow_time", "> 0"}},
    {"grow_in_batches", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 0.5\ngrow_time = 0.1\nbatch_size = 10 #!\n",
     {"insertion.batch_size", "one batch"}},
    {"grow_while_drum_turns", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 0.5 #!\ngrow_time = 0.1\n",
     {"insertion.grow_from", "the drum starts turning at 0 s", "start_time >= insertion.grow_time"}},
    {"grow_with_given_particles", "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\ntotal_count = 100\n"
     "grow_from = 0.5 #!\ngrow_time = 0.1\n[[particle]]\nspecies = \"small\"\nposition = [0, 0, 0]\n",
     {"insertion.grow_from", "given particles", "inserted particles only"}},
    {"total_count_zero",
     "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\n"
     "total_count = 0 #!\n",
     {"insertion.total_count", "integer >= 1"}},
    {"region_outside_drum",
     "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.04, -0.08, -0.04], hi = [0.04, 0.06, 0.04] } #!\n"
     "total_count = 100\n",
     {"insertion.region", "outside the drum", "length/2 = 0.07"}},
    {"cylinder_region_too_wide",
     "insertion",
     "[insertion]\nregion = { type = \"cylinder\", center = [0, 0, 0], axis = [0, 1, 0], radius = 0.08, "
     "length = 0.1 } #!\ntotal_count = 100\n",
     {"insertion.region", "outside the drum", "radius = 0.07"}},
    {"region_type_unknown",
     "insertion",
     "[insertion]\nregion = { type = \"sphere\", center = [0, 0, 0] } #!\ntotal_count = 100\n",
     {"insertion.region.type", "\"box\", \"cylinder\""}},
    {"region_missing", "insertion", "[insertion] #!\ntotal_count = 100\n", {"insertion.region", "required", "box"}},
    {"box_hi_below_lo",
     "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [0.01, -0.01, -0.01], hi = [-0.01, 0.01, 0.01] } #!\n"
     "total_count = 100\n",
     {"insertion.region.hi", "component 0", "hi > lo"}},
    {"box_with_radius",
     "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01], radius = 1 } #!\n"
     "total_count = 100\n",
     {"insertion.region.radius", "unknown key", "type, lo, hi"}},
    {"every_steps_zero",
     "insertion",
     "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\n"
     "total_count = 100\nevery_steps = 0 #!\n",
     {"insertion.every_steps", "integer >= 1"}},
    // --- walls
    {"drum_radius_zero",
     "walls",
     "[wall.drum]\nradius = 0 #!\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 2\n",
     {"wall.drum.radius", "> 0"}},
    {"drum_period_and_rpm",
     "walls",
     "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 2\nrpm = 30 #!\n",
     {"wall.drum.rpm", "twice", "exactly one of period"}},
    {"drum_no_speed",
     "walls",
     "[wall.drum] #!\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\n",
     {"wall.drum.period", "speed is missing", "exactly one of period"}},
    {"drum_period_negative",
     "walls",
     "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = -2 #!\n",
     {"wall.drum.period", "> 0"}},
    // Caught by the scene fuzz target's checks: a finite period or rpm whose angular velocity is infinite.
    {"drum_period_underflows",
     "walls",
     "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 5e-324 #!\n",
     {"wall.drum.period", "too large to represent", "exactly one of period"}},
    {"drum_rpm_overflows",
     "walls",
     "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nrpm = 1e308 #!\n",
     {"wall.drum.rpm", "too large to represent"}},
    {"drum_axis_zero",
     "walls",
     "[wall.drum]\naxis = [0, 0, 0] #!\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 2\n",
     {"wall.drum.axis", "zero vector", "not all zero"}},
    {"drum_unknown_material",
     "walls",
     "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"iron\" #!\nperiod = 2\n",
     {"wall.drum.mantle_material", "unknown material", "\"glass\", \"steel\""}},
    {"drum_end_plates_not_bool",
     "walls",
     "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 2\nend_plates = 1 #!\n",
     {"wall.drum.end_plates", "true or false"}},
    {"plane_normal_zero",
     "walls",
     "[[wall.plane]]\npoint = [0, 0, -1]\nnormal = [0, 0, 0] #!\nmaterial = \"steel\"\n",
     {"wall.plane[0].normal", "zero vector"}},
    {"plane_point_missing",
     "walls",
     "[[wall.plane]] #!\nnormal = [0, 0, 1]\nmaterial = \"steel\"\n",
     {"wall.plane[0].point", "required"}},
    {"plane_half_length_alone",
     "walls",
     "[[wall.plane]]\npoint = [0, 0, -1]\nnormal = [0, 0, 1]\nmaterial = \"steel\"\nhalf_length_u = 0.1\n",
     {"wall.plane[0].half_length_v", "both"}},
    {"region_behind_plane",
     "walls",
     "[[wall.plane]]\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"steel\"\n",
     {"insertion.region", "behind wall.plane[0]"}},
    // --- output, checkpoint, numerics
    {"output_every_negative", "extra", "[output]\nevery = -0.1 #!\n", {"output.every", ">= 0"}},
    {"checkpoint_enabled_string",
     "extra",
     "[checkpoint]\nenabled = \"yes\" #!\n",
     {"checkpoint.enabled", "expected a boolean", "true or false"}},
    {"accumulation_unknown",
     "extra",
     "[numerics]\naccumulation = \"atomic\" #!\n",
     {"numerics.accumulation", "\"auto\", \"half_atomic\", \"half_scatter\", \"full\""}},
    {"damping_typo",
     "extra",
     "[numerics]\ndamping = \"ligghts\" #!\n",
     {"numerics.damping", "did you mean \"liggghts\"?"}},
    {"curvature_unknown",
     "extra",
     "[numerics]\ncurvature = \"median\" #!\n",
     {"numerics.curvature", "\"mean\", \"gaussian\", \"bounding\""}},
    {"newton_iterations_zero",
     "extra",
     "[numerics]\nnewton_max_iterations = 0 #!\n",
     {"numerics.newton_max_iterations", "[1, 1000]"}},
    {"newton_tolerance_zero",
     "extra",
     "[numerics]\nnewton_tolerance = 0 #!\n",
     {"numerics.newton_tolerance", "(0, 1)"}},
    {"guard_overlap_zero", "extra", "[numerics]\nguard_max_overlap = 0 #!\n", {"numerics.guard_max_overlap", "(0, 1]"}},
    {"guard_speed_factor_small", "extra", "[numerics]\nguard_speed_factor = 0.5 #!\n", {"numerics.guard_speed_factor", "[1, 1000000]"}},
    {"guard_every_zero", "extra", "[numerics]\nguard_every = 0 #!\n", {"numerics.guard_every", "[1, 1000000]"}},
    {"guard_not_boolean", "extra", "[numerics]\nguard = 1 #!\n", {"numerics.guard", "boolean"}},
    {"skin_negative", "extra", "[numerics]\nskin = -1e-3 #!\n", {"numerics.skin", ">= 0"}},
    // --- given particles (more in tests/io/test_initial_state.cpp)
    {"particle_unknown_species", "extra", "[[particle]]\nspecies = \"tiny\" #!\nposition = [0, 0, 0]\n",
     {"particle[0].species", "unknown species", "\"small\", \"large\""}},
    {"particle_outside_drum", "extra", "[[particle]] #!\nspecies = \"small\"\nposition = [0, 0, 0.08]\n",
     {"particle[0]", "outside the drum", "radius = 0.07 m"}},
    {"particle_angle_without_axis", "extra", "[[particle]]\nspecies = \"small\"\nposition = [0, 0, 0]\nrotation_angle = 1 #!\n",
     {"particle[0].rotation_angle", "go together"}},
    {"initial_state_frame_of_csv", "extra", "[initial_state]\nfile = \"p.csv\"\nframe = 1 #!\n",
     {"initial_state.frame", "not of a CSV file"}},
};

// Cases whose species section is replaced by count-based species (the base uses fractions).
bool uses_count_species(const std::string& label) { return label == "counts_without_insertion"; }

class BadScene : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScene, ThrowsErrorNamingKeyLineAndValid) {
  const BadCase& c = GetParam();
  std::map<std::string, std::string> rep{{c.section, c.text}};
  if (uses_count_species(c.label)) rep["species"] = kTwoCountSpecies;
  const std::string text = make_scene(rep);
  // Line of the "#!" marker, if any.
  int marker_line = 0;
  {
    std::istringstream is(text);
    std::string line;
    for (int n = 1; std::getline(is, line); ++n)
      if (line.find("#!") != std::string::npos) marker_line = n;
  }
  std::string msg;
  try {
    parse_scene(text, kFile);
    ADD_FAILURE() << c.label << ": no error for\n" << text;
    return;
  } catch (const Error& e) {
    msg = e.what();
  } catch (const std::exception& e) {
    FAIL() << c.label << ": threw a non-tumbler exception: " << e.what();
  }
  if (std::getenv("TUMBLER_PRINT_ERRORS")) std::printf("%-40s %s\n", c.label, msg.c_str());
  EXPECT_EQ(msg.rfind(kFile, 0), 0u) << "message does not start with the file name: " << msg;
  for (const char* s : c.expect) EXPECT_NE(msg.find(s), std::string::npos) << "'" << s << "' missing in: " << msg;
  EXPECT_NE(msg.find("valid"), std::string::npos) << "no hint of what is valid: " << msg;
  if (marker_line > 0) {
    const std::string at = std::string(kFile) + ":" + std::to_string(marker_line);
    EXPECT_EQ(msg.rfind(at, 0), 0u) << "expected '" << at << "' at the start of: " << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(Table, BadScene, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.label); });

TEST(SceneReader, HasAtLeastThirtyBadCases) { EXPECT_GE(kBadCases.size(), 30u); }

// Caught by the scene fuzz target (UBSan): the particle total of count species overflowed int64 and wrapped
// negative, so huge counts slipped past the missing-[insertion] check.
TEST(SceneReader, HugeCountsWithoutInsertionAreRejected) {
  const std::string species =
      "[[species]]\nname = \"a\"\nradius = 0.002\nmaterial = \"glass\"\ncount = 9223372036854775807\n\n"
      "[[species]]\nname = \"b\"\nradius = 0.004\nmaterial = \"glass\"\ncount = 9223372036854775807\n";
  try {
    parse_scene(make_scene({{"species", species}, {"insertion", ""}}), kFile);
    FAIL() << "no error for counts without an [insertion] table";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no [insertion] table"), std::string::npos) << e.what();
  }
}

// --- good inputs

const char* kMinimal =
    "[simulation]\ndt = 1e-5\nend_time = 2\n"
    "[[material]]\nname = \"m\"\nyoungs_modulus = 1e7\n"
    "[[species]]\nname = \"s\"\nradius = 0.001\ncount = 0\n";

TEST(SceneReader, MinimalSceneGetsDocumentedDefaults) {
  const Scene sc = parse_scene(kMinimal, "min.toml");
  const Scene d;  // the struct's defaults are the documented defaults
  EXPECT_EQ(sc.source_path, "min.toml");
  EXPECT_EQ(sc.source_text, kMinimal);
  EXPECT_EQ(sc.simulation.dt, 1e-5);
  EXPECT_EQ(sc.simulation.end_time, 2.0);
  EXPECT_EQ(sc.simulation.gravity, d.simulation.gravity);
  EXPECT_EQ(sc.simulation.precision, tumbler::Precision::Double);
  EXPECT_EQ(sc.simulation.seed, d.simulation.seed);
  ASSERT_EQ(sc.materials.size(), 1u);
  EXPECT_EQ(sc.materials[0].density, 2500.0);
  EXPECT_EQ(sc.materials[0].poisson_ratio, 0.25);
  EXPECT_EQ(sc.interaction_default.restitution, d.interaction_default.restitution);
  EXPECT_EQ(sc.interaction_default.friction, d.interaction_default.friction);
  EXPECT_EQ(sc.interaction_default.rolling_friction, 0.0);
  EXPECT_TRUE(sc.interactions.empty());
  ASSERT_EQ(sc.species.size(), 1u);
  EXPECT_EQ(sc.species[0].shape, tumbler::ShapeKind::Sphere);
  EXPECT_EQ(sc.species[0].material, "m");  // the only material is the default
  EXPECT_EQ(sc.species[0].count, 0);
  EXPECT_EQ(sc.species[0].mass_fraction, -1.0);
  EXPECT_EQ(sc.species[0].semi_axes, (tumbler::Vec3d{0.001, 0.001, 0.001}));
  EXPECT_FALSE(sc.drum.enabled);
  EXPECT_TRUE(sc.planes.empty());
  EXPECT_EQ(sc.output.every_time, d.output.every_time);
  EXPECT_TRUE(sc.output.enabled);
  EXPECT_EQ(sc.checkpoint.every_time, d.checkpoint.every_time);
  EXPECT_EQ(sc.checkpoint.every_wall_seconds, d.checkpoint.every_wall_seconds);
  EXPECT_EQ(sc.numerics.skin, -1.0);
  EXPECT_EQ(sc.numerics.accumulation, tumbler::Accumulation::Auto);
  EXPECT_EQ(sc.numerics.damping, tumbler::DampingForm::Liggghts);
  EXPECT_EQ(sc.numerics.newton_tolerance, d.numerics.newton_tolerance);
  EXPECT_EQ(sc.numerics.newton_max_iterations, d.numerics.newton_max_iterations);
  EXPECT_EQ(sc.numerics.curvature, tumbler::CurvatureRule::Mean);
  EXPECT_TRUE(sc.numerics.sort_particles);
  EXPECT_EQ(sc.numerics.guard_max_overlap, d.numerics.guard_max_overlap);
  EXPECT_TRUE(sc.numerics.guard);
  EXPECT_EQ(sc.numerics.guard_speed_factor, d.numerics.guard_speed_factor);
  EXPECT_EQ(sc.numerics.guard_every, d.numerics.guard_every);
}

TEST(SceneReader, BaseSceneParses) {
  const Scene sc = parse_scene(make_scene({}), kFile);
  ASSERT_EQ(sc.species.size(), 2u);
  EXPECT_EQ(sc.species[0].mass_fraction, 0.5);
  EXPECT_EQ(sc.species[1].mass_fraction, 0.5);
  EXPECT_EQ(sc.species[0].count, -1);
  EXPECT_EQ(sc.species[1].shape, tumbler::ShapeKind::Superquadric);
  EXPECT_EQ(sc.species[1].semi_axes, (tumbler::Vec3d{0.003, 0.006, 0.003}));
  EXPECT_EQ(sc.insertion.total_count, 1000);
  EXPECT_EQ(sc.insertion.total_mass, -1.0);
  EXPECT_TRUE(sc.drum.enabled);
  EXPECT_EQ(sc.drum.end_material, "steel");  // defaults to the mantle material
  EXPECT_TRUE(sc.drum.end_plates);
}

TEST(SceneReader, PeriodBecomesAngularVelocity) {
  const Scene sc = parse_scene(make_scene({}), kFile);
  EXPECT_DOUBLE_EQ(sc.drum.angular_velocity, 2 * kPi / 2.0);
}

TEST(SceneReader, RpmBecomesAngularVelocity) {
  const Scene sc = parse_scene(
      make_scene({{"walls", "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nrpm = 30\n"}}),
      kFile);
  EXPECT_DOUBLE_EQ(sc.drum.angular_velocity, 30 * 2 * kPi / 60);
  EXPECT_DOUBLE_EQ(sc.drum.angular_velocity, kPi);
}

TEST(SceneReader, AngularVelocityTakenAsIsAndAxisNormalised) {
  const Scene sc = parse_scene(make_scene({{"walls",
                                            "[wall.drum]\naxis = [0, 3, 0]\nradius = 0.07\nlength = 0.14\n"
                                            "mantle_material = \"steel\"\nend_material = \"glass\"\n"
                                            "angular_velocity = -1.5\nstart_time = 0.25\nend_plates = false\n"
                                            "[[wall.plane]]\nname = \"floor\"\npoint = [0, 0, -0.07]\n"
                                            "normal = [0, 0, 2]\nmaterial = \"steel\"\n"
                                            "[[wall.plane]]\npoint = [0, 0, -0.07]\nnormal = [1, 1, 0]\n"
                                            "material = \"steel\"\nhalf_length_u = 0.1\nhalf_length_v = 0.2\n"}}),
                               kFile);
  EXPECT_EQ(sc.drum.angular_velocity, -1.5);
  EXPECT_EQ(sc.drum.start_time, 0.25);
  EXPECT_FALSE(sc.drum.end_plates);
  EXPECT_EQ(sc.drum.end_material, "glass");
  EXPECT_EQ(sc.drum.axis, (tumbler::Vec3d{0, 1, 0}));
  ASSERT_EQ(sc.planes.size(), 2u);
  EXPECT_EQ(sc.planes[0].name, "floor");
  EXPECT_EQ(sc.planes[0].normal, (tumbler::Vec3d{0, 0, 1}));
  EXPECT_FALSE(sc.planes[0].finite);
  EXPECT_EQ(sc.planes[1].name, "plane1");
  EXPECT_TRUE(sc.planes[1].finite);
  EXPECT_DOUBLE_EQ(sc.planes[1].normal[0], std::sqrt(0.5));
  const auto& u = sc.planes[1].u_axis;
  const auto& n = sc.planes[1].normal;
  EXPECT_NEAR(u[0] * n[0] + u[1] * n[1] + u[2] * n[2], 0.0, 1e-15);
  EXPECT_NEAR(u[0] * u[0] + u[1] * u[1] + u[2] * u[2], 1.0, 1e-15);
  EXPECT_EQ(sc.planes[1].half_length_v, 0.2);
}

TEST(SceneReader, MassFractionsWithTotalMassAndCylinderRegion) {
  const Scene sc =
      parse_scene(make_scene({{"species",
                               "[[species]]\nname = \"a\"\nradius = 1e-3\nmaterial = \"glass\"\nmass_fraction = 0.3\n"
                               "[[species]]\nname = \"b\"\nradius = 2e-3\nmaterial = \"glass\"\nmass_fraction = 0.2\n"
                               "[[species]]\nname = \"c\"\nradius = 3e-3\nmaterial = \"glass\"\nmass_fraction = 0.5\n"},
                              {"insertion",
                               "[insertion]\nregion = { type = \"cylinder\", center = [0, 0, 0], axis = [0, 2, 0], "
                               "radius = 0.05, length = 0.12 }\ntotal_mass = 1.5\nbatch_size = 100\nevery_steps = 500\n"
                               "velocity = [0, 0, -1]\nmax_attempts = 50\n"}}),
                  kFile);
  ASSERT_EQ(sc.species.size(), 3u);
  EXPECT_EQ(sc.species[0].mass_fraction, 0.3);
  EXPECT_EQ(sc.species[1].mass_fraction, 0.2);
  EXPECT_EQ(sc.species[2].mass_fraction, 0.5);
  EXPECT_EQ(sc.insertion.total_mass, 1.5);
  EXPECT_EQ(sc.insertion.total_count, -1);
  EXPECT_EQ(sc.insertion.region.kind, tumbler::RegionSpec::Kind::Cylinder);
  EXPECT_EQ(sc.insertion.region.axis, (tumbler::Vec3d{0, 1, 0}));
  EXPECT_EQ(sc.insertion.batch_size, 100);
  EXPECT_EQ(sc.insertion.every_steps, 500);
  EXPECT_EQ(sc.insertion.velocity, (tumbler::Vec3d{0, 0, -1}));
  EXPECT_EQ(sc.insertion.max_attempts, 50);
}

// Growth in place: the keys, and the size they give against time (linear from grow_from at t = 0
// to full size at grow_time, full afterwards).
TEST(SceneReader, GrowthInPlaceKeys) {
  const Scene sc = parse_scene(
      make_scene({{"walls", "[wall.drum]\nradius = 0.07\nlength = 0.14\nmantle_material = \"steel\"\nperiod = 2.0\nstart_time = 0.5\n"},
                  {"insertion",
                   "[insertion]\nregion = { type = \"box\", lo = [-0.04, -0.06, -0.04], hi = [0.04, 0.06, 0.04] }\n"
                   "total_count = 1000\ngrow_from = 0.4\ngrow_time = 0.3\n"}}),
      kFile);
  EXPECT_TRUE(sc.insertion.grows());
  EXPECT_EQ(sc.insertion.grow_from, 0.4);
  EXPECT_EQ(sc.insertion.grow_time, 0.3);
  EXPECT_DOUBLE_EQ(sc.insertion.growth_scale(0.0), 0.4);
  EXPECT_DOUBLE_EQ(sc.insertion.growth_scale(0.15), 0.7);
  EXPECT_EQ(sc.insertion.growth_scale(0.3), 1.0);
  EXPECT_EQ(sc.insertion.growth_scale(2.0), 1.0);
  const Scene plain = parse_scene(make_scene({}), kFile);
  EXPECT_FALSE(plain.insertion.grows());
  EXPECT_EQ(plain.insertion.growth_scale(0.0), 1.0);
}

TEST(SceneReader, CountsIntegersForFloatsAndInteractionsInheritDefault) {
  const Scene sc = parse_scene(
      make_scene({{"species", kTwoCountSpecies},
                  {"simulation",
                   "[simulation]\ndt = 1\nend_time = 10\ngravity = [0, 0, -10]\nprecision = \"float\"\n"
                   "seed = 7\n"},
                  {"interactions",
                   "[interaction_default]\nrestitution = 0.9\nfriction = 0.4\n"
                   "[[interaction]]\nmaterials = [\"glass\", \"steel\"]\nfriction = 0.2\n"},
                  {"insertion",
                   "[insertion]\nregion = { type = \"box\", lo = [-0.01, -0.01, -0.01], hi = [0.01, 0.01, 0.01] }\n"},
                  {"extra",
                   "[numerics]\nskin = 0\naccumulation = \"half_scatter\"\ndamping = \"exact\"\n"
                   "curvature = \"gaussian\"\nsort_particles = false\nnewton_max_iterations = 50\n"
                   "[output]\nevery = 0.01\n[checkpoint]\nevery = 1\nenabled = false\n"}}),
      kFile);
  EXPECT_EQ(sc.simulation.dt, 1.0);
  EXPECT_EQ(sc.simulation.gravity, (tumbler::Vec3d{0, 0, -10}));
  EXPECT_EQ(sc.simulation.precision, tumbler::Precision::Float);
  EXPECT_EQ(sc.simulation.seed, 7u);
  EXPECT_EQ(sc.species[0].count, 10);
  EXPECT_EQ(sc.species[1].count, 5);
  EXPECT_EQ(sc.species[0].mass_fraction, -1.0);
  ASSERT_EQ(sc.interactions.size(), 1u);
  EXPECT_EQ(sc.interactions[0].material_a, "glass");
  EXPECT_EQ(sc.interactions[0].material_b, "steel");
  EXPECT_EQ(sc.interactions[0].friction, 0.2);
  EXPECT_EQ(sc.interactions[0].restitution, 0.9);  // inherited from [interaction_default]
  EXPECT_EQ(sc.numerics.skin, 0.0);
  EXPECT_EQ(sc.numerics.accumulation, tumbler::Accumulation::HalfScatter);
  EXPECT_EQ(sc.numerics.damping, tumbler::DampingForm::Exact);
  EXPECT_EQ(sc.numerics.curvature, tumbler::CurvatureRule::Gaussian);
  EXPECT_FALSE(sc.numerics.sort_particles);
  EXPECT_EQ(sc.numerics.newton_max_iterations, 50);
  EXPECT_EQ(sc.output.every_time, 0.01);
  EXPECT_EQ(sc.checkpoint.every_time, 1.0);
  EXPECT_FALSE(sc.checkpoint.enabled);
}

TEST(SceneReader, LoadSceneReadsFileAndReportsMissingFile) {
  const std::string path = ::testing::TempDir() + "tumbler_scene_reader_test.toml";
  {
    std::ofstream out(path, std::ios::binary);
    out << kMinimal;
  }
  const Scene sc = tumbler::io::load_scene(path);
  EXPECT_EQ(sc.source_path, path);
  EXPECT_EQ(sc.source_text, kMinimal);
  std::remove(path.c_str());
  try {
    tumbler::io::load_scene(path);
    FAIL() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

// The complete example in docs/scenes.md must parse (keeps the documentation honest).
TEST(SceneReader, DocumentationExampleParses) {
  // TUMBLER_SOURCE_DIR when set, else two folders above this source file.
  const char* src = std::getenv("TUMBLER_SOURCE_DIR");
  const std::string root =
      src ? std::string(src) : std::filesystem::path(__FILE__).parent_path().parent_path().parent_path().string();
  std::ifstream in(root + "/docs/scenes.md");
  ASSERT_TRUE(in) << "docs/scenes.md not found";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string open = "```toml\n";
  const auto b = doc.find(open);
  ASSERT_NE(b, std::string::npos) << "no ```toml block in docs/scenes.md";
  const auto e = doc.find("```", b + open.size());
  ASSERT_NE(e, std::string::npos);
  const std::string example = doc.substr(b + open.size(), e - b - open.size());
  const Scene sc = parse_scene(example, "docs/scenes.md");
  EXPECT_TRUE(sc.drum.enabled);
  EXPECT_GE(sc.species.size(), 2u);
}

}  // namespace
