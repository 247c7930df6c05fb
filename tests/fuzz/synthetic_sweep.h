#pragma once
// A calibration sweep computed in closed form for any frequency plan, so the
// fuzz targets and the seed generator can build calibrations (IRF gains,
// eq. 19 and eq. 21 compensation) without running the sensor simulator:
// measured(l, k) = g_l exp(-j w_l t_k) + d_l exp(-j 2 w_l t_k), a unit
// target at each of `steps` delays over one period of f0, with per-frequency
// gains g_l and a small second-harmonic distortion d_l.

#include "tof/frequency_plan.h"
#include "tof/v1/calibration.pb.h"

namespace tof::fuzz {

// The request `tof-client calib build` would send for such a sweep: kind
// BOTH, the IRF gains g_l, and a depth PDF on the sweep's delays with two
// bumps. `steps` must be >= plan.size().
v1::BuildFromSweepRequest SyntheticSweepRequest(const FrequencyPlan& plan,
                                                const std::string& id,
                                                int steps);

}  // namespace tof::fuzz
