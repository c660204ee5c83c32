#include "pretouch/engine/plugin_registry.hpp"

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace pretouch {

const char* toString(PluginKind k) {
  switch (k) {
    case PluginKind::shape_prior:
      return "shape_prior";
    case PluginKind::grasp_planner:
      return "grasp_planner";
    case PluginKind::stability_metric:
      return "stability_metric";
    case PluginKind::depth_sensor:
      return "depth_sensor";
    case PluginKind::pretouch_sensor:
      return "pretouch_sensor";
    case PluginKind::hardware:
      return "hardware";
    case PluginKind::motion_checker:
      return "motion_checker";
  }
  return "unknown";
}

bool parsePluginKind(const char* text, PluginKind* out) {
  for (int k = 1; k <= 7; ++k) {
    const auto kind = static_cast<PluginKind>(k);
    if (std::strcmp(text, toString(kind)) == 0) return *out = kind, true;
  }
  return false;
}

Plugin::~Plugin() = default;

struct PluginRegistry::Loaded {
  std::shared_ptr<boost::dll::shared_library> library;
  const PluginDescriptor* descriptor = nullptr;
};

namespace {

constexpr const char* kAlias = "pretouch_plugin";

std::string differingField(const std::string& host, const std::string& plugin) {
  // Both are "key=value;key=value"; name the first key that differs.
  auto split = [](const std::string& s) {
    std::vector<std::string> parts;
    std::stringstream ss(s);
    std::string p;
    while (std::getline(ss, p, ';')) parts.push_back(p);
    return parts;
  };
  const auto h = split(host), p = split(plugin);
  for (std::size_t i = 0; i < std::max(h.size(), p.size()); ++i) {
    const std::string a = i < h.size() ? h[i] : "", b = i < p.size() ? p[i] : "";
    if (a != b) return "plugin has '" + b + "', host has '" + a + "'";
  }
  return "fingerprints differ";
}

// The dynamic loader's own words from Boost.DLL's message, without the errno text Boost appends
// (dlopen sets no errno: that text is whatever errno held, e.g. "Bad file descriptor").
std::string loaderReason(std::string what, const std::string& path) {
  const std::string tag = "dlerror system message: ";
  if (const auto a = what.find(tag); a != std::string::npos) {
    what = what.substr(a + tag.size());
    if (const auto b = what.rfind("): "); b != std::string::npos) what = what.substr(0, b);
  }
  if (what.rfind(path + ": ", 0) == 0) what = what.substr(path.size() + 2);
  return what;
}

// Opens a library and checks its descriptor; throws Error naming the library and the reason.
std::shared_ptr<PluginRegistry::Loaded> openLibrary(const std::string& path) {
  if (!fs::exists(path)) throw Error(path + ": no such plugin library; check the plugin directory");
  auto loaded = std::make_shared<PluginRegistry::Loaded>();
  try {
    loaded->library = std::make_shared<boost::dll::shared_library>(
        fs::path(path), boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot load as a shared library (" + loaderReason(e.what(), path) +
                "); rebuild the plugin or remove it from the plugin directory");
  }
  if (!loaded->library->has(kAlias)) {
    throw Error(path + ": not a pretouch plugin (no exported symbol '" + std::string(kAlias) +
                "'); declare one with PRETOUCH_PLUGIN(...) from pretouch/plugin/register.hpp");
  }
  const auto& d = loaded->library->get_alias<const PluginDescriptor>(kAlias);
  if (d.abi_version != kPluginAbiVersion) {
    throw Error(path + ": built for plugin ABI " + std::to_string(d.abi_version) +
                ", this host speaks ABI " + std::to_string(kPluginAbiVersion) +
                "; rebuild the plugin against this framework");
  }
  const std::string host_fp = PRETOUCH_BUILD_FINGERPRINT;
  if (!d.fingerprint || host_fp != d.fingerprint) {
    throw Error(path + ": built differently from this host (" +
                differingField(host_fp, d.fingerprint ? d.fingerprint : "") +
                "); rebuild the plugin with the same compiler and framework version");
  }
  if (!d.name || !*d.name || !d.create || !d.schema)
    throw Error(path + ": descriptor is incomplete (name, create or schema missing)");
  loaded->descriptor = &d;
  return loaded;
}

PluginInfo infoOf(const PluginRegistry::Loaded& l, const std::string& path) {
  PluginInfo info;
  info.kind = l.descriptor->kind;
  info.name = l.descriptor->name;
  info.version = l.descriptor->version ? l.descriptor->version : "";
  info.summary = l.descriptor->summary ? l.descriptor->summary : "";
  info.library_path = path;
  try {
    info.schema = l.descriptor->schema();
  } catch (const std::exception& e) {
    throw Error(path + ": its parameter schema threw: " + e.what());
  }
  return info;
}

bool looksLikeLibrary(const fs::path& p) {
  const std::string name = p.filename().string();
  return p.extension() == ".so" || name.find(".so.") != std::string::npos;
}

}  // namespace

PluginRegistry::PluginRegistry(const std::vector<std::string>& directories)
    : directories_(directories) {
  for (const auto& dir : directories_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      problems_.push_back(dir + (fs::exists(dir, ec)
                                     ? ": is a file, not a plugin directory; name the directory "
                                       "that holds the plugin libraries"
                                     : ": plugin directory does not exist"));
      continue;
    }
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.is_regular_file() && looksLikeLibrary(entry.path())) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      try {
        auto loaded = openLibrary(f.string());
        PluginInfo info = infoOf(*loaded, f.string());
        if (find(info.kind, info.name)) {
          problems_.push_back(f.string() + ": a " + std::string(toString(info.kind)) + " named '" +
                              info.name +
                              "' was already loaded from another library; this one is ignored");
          continue;
        }
        infos_.push_back(std::move(info));
        loaded_.push_back(std::move(loaded));
      } catch (const Error& e) {
        problems_.push_back(e.what());
      }
    }
  }
}

PluginRegistry::~PluginRegistry() = default;

std::string PluginRegistry::defaultPluginDir() {
  const fs::path root = boost::dll::program_location().parent_path().parent_path();
  const fs::path dir = (root / "lib" / "pretouch" / "plugins").lexically_normal();
#ifdef PRETOUCH_INSTALL_PLUGIN_RELDIR
  // An install with a multiarch libdir (lib/x86_64-linux-gnu under /usr) puts them there.
  std::error_code ec;
  const fs::path installed = (root / PRETOUCH_INSTALL_PLUGIN_RELDIR).lexically_normal();
  if (!fs::is_directory(dir, ec) && fs::is_directory(installed, ec)) return installed.string();
#endif
  return dir.string();
}

std::vector<std::string> PluginRegistry::trustedDirs() {
  std::vector<std::string> dirs{defaultPluginDir()};
  if (const char* env = std::getenv("PRETOUCH_PLUGIN_PATH")) {
    std::stringstream ss(env);
    std::string d;
    while (std::getline(ss, d, ':'))
      if (!d.empty()) dirs.push_back(fs::path(d).lexically_normal().string());
  }
  return dirs;
}

PluginInfo PluginRegistry::inspect(const std::string& library_path) {
  return infoOf(*openLibrary(library_path), library_path);
}

const std::vector<PluginInfo>& PluginRegistry::plugins() const {
  return infos_;
}

const PluginInfo* PluginRegistry::find(PluginKind kind, const std::string& name) const {
  for (const auto& i : infos_)
    if (i.kind == kind && i.name == name) return &i;
  return nullptr;
}

std::vector<std::string> PluginRegistry::names(PluginKind kind) const {
  std::vector<std::string> out;
  for (const auto& i : infos_)
    if (i.kind == kind) out.push_back(i.name);
  std::sort(out.begin(), out.end());
  return out;
}

std::unique_ptr<Plugin, PluginDeleter> PluginRegistry::createRaw(PluginKind kind,
                                                                 const std::string& name,
                                                                 const ParamSet& params) const {
  for (std::size_t i = 0; i < infos_.size(); ++i) {
    if (infos_[i].kind != kind || infos_[i].name != name) continue;
    const auto& loaded = loaded_[i];
    Plugin* raw = nullptr;
    try {
      raw = loaded->descriptor->create(params);
    } catch (const std::exception& e) {
      throw PluginError(name, std::string("create failed: ") + e.what());
    } catch (...) {
      throw PluginError(name, "create failed with an exception that is not a std::exception");
    }
    if (!raw) throw PluginError(name, "create returned no object");
    return std::unique_ptr<Plugin, PluginDeleter>(raw, PluginDeleter{loaded->library});
  }
  std::string available;
  for (const auto& n : names(kind)) available += (available.empty() ? "" : ", ") + n;
  throw Error(std::string("no ") + toString(kind) + " plugin '" + name +
              "'; available: " + (available.empty() ? "(none)" : available));
}

}  // namespace pretouch
