#include <dlfcn.h>
#include <gtest/gtest.h>

#include "pretouch/engine/engine.hpp"
#include "pretouch/plugin/grasp_planner.hpp"
#include "pretouch/plugin/stability_metric.hpp"
#include "test_helpers.hpp"

using namespace pretouch;

namespace {
const std::string kDir = PRETOUCH_TEST_PLUGIN_DIR;
std::string lib(const std::string& name) {
  return kDir + "/lib" + name + ".so";
}

std::string inspectError(const std::string& path) {
  try {
    PluginRegistry::inspect(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

bool libraryLoaded(const std::string& path) {
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (h) dlclose(h);
  return h != nullptr;
}
}  // namespace

TEST(Registry, FindsGoodPluginsAndRecordsBadOnes) {
  PluginRegistry r({kDir});
  EXPECT_NE(r.find(PluginKind::stability_metric, "test_echo"), nullptr);
  EXPECT_NE(r.find(PluginKind::grasp_planner, "test_throwing_create"), nullptr);
  EXPECT_EQ(r.find(PluginKind::stability_metric, "test_bad_abi"), nullptr);
  // Four libraries cannot be used: wrong ABI, other build, no descriptor, not ELF.
  ASSERT_EQ(r.problems().size(), 4u);
}

TEST(Registry, MissingLibrary) {
  const auto msg = inspectError(kDir + "/libdoes_not_exist.so");
  EXPECT_TRUE(contains(msg, "libdoes_not_exist.so: no such plugin library")) << msg;
}

TEST(Registry, NotASharedObject) {
  const auto msg = inspectError(lib("pretouch_test_not_elf"));
  EXPECT_TRUE(contains(msg, "libpretouch_test_not_elf.so: cannot load as a shared library")) << msg;
}

TEST(Registry, MissingSymbol) {
  const auto msg = inspectError(lib("pretouch_test_no_descriptor"));
  EXPECT_TRUE(contains(msg, "not a pretouch plugin (no exported symbol 'pretouch_plugin')")) << msg;
}

TEST(Registry, AbiMismatch) {
  const auto msg = inspectError(lib("pretouch_test_bad_abi"));
  EXPECT_TRUE(
      contains(msg, "libpretouch_test_bad_abi.so: built for plugin ABI 999, this host speaks ABI " +
                        std::to_string(kPluginAbiVersion)))
      << msg;
}

TEST(Registry, FingerprintMismatchNamesTheField) {
  const auto msg = inspectError(lib("pretouch_test_bad_fingerprint"));
  EXPECT_TRUE(contains(msg, "plugin has 'compiler=clang 99.0'")) << msg;
}

TEST(Registry, UnknownPluginListsAvailable) {
  PluginRegistry r({kDir});
  try {
    r.create<StabilityMetric>(PluginKind::stability_metric, "nope", ParamSet{});
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "no stability_metric plugin 'nope'; available: test_echo");
  }
}

TEST(Registry, CreateThatThrowsNamesThePlugin) {
  PluginRegistry r({kDir});
  try {
    r.create<GraspPlanner>(PluginKind::grasp_planner, "test_throwing_create", ParamSet{});
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_EQ(e.plugin(), "test_throwing_create");
    EXPECT_STREQ(e.what(),
                 "plugin 'test_throwing_create': create failed: cannot open calibration file");
  }
}

TEST(Registry, MethodThatThrowsIsWrappedWithThePluginName) {
  PluginRegistry r({kDir});
  const auto* info = r.find(PluginKind::stability_metric, "test_echo");
  ASSERT_NE(info, nullptr);
  ParamSet p = ParamSet::defaults(info->schema);
  p.set("throw_on_evaluate", true);
  auto m = r.create<StabilityMetric>(PluginKind::stability_metric, "test_echo", p);
  try {
    m.call([](StabilityMetric& s) { return s.evaluate({}, {}, {}); });
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_STREQ(e.what(), "plugin 'test_echo': boom from evaluate");
  }
}

TEST(Registry, WrongInterfaceIsRefused) {
  PluginRegistry r({kDir});
  const auto* info = r.find(PluginKind::stability_metric, "test_echo");
  ASSERT_NE(info, nullptr);
  EXPECT_THROW(r.create<GraspPlanner>(PluginKind::stability_metric, "test_echo",
                                      ParamSet::defaults(info->schema)),
               PluginError);
}

TEST(Lifetime, ObjectOutlivesRegistryAndEngine) {
  PluginInstance<StabilityMetric> kept;
  {
    test::TempDir t;
    const auto f = t.file("c.yaml", "stability:\n  name: test_echo\n  params: {value: 0.9}\n");
    auto registry = std::make_unique<PluginRegistry>(std::vector<std::string>{kDir});
    auto engine = std::make_unique<Engine>(loadConfig(f, *registry), *registry);
    kept = std::move(engine->stability);
    engine.reset();    // the engine goes first ...
    registry.reset();  // ... then the registry that loaded the library
  }
  ASSERT_TRUE(kept);
  EXPECT_TRUE(libraryLoaded(lib("pretouch_test_echo")));  // kept alive by the object
  const auto r = kept.call([](StabilityMetric& s) { return s.evaluate({}, {}, {}); });
  EXPECT_DOUBLE_EQ(r.finger[0].s, 0.9);
  kept = {};
  EXPECT_FALSE(libraryLoaded(lib("pretouch_test_echo")));  // and unloaded with it
}

TEST(Lifetime, LoadUnloadRepeated) {
  for (int i = 0; i < 50; ++i) {
    PluginRegistry r({kDir});
    const auto* info = r.find(PluginKind::stability_metric, "test_echo");
    ASSERT_NE(info, nullptr);
    auto m = r.create<StabilityMetric>(PluginKind::stability_metric, "test_echo",
                                       ParamSet::defaults(info->schema));
    EXPECT_DOUBLE_EQ(m->evaluate({}, {}, {}).finger[1].s, 0.5);
  }
  EXPECT_FALSE(libraryLoaded(lib("pretouch_test_echo")));
}
