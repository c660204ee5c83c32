#pragma once
// The framework's own config sections (`map`, `workspace`, `gripper`, `loop` and the top-level
// `seed`), each key declared once as plugins declare their parameters: the config reader reads
// and checks a section through its declaration, and `pretouch plugins --markdown` prints it.

#include <string>
#include <vector>

#include "pretouch/config/config.hpp"
#include "pretouch/config/params.hpp"

namespace pretouch {

/// Each binds one section's keys to the fields of its settings struct (see ParamBinder).
PRETOUCH_API void bindTopLevel(ParamBinder& b, Config& c);
PRETOUCH_API void bindMap(ParamBinder& b, OccupancyMapParams& m);
PRETOUCH_API void bindWorkspace(ParamBinder& b, Box& workspace);
PRETOUCH_API void bindGripper(ParamBinder& b, GripperModel& g);
PRETOUCH_API void bindLoop(ParamBinder& b, LoopConfig& l);

/// The schema a bind function declares, its defaults the values `settings` holds.
template <class Settings>
ParamSchema sectionSchema(void (*bind)(ParamBinder&, Settings&), Settings settings) {
  ParamSchema schema;
  ParamBinder b = ParamBinder::declaring(&schema);
  bind(b, settings);
  return schema;
}

/// One framework section as the reference documents it.
struct FrameworkSection {
  std::string name;     ///< The section's key; empty for the top level of the file.
  std::string summary;  ///< What it sets, and the checks across its keys.
  ParamSchema schema;   ///< Its defaults: those of a default-constructed Config.
};
/// The top level, then map, workspace, gripper, loop.
PRETOUCH_API std::vector<FrameworkSection> frameworkSections();

}  // namespace pretouch
