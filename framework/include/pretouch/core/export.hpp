#pragma once

// Symbols of libpretouch that plugins and the command use. Plugins are built with hidden
// visibility, so the framework's interface classes must be exported explicitly: their typeinfo
// and vtables then live once, in libpretouch, and dynamic_cast works across the plugin boundary.
#define PRETOUCH_API __attribute__((visibility("default")))
