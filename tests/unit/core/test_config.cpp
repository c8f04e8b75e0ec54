// The solver's parameter declarations (solver/src/config.cpp, docs/config.md):
// a default-constructed SimConfig agrees with the declared defaults field by
// field; every model's own keys apply to that model only; the configs shipped
// in data/configs set no key that does not apply.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cellfield/io/params.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/models.hpp"
#include "cellfield/solver/terms.hpp"

using namespace cellfield;

TEST(Config, EveryDefaultOfSimConfigIsTheDeclaredOne) {
  // The fields not compared in Implicit.SimConfigDefaultsAgreeWithTheDeclaredOnes.
  const auto from = solver::SimConfig::from(io::load_params(solver::solver_parameters(), "", {}));
  const solver::SimConfig def;
  EXPECT_EQ(def.eps, from.eps);
  EXPECT_EQ(def.Ca, from.Ca);
  EXPECT_EQ(def.In, from.In);
  EXPECT_EQ(def.v0, from.v0);
  EXPECT_EQ(def.Ar, from.Ar);
  EXPECT_EQ(def.packing_covered, from.packing_covered);
  EXPECT_EQ(def.radius_from_packing, from.radius_from_packing);
  EXPECT_EQ(def.interaction, from.interaction);
  EXPECT_EQ(def.advection, from.advection);
  EXPECT_EQ(def.krylov_tol, from.krylov_tol);
  EXPECT_EQ(def.krylov_max_iter, from.krylov_max_iter);
  EXPECT_EQ(def.model, from.model);
  EXPECT_EQ(def.seed, from.seed);
  EXPECT_EQ(def.compression, from.compression);
  EXPECT_EQ(def.compact_level_sets, from.compact_level_sets);
  EXPECT_EQ(def.level_set_tolerance, from.level_set_tolerance);
  EXPECT_EQ(def.init, from.init);
  EXPECT_EQ(def.init_file, from.init_file);
  EXPECT_EQ(def.jitter, from.jitter);
  EXPECT_EQ(def.clip_discs, from.clip_discs);
  EXPECT_EQ(def.init_gap, from.init_gap);
  EXPECT_EQ(def.confinement.kind, from.confinement.kind);
  EXPECT_EQ(def.confinement.Co, from.confinement.Co);
  EXPECT_EQ(def.confinement.mask, from.confinement.mask);
  EXPECT_EQ(def.implicit.adaptive, from.implicit.adaptive);
  EXPECT_EQ(def.implicit.tau_min, from.implicit.tau_min);
  EXPECT_EQ(def.implicit.anderson_global, from.implicit.anderson_global);
  EXPECT_EQ(def.implicit.shift, from.implicit.shift);
  EXPECT_EQ(def.patch_min, from.patch_min);
  EXPECT_EQ(def.image_taper, from.image_taper);
  EXPECT_EQ(def.growth_pad_at_rest, from.growth_pad_at_rest);
}

TEST(Config, ModelKeysApplyToTheirModelOnly) {
  const auto reg = solver::solver_parameters();
  int n = 0;
  for (const auto& s : reg.specs()) {
    for (const auto& m : solver::model_registry())
      if (s.key.rfind(m.name + ".", 0) == 0) {
        ++n;
        EXPECT_EQ(s.when_key, "model.name") << s.key;
        EXPECT_EQ(s.when_values, std::vector<std::string>{m.name}) << s.key;
      }
  }
  EXPECT_GE(n, 4 * 1);  // every model declares at least one key
  // Under another model each is reported; under its own, none.
  const auto p = io::load_params(reg, "", {"model.name=random", "polar.Pa=2", "nematic.Ne=2", "random.D_r=0.2"});
  ASSERT_EQ(p.unused().size(), 2u);
  EXPECT_EQ(p.unused()[0].key, "polar.Pa");
  EXPECT_EQ(p.unused()[1].key, "nematic.Ne");
  EXPECT_FALSE(reg.find("domain.boundary") == nullptr);
  EXPECT_TRUE(reg.find("domain.boundary")->retired);
}

TEST(Config, ShippedConfigsSetOnlyKeysThatApply) {
  const auto reg = solver::solver_parameters();
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(CELLFIELD_SOURCE_DIR) + "/data/configs")) {
    if (e.path().extension() != ".toml" || e.path().filename().string().rfind("sweep", 0) == 0) continue;
    ++n;
    const auto p = io::load_params(reg, e.path().string());
    for (const auto& u : p.unused()) ADD_FAILURE() << e.path() << ": " << u.key << ": " << u.reason;
  }
  EXPECT_GT(n, 10);
}

// The conditions of the noise, shape-field, area and level-set keys
// (docs/config.md): each model's keys only under that model, the level-set
// tolerance only with compact storage, the area constraint and the storage
// choice in every run.
TEST(Config, NoiseShapeAreaAndLevelSetKeysApplyWhereDocumented) {
  using V = std::vector<std::string>;
  const auto reg = solver::solver_parameters();
  auto unused = [&](const V& set) {
    const io::Params p = io::load_params(reg, "", set);
    V keys;
    for (const auto& u : p.unused()) keys.push_back(u.key);
    return keys;
  };
  const V random_keys = {"random.noise=per-step", "random.noise_dt=0.02"};
  const V shape = {"elongation.shape_field=phit"};
  auto with = [](V a, const V& b, const std::string& c) {
    a.insert(a.end(), b.begin(), b.end());
    a.push_back(c);
    return a;
  };
  EXPECT_EQ(unused(with(random_keys, shape, "model.name=elongation")), (V{"random.noise", "random.noise_dt"}));
  EXPECT_EQ(unused(with(random_keys, shape, "model.name=random")), V{"elongation.shape_field"});
  const V tol = {"output.level_set_tolerance=0.02"};
  EXPECT_EQ(unused(with(tol, {}, "output.level_sets=full")), V{"output.level_set_tolerance"});
  EXPECT_EQ(unused(with(tol, {}, "output.level_sets=compact")), V{});
  EXPECT_EQ(unused({"numerics.image_taper=0.75"}), V{"numerics.image_taper"});
  EXPECT_EQ(unused({"numerics.image_taper=0.75", "numerics.image_correction=on"}), V{});
  for (const std::string model : {"random", "polar", "nematic", "elongation"})
    for (const std::string scheme : {"implicit", "stabilized", "linearized"})
      EXPECT_EQ(unused(with({"physics.Ar=0.001", "output.level_sets=full"}, {"numerics.scheme=" + scheme},
                            "model.name=" + model)),
                V{})
          << model << ", " << scheme;
}

// Energy terms are registered like the models: each declares its own keys
// (a key declared twice throws), and a configuration gets the terms it asks for.
TEST(Config, EnergyTermsAreRegisteredWithTheirOwnKeys) {
  const auto all = solver::solver_parameters();
  for (const auto& t : solver::term_registry()) {
    io::ParamRegistry own;
    t.declare(own);
    EXPECT_FALSE(own.specs().empty()) << t.name;
    for (const auto& s : own.specs()) EXPECT_NE(all.find(s.key), nullptr) << t.name << ": " << s.key;
  }
  auto names = [&](std::vector<std::string> set) {
    const auto p = io::load_params(all, "", set);
    std::vector<std::string> out;
    for (const auto& t : solver::make_terms(p, solver::SimConfig::from(p))) out.push_back(t->name());
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(names({}), (V{"cahn_hilliard", "interaction", "area"}));
  EXPECT_EQ(names({"physics.Ar=0"}), (V{"cahn_hilliard", "interaction"}));
  EXPECT_EQ(names({"domain.confinement=\"circle\"", "init.n_cells=50"}),
            (V{"cahn_hilliard", "interaction", "confinement", "area"}));
}

// A run's config.toml (Params::to_toml with the registry) leaves out the keys
// that do nothing in that run, so that `cellfield run OUT/config.toml --resume`
// loads it without a warning; the full document (the trajectory's and the
// checkpoint's copy) keeps every key. Resuming ignores keys that do not apply.
TEST(Config, RunsOwnConfigLoadsWithoutWarningsAndResumesTheRun) {
  const auto reg = solver::solver_parameters();
  const auto p = io::load_params(reg, "", {"model.name=random", "confinement.radius=8", "physics.v0=1.3"});
  ASSERT_EQ(p.unused().size(), 1u);  // the radius without a confinement
  const std::string full = p.to_toml();
  const std::string own = p.to_toml(&reg);
  EXPECT_FALSE(io::parse_params(reg, full, "full.toml").unused().empty());
  const auto q = io::parse_params(reg, own, "config.toml");
  EXPECT_TRUE(q.unused().empty()) << q.unused().front().key;
  EXPECT_EQ(own.find("[polar]"), std::string::npos);
  EXPECT_NE(own.find("[random]"), std::string::npos);
  // Every key that applies has the same value; the others take their defaults.
  int kept = 0;
  for (const auto& [k, v] : p.values()) {
    if (!p.applies(reg, k)) continue;
    ++kept;
    EXPECT_TRUE(q.values().at(k) == v) << k;
  }
  EXPECT_GT(kept, 20);
  EXPECT_NE(q.real("confinement.radius"), 8.0);  // left out, so the default
  EXPECT_FALSE(p.applies(reg, "confinement.radius"));
  EXPECT_FALSE(p.applies(reg, "polar.Pa"));
  EXPECT_TRUE(p.applies(reg, "random.D_r"));
  // The checkpoint stores the full document: the radius 8 there against the
  // default here is no difference, a changed v0 is.
  EXPECT_TRUE(solver::resume_difference(q, full, "checkpoint.h5").key.empty());
  const auto r = io::parse_params(reg, own, "config.toml", {"physics.v0=2.4"});
  EXPECT_EQ(solver::resume_difference(r, full, "checkpoint.h5").key, "physics.v0");
}

TEST(Config, PatchMinIsCheckedAgainstThePatchSizeAndTheGrowthRule) {
  auto from = [](std::vector<std::string> set) {
    return solver::SimConfig::from(io::load_params(solver::solver_parameters(), "", set));
  };
  // Accepted: below numerics.patch_size, a size the multigrid map takes.
  EXPECT_EQ(from({"numerics.patch_size=128", "numerics.patch_min=96"}).patch_min, 96);
  // Equal to numerics.patch_size: nothing below it, the same as 0.
  EXPECT_EQ(from({"numerics.patch_size=128", "numerics.patch_min=128"}).patch_min, 0);
  auto refused = [&](std::vector<std::string> set, const std::string& why) {
    try {
      from(set);
      ADD_FAILURE() << "accepted: " << set.back();
    } catch (const std::exception& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("numerics.patch_min"), std::string::npos) << m;
      EXPECT_NE(m.find(why), std::string::npos) << m;
    }
  };
  refused({"numerics.patch_size=128", "numerics.patch_min=160"}, "exceeds numerics.patch_size = 128");
  refused({"numerics.patch_size=128", "numerics.patch_min=95"}, "must be even");
  refused({"numerics.patch_size=128", "numerics.patch_min=102"}, "not m x 2^k");  // 51 x 2: the multigrid map
  refused({"numerics.patch_size=128", "numerics.patch_growth=\"all\"", "numerics.patch_min=96"},
          "numerics.patch_growth = \"cell\"");
  refused({"numerics.patch_size=128", "numerics.grow_patch=false", "numerics.patch_min=96"},
          "numerics.grow_patch = true");
  // The FFT map takes FFTW's fast sizes instead.
  EXPECT_EQ(from({"numerics.patch_size=126", "numerics.patch_min=84"}).patch_min, 84);  // 126 = 63 x 2: FFT map
  refused({"numerics.patch_size=126", "numerics.patch_min=22"}, "prime factor above 7");
  // numerics.growth_padding = "auto": -1 ("rest") where cells are fitted below
  // numerics.patch_size, the far field otherwise; either may be asked for.
  EXPECT_TRUE(from({"numerics.patch_size=128", "numerics.patch_min=96"}).growth_pad_at_rest);
  EXPECT_FALSE(from({"numerics.patch_size=128", "numerics.patch_min=128"}).growth_pad_at_rest);
  EXPECT_FALSE(from({"numerics.patch_size=128"}).growth_pad_at_rest);
  EXPECT_FALSE(from({"numerics.patch_size=128", "numerics.patch_min=96", "numerics.growth_padding=far_field"})
                   .growth_pad_at_rest);
  EXPECT_TRUE(from({"numerics.patch_size=128", "numerics.growth_padding=rest"}).growth_pad_at_rest);
}
