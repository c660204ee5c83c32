#pragma once

#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/core/export.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch {

/// What a plugin library declares about itself.
struct PluginInfo {
  PluginKind kind = PluginKind::shape_prior;
  std::string name;
  std::string version;
  std::string summary;
  std::string library_path;
  ParamSchema schema;
};

/// Deletes a plugin object, then lets its library go: the deleter holds a reference to the
/// loaded library, so an object keeps its own code loaded however long it lives (Boost.DLL's
/// "library must outlive its objects" rule, enforced by ownership).
struct PluginDeleter {
  std::shared_ptr<void> library;
  void operator()(Plugin* p) const { delete p; }
};

/// One live plugin object of interface T, with its name. Calls go through `call`, which turns
/// anything the plugin throws into a PluginError naming it. Move-only.
template <class T>
class PluginInstance {
 public:
  PluginInstance() = default;
  PluginInstance(std::unique_ptr<Plugin, PluginDeleter> object, T* typed, std::string name)
      : object_(std::move(object)), typed_(typed), name_(std::move(name)) {}

  explicit operator bool() const { return typed_ != nullptr; }
  const std::string& name() const { return name_; }
  T& get() const { return *typed_; }
  T* operator->() const { return typed_; }

  /// Runs `f(T&)`; rethrows whatever escapes as PluginError(name, what).
  template <class F>
  decltype(auto) call(F&& f) const {
    try {
      return f(*typed_);
    } catch (const PluginError&) {
      throw;
    } catch (const std::exception& e) {
      throw PluginError(name_, e.what());
    } catch (...) {
      throw PluginError(name_, "threw an exception that is not a std::exception");
    }
  }

 private:
  std::unique_ptr<Plugin, PluginDeleter> object_;
  T* typed_ = nullptr;
  std::string name_;
};

/// Finds plugin libraries in a set of directories and makes instances of them.
/// Plugins load only from the directories given here; a library that fails to load (no
/// descriptor, wrong ABI, another build) is recorded in problems() and skipped.
/// Not copyable; objects it creates may outlive it.
class PRETOUCH_API PluginRegistry {
 public:
  explicit PluginRegistry(const std::vector<std::string>& directories);
  ~PluginRegistry();
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  /// `<directory of the running executable>/../lib/pretouch/plugins`.
  static std::string defaultPluginDir();
  /// The default directory, then those in PRETOUCH_PLUGIN_PATH (colon-separated).
  static std::vector<std::string> trustedDirs();

  /// Loads one library and returns its declaration, or throws pretouch::Error saying precisely
  /// why it is not a usable plugin (missing file, not a shared object, no descriptor, ABI or
  /// build mismatch).
  static PluginInfo inspect(const std::string& library_path);

  const std::vector<PluginInfo>& plugins() const;
  const std::vector<std::string>& directories() const { return directories_; }
  /// One line per library that could not be used, naming it and why.
  const std::vector<std::string>& problems() const { return problems_; }
  const PluginInfo* find(PluginKind kind, const std::string& name) const;
  std::vector<std::string> names(PluginKind kind) const;

  /// Creates an instance. Throws pretouch::Error if no such plugin exists (listing the available
  /// ones) and PluginError if the plugin's create throws or returns null.
  std::unique_ptr<Plugin, PluginDeleter> createRaw(PluginKind kind, const std::string& name,
                                                   const ParamSet& params) const;

  template <class T>
  PluginInstance<T> create(PluginKind kind, const std::string& name, const ParamSet& params) const {
    static_assert(std::is_base_of<Plugin, T>::value, "T must be a plugin interface");
    auto object = createRaw(kind, name, params);
    T* typed = dynamic_cast<T*>(object.get());
    if (!typed)
      throw PluginError(name, "created object does not implement the interface of its kind");
    return PluginInstance<T>(std::move(object), typed, name);
  }

  /// Implementation detail: one opened library.
  struct Loaded;

 private:
  std::vector<std::string> directories_;
  std::vector<std::string> problems_;
  std::vector<PluginInfo> infos_;
  std::vector<std::shared_ptr<Loaded>> loaded_;  // parallel to infos_
};

}  // namespace pretouch
