// Ensembles: [ensemble] expanded into member scenes (io/ensemble.hpp). Includes toml++: with a
// CUDA Kokkos it is compiled for the host alone (io/CMakeLists.txt).
#include "io/ensemble.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "core/error.hpp"
#include "io/detail/toml_section.hpp"
#include "io/scene_reader.hpp"

namespace tumbler::io {

using detail::Context;
using detail::line_of;
using detail::num;
using detail::value_text;

namespace {

// What a study may vary: keys that change a value of the model, not the model. The pattern's
// "*" stands for one element of an array of tables (its name, or [i]); "[]" for a component.
struct Variable {
  const char* pattern;
  bool integer;
};
constexpr Variable kVariables[] = {
    {"material.*.density", false},
    {"material.*.youngs_modulus", false},
    {"material.*.poisson_ratio", false},
    {"interaction_default.restitution", false},
    {"interaction_default.friction", false},
    {"interaction_default.rolling_friction", false},
    {"interaction.*.restitution", false},
    {"interaction.*.friction", false},
    {"interaction.*.rolling_friction", false},
    {"species.*.count", true},
    {"species.*.mass_fraction", false},
    {"species.*.radius", false},
    {"species.*.semi_axes[]", false},
    {"wall.drum.period", false},
    {"wall.drum.rpm", false},
    {"wall.drum.angular_velocity", false},
    {"insertion.total_count", true},
    {"insertion.total_mass", false},
};

std::string valid_keys() {
  std::vector<std::string> v;
  for (const auto& k : kVariables) v.push_back(k.pattern);
  return detail::join(v) + " (\"*\": a name or [index], \"[]\": a component index)";
}

// Why a key that is not a variable is refused.
std::string why_not(const std::string& pattern) {
  auto starts = [&](const char* p) { return pattern.rfind(p, 0) == 0; };
  if (starts("simulation.seed")) return "the seeds are [ensemble]'s own keys (replicas, seeds)";
  if (starts("simulation.")) return "members share one clock, gravity and precision";
  if (starts("numerics.") || starts("output.") || starts("checkpoint.")) return "it changes how the scene is integrated or written, not a value of the model";
  if (pattern == "species.*.shape" || pattern == "species.*.blockiness[]" || pattern == "species.*.blockiness")
    return "it changes what the scene models (the shape, and with it the contact model)";
  if (starts("species.") || starts("material.") || starts("interaction"))
    return "it names or links parts of the model, which every member must share";
  return "it changes what the scene models (its walls, insertion region or given particles)";
}

struct Step {
  std::string base;
  int index = -1;  // [i], or -1
};

Step parse_step(const std::string& tok) {
  Step s;
  const auto b = tok.find('[');
  if (b == std::string::npos) { s.base = tok; return s; }
  if (tok.back() != ']') throw Error("", "malformed index");
  s.base = tok.substr(0, b);
  const std::string n = tok.substr(b + 1, tok.size() - b - 2);
  if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos) throw Error("", "malformed index");
  s.index = std::stoi(n);
  return s;
}

std::vector<std::string> split_dots(const std::string& key) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : key) {
    if (c == '.') { out.push_back(cur); cur.clear(); } else cur += c;
  }
  out.push_back(cur);
  return out;
}

// A varied key found in a scene: the table that holds its value, the value's key there and, for
// a component, its index; and the key's pattern.
struct Target {
  toml::table* table = nullptr;
  std::string leaf;
  int component = -1;
  std::string pattern;
};

// Finds `key` in root. `where` names the key in messages.
Target locate(toml::table& root, const std::string& key, const std::string& where) {
  const std::vector<std::string> toks = split_dots(key);
  Target t;
  toml::table* node = &root;
  std::string pattern;
  for (std::size_t k = 0; k < toks.size(); ++k) {
    Step s;
    try { s = parse_step(toks[k]); } catch (const Error&) {
      throw Error(where, "'" + toks[k] + "' is not a key or key[index]", "keys separated by dots, e.g. " + std::string(kVariables[0].pattern));
    }
    if (s.base.empty()) throw Error(where, "an empty key between dots", "e.g. interaction_default.friction");
    if (!pattern.empty()) pattern += ".";
    pattern += s.base;
    const bool last = k + 1 == toks.size();
    if (last) {
      t.table = node;
      t.leaf = s.base;
      t.component = s.index;
      if (s.index >= 0) pattern += "[]";
      break;
    }
    toml::node* child = node->get(s.base);
    if (!child) throw Error(where, "the scene has no [" + pattern + "]", "a key of the scene");
    if (toml::array* arr = child->as_array()) {
      toml::table* elem = nullptr;
      if (s.index >= 0) {
        if (s.index >= int(arr->size())) throw Error(where, fmt::format("[{}] is past the scene's {} [[{}]]", s.index, arr->size(), pattern), fmt::format("an index from 0 to {}", int(arr->size()) - 1));
        elem = arr->get(std::size_t(s.index))->as_table();
      } else {
        // The next step names the element.
        if (k + 2 >= toks.size()) throw Error(where, "[[" + pattern + "]] needs an element: its name or [index]", "e.g. " + pattern + ".NAME.KEY");
        const std::string& name = toks[++k];
        std::vector<std::string> names;
        for (auto& e : *arr) {
          toml::table* et = e.as_table();
          if (!et) continue;
          const auto n = (*et)["name"].value<std::string>();
          if (n) names.push_back(*n);
          if (n && *n == name) elem = et;
        }
        if (!elem) throw Error(where, "no [[" + pattern + "]] is named '" + name + "'", names.empty() ? std::string("[index]") : detail::quoted_list(names));
      }
      if (!elem) throw Error(where, "[[" + pattern + "]] holds no table there");
      pattern += ".*";
      node = elem;
    } else if (toml::table* tt = child->as_table()) {
      node = tt;
    } else {
      throw Error(where, "'" + s.base + "' is a value, not a table", "a key of the scene");
    }
  }
  t.pattern = pattern;
  return t;
}

const Variable* variable_of(const std::string& pattern) {
  for (const auto& v : kVariables)
    if (pattern == v.pattern) return &v;
  return nullptr;
}

// Sets the value of a located key in a member's copy of the scene.
void assign(const Target& t, double value, bool integer) {
  toml::table& tab = *t.table;
  if (t.component >= 0) {
    toml::array* arr = tab.get(t.leaf)->as_array();  // a list with this component (checked on expansion)
    arr->erase(arr->begin() + t.component);
    arr->insert(arr->begin() + t.component, value);
    return;
  }
  // The drum turns by one of three keys: the varied one replaces the others.
  if (t.pattern == "wall.drum.period" || t.pattern == "wall.drum.rpm" || t.pattern == "wall.drum.angular_velocity")
    for (const char* k : {"period", "rpm", "angular_velocity"}) tab.erase(k);
  if (integer) tab.insert_or_assign(t.leaf, std::int64_t(std::llround(value)));
  else tab.insert_or_assign(t.leaf, value);
}

// One varied key, as [ensemble.vary] gives it.
struct Varied {
  std::string key;
  std::vector<double> values;  // zip/cross: the list; latin_hypercube: [lo, hi]
  bool integer = false;
};

// A member's scene.toml lives in its own folder: the files the scene names relative to itself
// (mesh walls, the initial state) are written as absolute paths, so that the member runs from there.
void absolute_file_paths(toml::table& t, const std::string& source_name) {
  const std::filesystem::path folder = std::filesystem::absolute(std::filesystem::path(source_name)).parent_path();
  const auto fix = [&](toml::table* tab) {
    if (!tab) return;
    toml::node* f = tab->get("file");
    if (!f || !f->is_string()) return;
    const std::string file = f->as_string()->get();
    if (file.empty() || file[0] == '/') return;
    tab->insert_or_assign("file", (folder / file).lexically_normal().string());
  };
  if (toml::table* wall = t["wall"].as_table())
    if (toml::array* meshes = wall->get("mesh") ? wall->get("mesh")->as_array() : nullptr)
      for (auto& m : *meshes) fix(m.as_table());
  fix(t["initial_state"].as_table());
}

std::vector<double> numbers(const toml::node& n, const std::string& where, bool integer) {
  const toml::array* a = n.as_array();
  if (!a || a->empty()) throw Error(where, "expected a list of numbers, got " + value_text(n), "a non-empty list of numbers, e.g. [0.2, 0.4, 0.6]");
  std::vector<double> out;
  for (const auto& e : *a) {
    double x;
    if (auto i = e.as_integer()) x = double(i->get());
    else if (auto f = e.as_floating_point()) x = f->get();
    else throw Error(where, "expected numbers, got " + value_text(e) + " in " + value_text(n), "a list of numbers");
    if (!std::isfinite(x)) throw Error(where, "a value is not finite: " + value_text(n), "finite numbers");
    if (integer && x != std::floor(x)) throw Error(where, "'" + num(x) + "' is not a whole number", "integers (the key counts particles)");
    out.push_back(x);
  }
  return out;
}

}  // namespace

std::string EnsembleMember::name() const { return fmt::format("member_{:03d}", index); }

std::string EnsembleMember::describe() const {
  std::string s;
  for (const auto& p : parameters) s += fmt::format("{} = {}, ", p.key, num(p.value));
  return s + fmt::format("seed = {}", seed);
}

Ensemble expand_ensemble(const std::string& text, const std::string& source_name) {
  Ensemble out;
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error&) {
    parse_scene(text, source_name);  // reports the syntax error as every scene does
    throw;
  }
  const toml::node* en = root.get("ensemble");
  if (!en) return out;
  const Context ctx{source_name};
  const toml::table* et = en->as_table();
  if (!et) throw Error(ctx.where("ensemble", line_of(en)), "expected a table, got " + detail::a_type(*en), "an [ensemble] table");
  const detail::Section sec(ctx, *et, "ensemble", {"mode", "replicas", "seeds", "samples", "sample_seed", "vary"});
  out.enabled = true;

  // The varied keys, in the file's order.
  std::vector<Varied> vary;
  toml::table scratch = root;  // key lookups only
  scratch.erase("ensemble");
  if (const toml::node* vn = et->get("vary")) {
    const toml::table* vt = vn->as_table();
    if (!vt) throw Error(ctx.where("ensemble.vary", line_of(vn)), "expected a table, got " + detail::a_type(*vn), "a table of KEY = [values]");
    std::vector<std::pair<std::uint32_t, std::string>> order;
    for (const auto& [k, v] : *vt) order.push_back({line_of(&v), std::string(k.str())});
    std::stable_sort(order.begin(), order.end());
    for (const auto& [line, key] : order) {
      const std::string where = ctx.where("ensemble.vary.\"" + key + "\"", line);
      // Whole sections no member may change, whether or not the scene writes them out.
      const std::string head = split_dots(key).front();
      if (head == "simulation" || head == "numerics" || head == "output" || head == "checkpoint")
        throw Error(where, "cannot be varied: " + why_not(key), valid_keys());
      const Target t = locate(scratch, key, where);
      const Variable* var = variable_of(t.pattern);
      if (!var) throw Error(where, "cannot be varied: " + why_not(t.pattern), valid_keys());
      if (t.component >= 0) {
        const toml::node* a = t.table->get(t.leaf);
        const toml::array* arr = a ? a->as_array() : nullptr;
        if (!arr || t.component >= int(arr->size()) || !(arr->get(std::size_t(t.component))->is_number()))
          throw Error(where, fmt::format("the scene gives no number {} of {}", t.component, t.leaf), "an index of a list of numbers the scene gives");
      }
      Varied v;
      v.key = key;
      v.integer = var->integer;
      v.values = numbers(*vt->get(key), where, var->integer);
      vary.push_back(v);
    }
  }

  // Mode and the parameter sets.
  const bool has_vary = !vary.empty();
  std::string mode = sec.opt_string("mode", "\"zip\", \"cross\", \"latin_hypercube\" or \"seeds\"").value_or(has_vary ? "zip" : "seeds");
  if (mode != "zip" && mode != "cross" && mode != "latin_hypercube" && mode != "seeds")
    throw Error(ctx.where("ensemble.mode", line_of(et->get("mode"))), "'" + mode + "' is not a mode", "\"zip\", \"cross\", \"latin_hypercube\" (with [ensemble.vary]) or \"seeds\" (without)");
  if (mode == "seeds" && has_vary) throw Error(ctx.where("ensemble.mode", line_of(et->get("mode"))), "\"seeds\" with [ensemble.vary]", "\"zip\", \"cross\" or \"latin_hypercube\" with [ensemble.vary]");
  if (mode != "seeds" && !has_vary) throw Error(ctx.where("ensemble.mode", line_of(et->get("mode"))), "\"" + mode + "\" needs [ensemble.vary]", "\"seeds\", or an [ensemble.vary] table");
  if (mode != "latin_hypercube" && (sec.has("samples") || sec.has("sample_seed")))
    throw Error(ctx.where(sec.has("samples") ? "ensemble.samples" : "ensemble.sample_seed", line_of(et->get(sec.has("samples") ? "samples" : "sample_seed"))),
                "only a Latin hypercube takes samples", "mode = \"latin_hypercube\"");
  out.mode = mode;
  std::vector<std::vector<double>> sets;  // per set: one value per varied key
  if (mode == "seeds") {
    sets.push_back({});
  } else if (mode == "zip") {
    const std::size_t len = vary.front().values.size();
    for (const auto& v : vary)
      if (v.values.size() != len)
        throw Error(ctx.where("ensemble.vary.\"" + v.key + "\"", 0), fmt::format("{} values where \"{}\" has {}: zipped lists go together", v.values.size(), vary.front().key, len),
                    "lists of one length, or mode = \"cross\"");
    for (std::size_t k = 0; k < len; ++k) {
      std::vector<double> s;
      for (const auto& v : vary) s.push_back(v.values[k]);
      sets.push_back(s);
    }
  } else if (mode == "cross") {
    std::size_t total = 1;
    for (const auto& v : vary) total *= v.values.size();
    if (total > 100000) throw Error(ctx.where("ensemble.vary", 0), fmt::format("the lists cross to {} sets", total), "at most 100000 members");
    for (std::size_t k = 0; k < total; ++k) {
      std::vector<double> s(vary.size());
      std::size_t r = k;
      for (std::size_t d = vary.size(); d-- > 0;) {  // the first key varies slowest
        s[d] = vary[d].values[r % vary[d].values.size()];
        r /= vary[d].values.size();
      }
      sets.push_back(s);
    }
  } else {  // latin_hypercube
    for (const auto& v : vary)
      if (v.values.size() != 2 || !(v.values[1] > v.values[0]))
        throw Error(ctx.where("ensemble.vary.\"" + v.key + "\"", 0), "a Latin hypercube takes a range [lo, hi] with hi > lo", "two numbers, e.g. [0.2, 0.8]");
    if (!sec.has("samples")) throw Error(ctx.where("ensemble", line_of(en)), "a Latin hypercube needs samples", "samples = N (N >= 2)");
    const int n = int(sec.integer("samples", 2, 2, 100000));
    const std::uint64_t sseed = std::uint64_t(sec.integer("sample_seed", 1, 0));
    // One stratum of [lo, hi] per sample and key, the strata shuffled per key (McKay et al.,
    // 1979), a uniform point inside each: every key's range covered once per 1/n.
    std::mt19937_64 rng(sseed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::vector<double>> cols;
    for (const auto& v : vary) {
      std::vector<int> perm(static_cast<std::size_t>(n));
      std::iota(perm.begin(), perm.end(), 0);
      std::shuffle(perm.begin(), perm.end(), rng);
      std::vector<double> col;
      for (int k = 0; k < n; ++k) {
        double x = v.values[0] + (v.values[1] - v.values[0]) * (double(perm[std::size_t(k)]) + u(rng)) / double(n);
        if (v.integer) x = std::round(x);
        col.push_back(x);
      }
      cols.push_back(col);
    }
    for (int k = 0; k < n; ++k) {
      std::vector<double> s;
      for (const auto& c : cols) s.push_back(c[std::size_t(k)]);
      sets.push_back(s);
    }
  }

  // Seeds: replicas of every set, with the same seeds in every set (differences between sets
  // are then not seed noise alone: common random numbers).
  std::vector<std::int64_t> seeds;
  const auto* st = root.get("simulation") ? root.get("simulation")->as_table() : nullptr;
  const std::int64_t base_seed = st && st->get("seed") && st->get("seed")->as_integer() ? st->get("seed")->as_integer()->get() : 12345;
  if (sec.has("seeds")) {
    const toml::node* sn = et->get("seeds");
    const toml::array* sa = sn->as_array();
    const std::string where = ctx.where("ensemble.seeds", line_of(sn));
    if (!sa || sa->empty()) throw Error(where, "expected a list of seeds, got " + value_text(*sn), "a non-empty list of integers >= 0");
    for (const auto& e : *sa) {
      const auto i = e.as_integer();
      if (!i || i->get() < 0) throw Error(where, "'" + value_text(e) + "' is not a seed", "integers >= 0");
      seeds.push_back(i->get());
    }
    if (sec.has("replicas") && sec.integer("replicas", 1, 1) != std::int64_t(seeds.size()))
      throw Error(ctx.where("ensemble.replicas", line_of(et->get("replicas"))), fmt::format("replicas = {} with {} seeds", sec.integer("replicas", 1, 1), seeds.size()),
                  "as many seeds as replicas, or one of the two");
  } else {
    const int r = int(sec.integer("replicas", 1, 1, 100000));
    for (int k = 0; k < r; ++k) seeds.push_back(base_seed + k);
  }
  out.replicas = int(seeds.size());
  out.sets = int(sets.size());
  if (std::size_t(out.replicas) * sets.size() > 100000)
    throw Error(ctx.where("ensemble", line_of(en)), fmt::format("{} sets x {} replicas", sets.size(), out.replicas), "at most 100000 members");
  for (const auto& v : vary) out.keys.push_back(v.key);

  // The members: each one's scene, parsed here so that a bad value stops the run before it starts.
  int index = 0;
  for (std::size_t s = 0; s < sets.size(); ++s)
    for (int r = 0; r < out.replicas; ++r) {
      EnsembleMember m;
      m.index = index++;
      m.set = int(s);
      m.replica = r;
      m.seed = seeds[std::size_t(r)];
      toml::table t = root;
      t.erase("ensemble");
      for (std::size_t d = 0; d < vary.size(); ++d) {
        const Target tg = locate(t, vary[d].key, ctx.where("ensemble.vary.\"" + vary[d].key + "\"", 0));
        assign(tg, sets[s][d], vary[d].integer);
        m.parameters.push_back({vary[d].key, sets[s][d]});
      }
      absolute_file_paths(t, source_name);
      if (!t.contains("simulation")) t.insert("simulation", toml::table{});
      t["simulation"].as_table()->insert_or_assign("seed", m.seed);
      std::ostringstream os;
      os << "# " << source_name << ", ensemble " << m.name() << ": " << m.describe() << "\n" << t << "\n";
      m.scene_text = os.str();
      parse_scene(m.scene_text, source_name + " [" + m.name() + ": " + m.describe() + "]");
      out.members.push_back(std::move(m));
    }
  return out;
}

std::string ensemble_members_csv(const Ensemble& e) {
  std::string s = "member,set,replica,seed";
  for (const auto& k : e.keys) s += "," + k;
  s += "\n";
  for (const auto& m : e.members) {
    s += fmt::format("{},{},{},{}", m.index, m.set, m.replica, m.seed);
    for (const auto& p : m.parameters) s += "," + num(p.value);
    s += "\n";
  }
  return s;
}

}  // namespace tumbler::io
