#pragma once

#include <string>

#include "pretouch/engine/trial.hpp"

namespace pretouch {

/// The trial record (`trial.json`): one reader and one writer for every command that keeps or
/// reads trials (`run --record`, `bench`, `plot`, `report`). The layout is documented in
/// docs/experiments.md. Writing then reading gives back the same TrialResult: every number bit for
/// bit (doubles are written with enough digits to round-trip), except that rotations pass through
/// a unit quaternion (equal to about 1e-16).

/// The record as JSON text; `indent` < 0 writes one line.
PRETOUCH_API std::string trialToJson(const TrialResult& result, int indent = 2);

/// Parses a record. Throws pretouch::Error naming `source` and the key path of the first problem
/// (a missing key, a wrong type, a non-finite position, a rotation that is not one).
PRETOUCH_API TrialResult trialFromJson(const std::string& text, const std::string& source);

/// Writes `result` as JSON to `path`. Throws pretouch::Error if the file cannot be written.
PRETOUCH_API void writeTrialJson(const TrialResult& result, const std::string& path);

/// Reads a record written by writeTrialJson. Throws pretouch::Error as trialFromJson does, or
/// when the file cannot be read.
PRETOUCH_API TrialResult readTrialJson(const std::string& path);

/// The outcome named `name` ("grasped", ...); false if none is.
PRETOUCH_API bool parseOutcome(const std::string& name, TrialOutcome* out);

}  // namespace pretouch
