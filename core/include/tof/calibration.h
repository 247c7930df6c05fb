#pragma once
// The calibration data the refinements consume, as one immutable snapshot.
// Streams hold a shared_ptr<const CalibrationData>, so a new version can be
// written while running streams keep the one they started with.

#include <string>
#include <vector>

#include "tof/frequency_plan.h"
#include "tof/phasor_cube.h"
#include "tof/status.h"

namespace tof {

struct CalibrationData {
  std::string id;  // e.g. the sensor id; "" for "none"
  int version = 0;
  FrequencyPlan plan = FrequencyPlan::Default();
  PhasorVector irf_gains;           // N, or empty (no IRF calibration)
  PhasorMatrix compensation;        // N x N (eq. 19), or empty
  PhasorMatrix pdf_compensation;    // N x N (eq. 21), or empty
  std::vector<double> depth_pdf_m;  // PDF support depths, m (may be empty)
  std::vector<double> depth_pdf;    // PDF values on depth_pdf_m
};

// Checks internal consistency: sizes match the plan, values finite, gains
// non-zero. The error names the field.
Status ValidateCalibration(const CalibrationData& calibration);

}  // namespace tof
